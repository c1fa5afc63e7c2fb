# The API reference (Doxyfile over include/facereg): `cmake --build build --target doc` writes
# build/doc/html; the test Docs.ApiReference fails on any Doxygen warning.
find_program(FACEREG_DOXYGEN doxygen)
if(FACEREG_DOXYGEN)
  file(WRITE ${CMAKE_BINARY_DIR}/Doxyfile.build "@INCLUDE = ${CMAKE_SOURCE_DIR}/Doxyfile\nOUTPUT_DIRECTORY = ${CMAKE_BINARY_DIR}/doc\n")
  add_custom_target(doc COMMAND ${FACEREG_DOXYGEN} ${CMAKE_BINARY_DIR}/Doxyfile.build
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} COMMENT "Doxygen: build/doc/html" VERBATIM)
endif()
