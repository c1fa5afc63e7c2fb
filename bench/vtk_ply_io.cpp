// PLY through VTK's vtkPLYWriter / vtkPLYReader, for bench_mesh_io.cpp's side-by-side with
// facereg::write_ply/read_ply (which stay: faster). The header is checked first: VTK sizes its
// arrays from the header's counts, so a lying count must be refused before VTK sees the file.
#include "vtk_ply_io.hpp"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPLYReader.h>
#include <vtkPLYWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "facereg/core/error.hpp"

namespace facereg::vtk_variant {
namespace {

// Bytes of one PLY scalar of `type`; 0 for an unknown type.
size_t scalar_bytes(const std::string& type) {
  static const std::map<std::string, size_t> sizes = {
      {"char", 1}, {"uchar", 1}, {"int8", 1},  {"uint8", 1},  {"short", 2}, {"ushort", 2},  {"int16", 2},  {"uint16", 2},
      {"int", 4},  {"uint", 4},  {"int32", 4}, {"uint32", 4}, {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(type);
  return it == sizes.end() ? 0 : it->second;
}

struct PlyElement {
  std::string name;
  unsigned long long count = 0;
  size_t min_bytes = 0;   // the fewest bytes one element can take in the body
  size_t list_items = 0;  // lists: bytes per list item (binary; 0 = no list)
  int lists = 0;
};

struct PlyHeader {
  std::vector<PlyElement> elements;
  bool binary = false;
  size_t body_bytes = 0;
};

// The header's elements, checked against the file's size: every element's count must fit in
// what the body can hold at its fewest bytes per element (binary: its scalars and list counts;
// ASCII: a digit and a separator per value).
PlyHeader checked_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  constexpr size_t kMaxHeader = 1 << 16;
  std::string line;
  std::vector<PlyElement> elements;
  bool ascii = false, magic = false, end = false;
  size_t header_bytes = 0;
  while (!end && header_bytes < kMaxHeader && std::getline(in, line)) {
    header_bytes += line.size() + 1;
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (!magic) {
      if (word != "ply") throw InputError(path + ": not a PLY file");
      magic = true;
    } else if (word == "format") {
      std::string kind;
      ss >> kind;
      ascii = kind == "ascii";
      if (!ascii && kind != "binary_little_endian" && kind != "binary_big_endian") throw InputError(path + ": unknown PLY format " + kind);
    } else if (word == "element") {
      PlyElement e;
      if (!(ss >> e.name >> e.count)) throw InputError(path + ": bad element line \"" + line + "\"");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InputError(path + ": property before any element");
      std::string type;
      ss >> type;
      std::string item;
      const bool list = type == "list";
      if (list) ss >> type >> item;  // the count's type: a list holds at least its count
      const size_t bytes = scalar_bytes(type);
      if (bytes == 0 || (list && scalar_bytes(item) == 0)) throw InputError(path + ": unknown property type in \"" + line + "\"");
      elements.back().min_bytes += ascii ? 2 : bytes;
      if (list) elements.back().lists += 1, elements.back().list_items = scalar_bytes(item);
    } else if (word == "end_header") {
      end = true;
    }
  }
  if (!end) throw InputError(path + ": no end_header in the first " + std::to_string(kMaxHeader) + " bytes (not a PLY file?)");
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path + ": cannot read its size");
  size_t body = file_size > header_bytes ? static_cast<size_t>(file_size - header_bytes) : 0;
  for (const PlyElement& e : elements) {
    if (e.min_bytes == 0) throw InputError(path + ": element " + e.name + " has no properties");
    if (e.count > body / e.min_bytes)
      throw InputError(path + ": truncated (the header declares " + std::to_string(e.count) + " " + e.name +
                       " elements, more than the file's " + std::to_string(file_size - header_bytes) + " bytes of data hold)");
    body -= static_cast<size_t>(e.count) * e.min_bytes;
  }
  return {elements, !ascii, static_cast<size_t>(file_size - header_bytes)};
}

unsigned long long declared(const PlyHeader& header, const std::string& name) {
  for (const auto& e : header.elements)
    if (e.name == name) return e.count;
  return 0;
}

// A binary file of vertices and faces (one list each at most) must hold exactly what was read:
// VTK's reader does not notice a body cut short.
void check_body_size(const PlyHeader& h, size_t face_ids, const std::string& path) {
  if (!h.binary) return;
  size_t need = 0;
  for (const auto& e : h.elements) {
    if (e.lists > 1 || (e.lists == 1 && e.name != "face")) return;
    need += static_cast<size_t>(e.count) * e.min_bytes + (e.lists ? face_ids * e.list_items : 0);
  }
  if (need > h.body_bytes)
    throw InputError(path + ": truncated (" + std::to_string(h.body_bytes) + " bytes of data, the elements take " + std::to_string(need) +
                     ")");
}

}  // namespace

void write_ply(const Mesh& mesh, const std::string& path) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) points->SetPoint(static_cast<vtkIdType>(i), mesh.vertices[i].data());
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  if (mesh.normals.size() == mesh.vertices.size() && !mesh.normals.empty()) {
    vtkNew<vtkFloatArray> normals;
    normals->SetNumberOfComponents(3);
    normals->SetNumberOfTuples(static_cast<vtkIdType>(mesh.normals.size()));
    for (size_t i = 0; i < mesh.normals.size(); ++i) normals->SetTypedTuple(static_cast<vtkIdType>(i), mesh.normals[i].data());
    poly->GetPointData()->SetNormals(normals);
  }
  vtkNew<vtkCellArray> polys;
  polys->AllocateExact(static_cast<vtkIdType>(mesh.triangles.size()), static_cast<vtkIdType>(3 * mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  poly->SetPolys(polys);
  vtkNew<vtkPLYWriter> writer;
  writer->SetInputData(poly);
  writer->SetFileName(path.c_str());
  writer->SetFileTypeToBinary();
  writer->SetDataByteOrderToLittleEndian();
  writer->AddComment("facereg mesh, LPS mm");
  if (writer->Write() != 1 || writer->GetErrorCode() != 0) throw InputError(path + ": cannot write");
}

Mesh read_ply(const std::string& path) {
  const PlyHeader header = checked_header(path);
  const unsigned long long nv = declared(header, "vertex"), nf = declared(header, "face");
  vtkObject::GlobalWarningDisplayOff();  // VTK's messages would be a second stderr line; ours names the file
  vtkNew<vtkPLYReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  if (reader->GetErrorCode() != 0 || static_cast<unsigned long long>(poly->GetNumberOfPoints()) != nv ||
      static_cast<unsigned long long>(poly->GetNumberOfPolys()) != nf)
    throw InputError(path + ": truncated or unreadable (VTK read " + std::to_string(poly->GetNumberOfPoints()) + " of " +
                     std::to_string(nv) + " vertices, " + std::to_string(poly->GetNumberOfPolys()) + " of " + std::to_string(nf) +
                     " faces)");
  Mesh mesh;
  mesh.vertices.resize(nv);
  for (vtkIdType i = 0; i < static_cast<vtkIdType>(nv); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    mesh.vertices[i] = Vec3(p[0], p[1], p[2]).cast<float>();
  }
  if (vtkDataArray* normals = poly->GetPointData()->GetNormals()) {
    mesh.normals.resize(nv);
    for (vtkIdType i = 0; i < static_cast<vtkIdType>(nv); ++i) {
      double n[3];
      normals->GetTuple(i, n);
      mesh.normals[i] = Vec3(n[0], n[1], n[2]).cast<float>();
    }
  }
  vtkCellArray* polys = poly->GetPolys();
  check_body_size(header, static_cast<size_t>(polys->GetNumberOfConnectivityIds()), path);
  mesh.triangles.reserve(nf);
  vtkNew<vtkIdList> cell;
  for (polys->InitTraversal(); polys->GetNextCell(cell);) {
    if (cell->GetNumberOfIds() != 3) throw InputError(path + ": only triangles are supported");
    std::array<int, 3> t{};
    for (int c = 0; c < 3; ++c) {
      const vtkIdType v = cell->GetId(c);
      if (v < 0 || static_cast<unsigned long long>(v) >= nv) throw InputError(path + ": face index out of range");
      t[c] = static_cast<int>(v);
    }
    mesh.triangles.push_back(t);
  }
  return mesh;
}

}  // namespace facereg::vtk_variant
