#include "facereg/skin/mesh_io.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facereg/core/error.hpp"

namespace facereg {

void write_ply(const Mesh& mesh, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path + ": cannot write");
  const bool normals = mesh.normals.size() == mesh.vertices.size();
  out << "ply\nformat binary_little_endian 1.0\ncomment facereg mesh, LPS mm\n"
      << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  // x86/ARM are little-endian: the in-memory floats and ints are the file's bytes.
  std::vector<float> vbuf;
  vbuf.reserve(mesh.vertices.size() * (normals ? 6 : 3));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    vbuf.insert(vbuf.end(), mesh.vertices[i].data(), mesh.vertices[i].data() + 3);
    if (normals) vbuf.insert(vbuf.end(), mesh.normals[i].data(), mesh.normals[i].data() + 3);
  }
  out.write(reinterpret_cast<const char*>(vbuf.data()), static_cast<std::streamsize>(vbuf.size() * sizeof(float)));
  std::vector<char> fbuf(mesh.triangles.size() * 13);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    fbuf[t * 13] = 3;
    std::memcpy(&fbuf[t * 13 + 1], mesh.triangles[t].data(), 12);
  }
  out.write(fbuf.data(), static_cast<std::streamsize>(fbuf.size()));
  if (!out) throw InputError(path + ": write failed");
}

Mesh read_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  std::string line;
  size_t nv = 0, nf = 0;
  int vertex_props = 0;
  bool binary = false, in_vertex = false;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "format") {
      std::string kind;
      ss >> kind;
      binary = kind == "binary_little_endian";
    } else if (word == "element") {
      std::string what;
      ss >> what;
      in_vertex = what == "vertex";
      (in_vertex ? nv : nf) = 0;
      ss >> (in_vertex ? nv : nf);
    } else if (word == "property" && in_vertex) {
      std::string type;
      ss >> type;
      if (type != "float") throw InputError(path + ": only float vertex properties are supported");
      ++vertex_props;
    } else if (word == "end_header") {
      break;
    }
  }
  if (!binary || (vertex_props != 3 && vertex_props != 6)) throw InputError(path + ": not a facereg binary PLY");
  // The header's counts must fit in what the file holds before anything is allocated: a lying
  // count (element vertex 3074457345618258603) would wrap nv * vertex_props or exhaust memory.
  const std::streamoff body_start = in.tellg();
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec || body_start < 0) throw InputError(path + ": cannot read its size");
  const size_t body = static_cast<size_t>(file_size) - static_cast<size_t>(body_start);
  const size_t vertex_bytes = sizeof(float) * static_cast<size_t>(vertex_props);
  if (nv > body / vertex_bytes || nf > (body - nv * vertex_bytes) / 13)
    throw InputError(path + ": truncated (the header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                     " faces, more than the file's " + std::to_string(body) + " bytes of data hold)");
  Mesh mesh;
  std::vector<float> vbuf(nv * vertex_props);
  in.read(reinterpret_cast<char*>(vbuf.data()), static_cast<std::streamsize>(vbuf.size() * sizeof(float)));
  if (!in) throw InputError(path + ": truncated");
  for (size_t i = 0; i < nv; ++i) {
    mesh.vertices.emplace_back(vbuf[i * vertex_props], vbuf[i * vertex_props + 1], vbuf[i * vertex_props + 2]);
    if (vertex_props == 6) mesh.normals.emplace_back(vbuf[i * 6 + 3], vbuf[i * 6 + 4], vbuf[i * 6 + 5]);
  }
  mesh.triangles.resize(nf);
  for (size_t t = 0; t < nf; ++t) {
    unsigned char count = 0;
    in.read(reinterpret_cast<char*>(&count), 1);
    if (count != 3) throw InputError(path + ": only triangles are supported");
    in.read(reinterpret_cast<char*>(mesh.triangles[t].data()), 12);
  }
  if (!in) throw InputError(path + ": truncated");
  for (const auto& t : mesh.triangles)
    for (int v : t)
      if (v < 0 || static_cast<size_t>(v) >= nv) throw InputError(path + ": face index out of range");
  return mesh;
}

}  // namespace facereg
