/// Meshes on disk: binary little-endian PLY with per-vertex normals (MeshLab, CloudCompare,
/// ParaView and VTK read it). Units as in memory (LPS mm for the skin). @file
#pragma once

#include <string>

#include "facereg/core/types.hpp"

namespace facereg {

/// Throws InputError when the file cannot be written.
void write_ply(const Mesh& mesh, const std::string& path);
/// Reads what write_ply writes (float x y z [nx ny nz], faces as uchar count + int indices).
/// Throws InputError naming the file.
Mesh read_ply(const std::string& path);

}  // namespace facereg
