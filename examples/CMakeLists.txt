# The facereg library used from another project, through its installed CMake package:
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=<facereg install prefix>
cmake_minimum_required(VERSION 3.18)
project(facereg_example LANGUAGES C CXX)  # C: VTK's config (found for libfacereg's link) probes HDF5 with it

find_package(facereg 0.1 REQUIRED)
add_executable(register_capture register_capture.cpp)
target_compile_features(register_capture PRIVATE cxx_std_17)
target_link_libraries(register_capture PRIVATE facereg::facereg)
