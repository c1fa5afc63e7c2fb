# Every installed public header in one translation unit, compiled against the installed package
# alone (test_package.cpp): a header that includes a private one (src/...) or a third-party header
# the package does not bring (ITK, VTK, dlib, PCL...) fails to compile here.
cmake_minimum_required(VERSION 3.18)
project(facereg_package_headers LANGUAGES C CXX)  # C: see examples/CMakeLists.txt

find_package(facereg REQUIRED)
get_target_property(include_dir facereg::facereg INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE headers RELATIVE ${include_dir} ${include_dir}/facereg/*.hpp)
list(LENGTH headers count)
if(count LESS 20)
  message(FATAL_ERROR "only ${count} public headers installed in ${include_dir}")
endif()
set(source "")
foreach(header ${headers})
  string(APPEND source "#include \"${header}\"\n")
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/all_headers.cpp "${source}")
add_library(all_headers OBJECT ${CMAKE_BINARY_DIR}/all_headers.cpp)
target_compile_features(all_headers PRIVATE cxx_std_17)
target_compile_options(all_headers PRIVATE -Wall -Wextra -Werror)
target_link_libraries(all_headers PRIVATE facereg::facereg)
