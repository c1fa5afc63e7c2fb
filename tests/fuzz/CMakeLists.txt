# libFuzzer targets, one per parser the project owns (fuzz_*.cpp): -DFACEREG_BUILD_FUZZERS=ON with
# clang, run by scripts/fuzz.sh; make_fuzz_seeds writes the seed corpus (tests/fuzz/corpus/).
file(GLOB FACEREG_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${FACEREG_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${FACEREG_WARNINGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE facereg)
endforeach()
add_executable(make_fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_fuzz_seeds.cpp)
target_compile_options(make_fuzz_seeds PRIVATE ${FACEREG_WARNINGS})
target_link_libraries(make_fuzz_seeds PRIVATE facereg dlib::dlib)
