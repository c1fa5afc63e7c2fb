find_package(benchmark REQUIRED)
file(GLOB FACEREG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(FACEREG_BENCH_SOURCES)
  add_executable(facereg_benchmarks ${FACEREG_BENCH_SOURCES})
  target_compile_options(facereg_benchmarks PRIVATE ${FACEREG_WARNINGS})
  # ITK's mask filters and VTK's PLY IO, timed beside ours (bench_mask_ops.cpp, bench_mesh_io.cpp).
  target_link_libraries(facereg_benchmarks PRIVATE facereg benchmark::benchmark benchmark::benchmark_main ${ITK_LIBRARIES} ${VTK_LIBRARIES})
  if(FACEREG_HAVE_BASELINES)
    target_link_libraries(facereg_benchmarks PRIVATE facereg_baselines)
  endif()
  target_compile_definitions(facereg_benchmarks PRIVATE FACEREG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# A calibration study: a program, not a benchmark (bench/study/NAME.cpp -> facereg_NAME).
function(facereg_study name)
  add_executable(facereg_${name} ${CMAKE_CURRENT_SOURCE_DIR}/study/${name}.cpp)
  target_compile_options(facereg_${name} PRIVATE ${FACEREG_WARNINGS})
  target_link_libraries(facereg_${name} PRIVATE facereg)
  target_compile_definitions(facereg_${name} PRIVATE FACEREG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

# The verdict study (docs/verdict.md): a program, not a benchmark; its table is the calibration.
facereg_study(verdict_study)

# The operating-room envelope (issue 8, docs/benchmarks.md): head turns x distances x occluders x noise.
facereg_study(envelope_study)

# The fine fit's own precision (issue 8, docs/benchmarks.md): fine from the true pose, variants side by side.
facereg_study(fine_precision_study)

# Variations the envelope never drew (docs/benchmarks.md): one change outside its family per row.
facereg_study(variation_study)

# The D415's depth scale error and ring (issue 8, docs/verdict.md): biased captures against the truth.
facereg_study(depth_bias_study)
# Depth edges, the real D435 recording against the simulator's (docs/simulator.md, "Depth edges").
facereg_study(edge_study)
# Is `precision`'s predicted spread calibrated (docs/verdict.md)? Repeated noise draws at fixed poses; a class of seeds.
# Its poses are the tests' (test::dressed): a class here is the same captures as a test's of those seeds.
facereg_study(calibration_study)
target_sources(facereg_calibration_study PRIVATE ${CMAKE_SOURCE_DIR}/tests/sim_options.cpp)
target_include_directories(facereg_calibration_study PRIVATE ${CMAKE_SOURCE_DIR}/tests)
