// VTK's PLY writer and reader behind facereg's Mesh (bench/vtk_ply_io.cpp).
#pragma once

#include <string>

#include "facereg/core/types.hpp"

namespace facereg::vtk_variant {

void write_ply(const Mesh& mesh, const std::string& path);
Mesh read_ply(const std::string& path);

}  // namespace facereg::vtk_variant
