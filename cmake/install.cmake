# `cmake --install build --prefix P`: libfacereg (static), its public headers, the CLI, and a CMake package
# (P/lib/cmake/facereg) so that another project does find_package(facereg) and links
# facereg::facereg (examples/). The PCL baselines and the benchmarks are not installed: they are
# this repository's comparisons, not part of the library.
include(CMakePackageConfigHelpers)
set(FACEREG_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/facereg)

install(TARGETS facereg EXPORT faceregTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/facereg DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp" PATTERN "baselines" EXCLUDE)

install(TARGETS facereg_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(EXPORT faceregTargets NAMESPACE facereg:: DESTINATION ${FACEREG_CMAKE_INSTALL_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/faceregConfig.cmake.in
  ${CMAKE_BINARY_DIR}/faceregConfig.cmake INSTALL_DESTINATION ${FACEREG_CMAKE_INSTALL_DIR})
# 0.x: a minor version may change the API.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/faceregConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/faceregConfig.cmake ${CMAKE_BINARY_DIR}/faceregConfigVersion.cmake
  ${CMAKE_CURRENT_LIST_DIR}/faceregDependencies.cmake DESTINATION ${FACEREG_CMAKE_INSTALL_DIR})
