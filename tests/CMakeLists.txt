find_package(GTest REQUIRED)
file(GLOB FACEREG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(facereg_tests ${FACEREG_TEST_SOURCES})
target_compile_options(facereg_tests PRIVATE ${FACEREG_WARNINGS})
target_link_libraries(facereg_tests PRIVATE facereg GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
# test_bag.cpp writes malformed recordings with rosbag itself, and runs Debian's python3 (with
# python3-rosbag, not a python3 earlier on PATH such as pyenv's) for the independent reading.
# Its flags are its own, so the other tests' compile lines (and ccache entries) stay as they are.
find_program(FACEREG_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FACEREG_SYSTEM_PYTHON)
  find_program(FACEREG_SYSTEM_PYTHON python3 REQUIRED)
endif()
set(FACEREG_ROSBAG_ISYSTEM)
foreach(dir ${FACEREG_ROSBAG_INCLUDE_DIRS})
  if(NOT dir IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)  # never -isystem /usr/include
    list(APPEND FACEREG_ROSBAG_ISYSTEM -isystem ${dir})
  endif()
endforeach()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_bag.cpp PROPERTIES
  COMPILE_OPTIONS "${FACEREG_ROSBAG_ISYSTEM}" COMPILE_DEFINITIONS "FACEREG_PYTHON=\"${FACEREG_SYSTEM_PYTHON}\"")
target_link_libraries(facereg_tests PRIVATE ${FACEREG_ROSBAG_LIBRARIES} Boost::filesystem)
if(FACEREG_HAVE_BASELINES)
  target_link_libraries(facereg_tests PRIVATE facereg_baselines)
endif()
# Tests find the sample data and the CLI through these.
target_compile_definitions(facereg_tests PRIVATE
  FACEREG_SOURCE_DIR="${CMAKE_SOURCE_DIR}" FACEREG_CLI="$<TARGET_FILE:facereg_cli>")
add_dependencies(facereg_tests facereg_cli)
include(GoogleTest)
gtest_discover_tests(facereg_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
