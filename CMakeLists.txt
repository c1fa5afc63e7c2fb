cmake_minimum_required(VERSION 3.18)
project(facereg VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FACEREG_BUILD_TESTS "Build the tests" ON)
option(FACEREG_BUILD_BENCH "Build the benchmarks" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ITK 5.2 REQUIRED COMPONENTS
  ITKCommon ITKIOImageBase ITKIOGDCM ITKGDCM ITKIONRRD ITKIONIFTI ITKIOMeta ITKImageIntensity
  ITKTransform ITKIOTransformBase ITKIOTransformInsightLegacy
  ITKDistanceMap ITKLabelMap ITKBinaryMathematicalMorphology ITKImageFilterBase ITKImageGrid ITKConnectedComponents)
include(${ITK_USE_FILE})
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel FiltersCore FiltersGeneral
  FiltersModeling ImagingCore IOPLY IOLegacy)
find_package(dlib REQUIRED)
find_package(PNG REQUIRED)  # the report writes its pictures to memory (libpng simplified API)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
# Debian's OpenIGTLink 1.11 ships a config file (/usr/lib/openigtlink/OpenIGTLinkConfig.cmake) with
# variables only and no version file; its UseOpenIGTLink.cmake would change the flags of every
# target (-fno-tree-vectorize), so an imported target carries just its headers and library.
find_package(OpenIGTLink REQUIRED NO_MODULE)
if(OpenIGTLink_VERSION_MAJOR LESS 1 OR (OpenIGTLink_VERSION_MAJOR EQUAL 1 AND OpenIGTLink_VERSION_MINOR LESS 11))
  message(FATAL_ERROR "OpenIGTLink >= 1.11 needed, found ${OpenIGTLink_VERSION_MAJOR}.${OpenIGTLink_VERSION_MINOR}")
endif()
find_library(OPENIGTLINK_LIBRARY NAMES ${OpenIGTLink_LIBRARIES} HINTS ${OpenIGTLink_LIBRARY_DIRS} REQUIRED)
add_library(OpenIGTLink::OpenIGTLink UNKNOWN IMPORTED)
set_target_properties(OpenIGTLink::OpenIGTLink PROPERTIES
  IMPORTED_LOCATION ${OPENIGTLINK_LIBRARY} INTERFACE_INCLUDE_DIRECTORIES "${OpenIGTLink_INCLUDE_DIRS}")

# Debian's ROS 1 bag library (RealSense .bag recordings). Its CMake config drags in ament and
# pluginlib's Python templates and its .pc file needs a pluginlib.pc Debian does not ship, so it
# is found here by its headers and libraries (bag.h includes pluginlib, class_loader, ament_index,
# rcpputils and rcutils headers, each in its own include folder).
set(FACEREG_ROSBAG_INCLUDE_DIRS)
foreach(header rosbag/bag.h sensor_msgs/Image.h pluginlib/class_loader.hpp class_loader/class_loader.hpp
               ament_index_cpp/get_resource.hpp rcpputils/shared_library.hpp rcutils/logging_macros.h)
  string(MAKE_C_IDENTIFIER ${header} header_id)
  get_filename_component(header_folder ${header} DIRECTORY)
  find_path(FACEREG_ROSBAG_${header_id}_DIR ${header} PATH_SUFFIXES ${header_folder} REQUIRED)
  list(APPEND FACEREG_ROSBAG_INCLUDE_DIRS ${FACEREG_ROSBAG_${header_id}_DIR})
endforeach()
list(REMOVE_DUPLICATES FACEREG_ROSBAG_INCLUDE_DIRS)
set(FACEREG_ROSBAG_LIBRARIES)
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge class_loader ament_index_cpp rcpputils rcutils)
  find_library(FACEREG_ROSBAG_${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND FACEREG_ROSBAG_LIBRARIES ${FACEREG_ROSBAG_${lib}_LIBRARY})
endforeach()
find_package(Boost REQUIRED COMPONENTS filesystem)
add_library(facereg_rosbag INTERFACE)
target_include_directories(facereg_rosbag SYSTEM INTERFACE ${FACEREG_ROSBAG_INCLUDE_DIRS})
target_link_libraries(facereg_rosbag INTERFACE ${FACEREG_ROSBAG_LIBRARIES} Boost::filesystem)

# Warnings are ours only: third-party headers come in as SYSTEM.
set(FACEREG_WARNINGS -Wall -Wextra)

# --- the library: one folder per pipeline stage (PCL stays out: baselines only) ---
file(GLOB_RECURSE FACEREG_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER FACEREG_SOURCES EXCLUDE REGEX "/src/baselines/")
find_package(Threads REQUIRED)
add_library(facereg STATIC ${FACEREG_SOURCES})
target_include_directories(facereg PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_include_directories(facereg SYSTEM PUBLIC ${NANOFLANN_INCLUDE_DIR})
target_compile_options(facereg PRIVATE ${FACEREG_WARNINGS})
target_link_libraries(facereg PUBLIC Eigen3::Eigen Threads::Threads PRIVATE ${ITK_LIBRARIES} ${VTK_LIBRARIES} dlib::dlib PNG::PNG nlohmann_json::nlohmann_json facereg_rosbag OpenIGTLink::OpenIGTLink)
vtk_module_autoinit(TARGETS facereg MODULES ${VTK_LIBRARIES})

# --- PCL baselines of the published method and keypoint pipelines (issue 5) ---
file(GLOB_RECURSE FACEREG_BASELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/baselines/*.cpp)
if(FACEREG_BASELINE_SOURCES)
  find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features keypoints registration filters sample_consensus)
  add_library(facereg_baselines STATIC ${FACEREG_BASELINE_SOURCES})
  target_compile_options(facereg_baselines PRIVATE ${FACEREG_WARNINGS})
  target_include_directories(facereg_baselines SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(facereg_baselines PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(facereg_baselines PUBLIC facereg PRIVATE ${PCL_LIBRARIES})
  set(FACEREG_HAVE_BASELINES ON)
endif()

# --- the executable and the sample-data converter ---
file(GLOB FACEREG_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/facereg/*.cpp)
add_executable(facereg_cli ${FACEREG_APP_SOURCES})
set_target_properties(facereg_cli PROPERTIES OUTPUT_NAME facereg)
target_compile_options(facereg_cli PRIVATE ${FACEREG_WARNINGS})
target_link_libraries(facereg_cli PRIVATE facereg CLI11::CLI11 nlohmann_json::nlohmann_json)
if(FACEREG_HAVE_BASELINES)
  target_link_libraries(facereg_cli PRIVATE facereg_baselines)
  target_compile_definitions(facereg_cli PRIVATE FACEREG_HAVE_BASELINES=1)
endif()

add_executable(inv3_to_ct tools/inv3_to_ct.cpp)
target_compile_options(inv3_to_ct PRIVATE ${FACEREG_WARNINGS})
target_link_libraries(inv3_to_ct PRIVATE ${ITK_LIBRARIES} CLI11::CLI11)
# The big-CT benchmark's input (docs/benchmarks.md, "Big CTs"): the sample resampled to 512x512x400.
add_executable(resample_ct tools/resample_ct.cpp tests/volume_writer_itk.cpp)
target_compile_options(resample_ct PRIVATE ${FACEREG_WARNINGS})
target_link_libraries(resample_ct PRIVATE ${ITK_LIBRARIES} CLI11::CLI11)

if(FACEREG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FACEREG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
