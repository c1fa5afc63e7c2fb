// Skin surface on the sample CT: the head alone (one piece, no headrest), outward normals,
// vertices on the HU iso-surface, whatever the direction matrix.
#include <cmath>
#include <fstream>
#include <iterator>
#include <numeric>

#include "ct_sample.hpp"
#include "facereg/core/error.hpp"
#include "facereg/skin/mesh_io.hpp"
#include "facereg/skin/skin.hpp"
#include "test_support.hpp"

namespace facereg::test {
namespace {

// Pieces of HU > 200 (6-connected): the skull is the largest; the headrest arc, bone-bright
// too, is a separate large piece. Labels per voxel (0 = not bright) and voxel counts per label.
std::vector<int> bright_pieces(const Volume& v, std::vector<size_t>& sizes) {
  std::vector<int> label(v.voxel_count(), 0);
  std::vector<size_t> stack;
  sizes.assign(1, 0);
  for (size_t seed = 0; seed < v.voxel_count(); ++seed) {
    if (v.values[seed] <= 200 || label[seed]) continue;
    const int id = static_cast<int>(sizes.size());
    size_t count = 0;
    label[seed] = id;
    stack.push_back(seed);
    while (!stack.empty()) {
      const size_t idx = stack.back();
      stack.pop_back();
      ++count;
      const int i = static_cast<int>(idx % v.size[0]), j = static_cast<int>((idx / v.size[0]) % v.size[1]),
                k = static_cast<int>(idx / (static_cast<size_t>(v.size[0]) * v.size[1]));
      const int nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
      for (const auto& n : nb) {
        if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= v.size[0] || n[1] >= v.size[1] || n[2] >= v.size[2]) continue;
        const size_t m = v.index(n[0], n[1], n[2]);
        if (v.values[m] > 200 && !label[m]) label[m] = id, stack.push_back(m);
      }
    }
    sizes.push_back(count);
  }
  return label;
}

struct HeadrestCheck {
  double max_skin_to_skull_mm = 0;
  double min_headrest_to_skin_mm = 1e9;
  double max_headrest_to_skull_mm = 0;
  size_t headrest_voxels = 0;
};

// Numbers from the sample: the skin reaches 31.7 mm from the skull (auricles; nose tip less),
// so every skin point lies within 35 mm of it. Bright pieces off the skull are either tiny
// (teeth, a calcified speck in an auricle: < 1000 voxels) or the headrest arc (44k voxels,
// 23-57 mm from the skull, >= 13 mm from the skin). A skin that took the arc in would both
// come near its voxels and reach beyond 35 mm.
HeadrestCheck check_headrest(const Volume& v, const Mesh& skin) {
  std::vector<size_t> sizes;
  const std::vector<int> label = bright_pieces(v, sizes);
  const int skull = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<Vec3> skull_points, headrest_points;
  for (int k = 0; k < v.size[2]; ++k)
    for (int j = 0; j < v.size[1]; ++j)
      for (int i = 0; i < v.size[0]; ++i) {
        const int l = label[v.index(i, j, k)];
        if (l == skull) skull_points.push_back(v.to_physical(Vec3(i, j, k)));
        if (l > 0 && l != skull && sizes[l] >= 1000) headrest_points.push_back(v.to_physical(Vec3(i, j, k)));
      }
  const NearestPoint to_skull(skull_points);
  std::vector<Vec3> vertices;
  for (const auto& p : skin.vertices) vertices.push_back(p.cast<double>());
  const NearestPoint to_skin(vertices);
  HeadrestCheck c;
  c.headrest_voxels = headrest_points.size();
  for (const auto& p : vertices) c.max_skin_to_skull_mm = std::max(c.max_skin_to_skull_mm, to_skull.distance(p));
  for (const auto& p : headrest_points) {
    c.min_headrest_to_skin_mm = std::min(c.min_headrest_to_skin_mm, to_skin.distance(p));
    c.max_headrest_to_skull_mm = std::max(c.max_headrest_to_skull_mm, to_skull.distance(p));
  }
  return c;
}

TEST(Skin, ExtractsTheHeadAlone) {
  SkinInfo info;
  const Mesh skin = extract_skin(sample_ct(), {}, &info);
  EXPECT_EQ(mesh_pieces(skin), 1);
  EXPECT_GT(skin.triangles.size(), 150000u);
  EXPECT_NEAR(info.iso_hu, -485, 30);    // midway between air (-995) and soft tissue (+25)
  EXPECT_GT(info.head_volume_ml, 2800);  // upper lip to vertex
  EXPECT_LT(info.head_volume_ml, 3800);
  const HeadrestCheck c = check_headrest(sample_ct(), skin);
  EXPECT_GT(c.headrest_voxels, 40000u);         // the arc is there in the CT...
  EXPECT_GT(c.max_headrest_to_skull_mm, 50.0);  // ...beyond the 35 mm bound...
  EXPECT_GT(c.min_headrest_to_skin_mm, 8.0);    // ...and nowhere near the skin
  EXPECT_LT(c.max_skin_to_skull_mm, 35.0);
  // The auricles survive the opening (it would shave them to 81/86 mm): skin reaches > 90 mm each side.
  float lo = 0, hi = 0;
  for (const auto& p : skin.vertices) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
  EXPECT_LT(lo, -90.0f);
  EXPECT_GT(hi, 92.0f);
}

TEST(Skin, HeadrestBridgedToTheHeadIsStillDropped) {
  // A 4 mm rod of soft tissue from the back of the head to the headrest arc.
  Volume v = sample_ct();
  // From inside the back of the head to the nearest arc voxel in that axial plane.
  const Vec3 from(0, 100, 80);
  Vec3 to = from;
  double best = 1e9;
  for (int j = 0; j < v.size[1]; ++j)
    for (int i = 0; i < v.size[0]; ++i) {
      const Vec3 p = v.to_physical(Vec3(i, j, std::lround(v.to_index(from).z())));
      if (v.at(i, j, std::lround(v.to_index(from).z())) > 200 && std::abs(p.x()) > 75 && p.y() > 40 && (p - from).norm() < best)
        best = (p - from).norm(), to = p;
    }
  ASSERT_LT(best, 120.0) << "no headrest arc in the plane";
  for (int k = 0; k < v.size[2]; ++k)
    for (int j = 0; j < v.size[1]; ++j)
      for (int i = 0; i < v.size[0]; ++i) {
        const Vec3 p = v.to_physical(Vec3(i, j, k));
        const double t = std::clamp((p - from).dot(to - from) / (to - from).squaredNorm(), 0.0, 1.0);
        if ((p - (from + t * (to - from))).norm() < 2.0) v.values[v.index(i, j, k)] = std::max(v.values[v.index(i, j, k)], 40.0f);
      }
  const Mesh skin = extract_skin(v);
  EXPECT_EQ(mesh_pieces(skin), 1);
  const HeadrestCheck c = check_headrest(v, skin);
  EXPECT_GT(c.min_headrest_to_skin_mm, 8.0);
  EXPECT_LT(c.max_skin_to_skull_mm, 35.0);
}

// Outward normals, winding agreeing with them, vertices on the iso-surface.
void expect_well_formed(const Volume& v, const Mesh& skin, double iso) {
  ASSERT_EQ(skin.normals.size(), skin.vertices.size());
  Vec3 centroid = Vec3::Zero();
  for (const auto& p : skin.vertices) centroid += p.cast<double>();
  centroid /= static_cast<double>(skin.vertices.size());
  size_t away = 0, air_outside = 0, tissue_inside = 0, probed = 0, on_iso = 0, unit = 0;
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3 p = skin.vertices[i].cast<double>(), n = skin.normals[i].cast<double>();
    unit += std::abs(n.norm() - 1) < 1e-3;
    away += n.dot(p - centroid) > 0;
    const double h = hu_at(v, p);
    on_iso += std::abs(h - iso) < 5.0;
    const double out = hu_at(v, p + 1.0 * n), in = hu_at(v, p - 1.0 * n);
    if (std::isnan(out) || std::isnan(in)) continue;
    ++probed;
    air_outside += out < iso;
    tissue_inside += in > iso;
  }
  const double nv = static_cast<double>(skin.vertices.size());
  EXPECT_EQ(unit, skin.vertices.size());
  EXPECT_GT(away / nv, 0.9);
  EXPECT_GT(air_outside / double(probed), 0.97);
  EXPECT_GT(tissue_inside / double(probed), 0.97);
  EXPECT_GT(on_iso / nv, 0.95);
  size_t agree = 0;
  for (const auto& t : skin.triangles) {
    const Vec3f face = (skin.vertices[t[1]] - skin.vertices[t[0]]).cross(skin.vertices[t[2]] - skin.vertices[t[0]]);
    agree += face.dot(skin.normals[t[0]] + skin.normals[t[1]] + skin.normals[t[2]]) > 0;
  }
  EXPECT_EQ(agree, skin.triangles.size());  // counter-clockwise seen from outside
}

TEST(Skin, NormalsOutwardAndVerticesOnTheIsoSurface) {
  SkinInfo info;
  const Mesh skin = extract_skin(sample_ct(), {}, &info);
  expect_well_formed(sample_ct(), skin, info.iso_hu);
}

TEST(Skin, SameSurfaceWhenTheGridIsAReflection) {
  // The same voxels indexed with i reversed: the direction matrix has det -1.
  const Volume& v = sample_ct();
  Volume r = v;
  r.direction.col(0) = -v.direction.col(0);
  r.origin = v.to_physical(Vec3(v.size[0] - 1, 0, 0));
  for (int k = 0; k < v.size[2]; ++k)
    for (int j = 0; j < v.size[1]; ++j)
      for (int i = 0; i < v.size[0]; ++i) r.values[r.index(i, j, k)] = v.at(v.size[0] - 1 - i, j, k);
  ASSERT_LT(r.direction.determinant() * v.direction.determinant(), 0);  // the sample is det -1 already
  SkinInfo info;
  const Mesh skin = extract_skin(r, {}, &info);
  expect_well_formed(r, skin, info.iso_hu);
  const Mesh& reference = sample_skin();
  EXPECT_EQ(skin.vertices.size(), reference.vertices.size());
  Eigen::AlignedBox3f a, b;
  for (const auto& p : skin.vertices) a.extend(p);
  for (const auto& p : reference.vertices) b.extend(p);
  EXPECT_LT((a.min() - b.min()).norm(), 1e-3);
  EXPECT_LT((a.max() - b.max()).norm(), 1e-3);
}

TEST(Skin, NoHeadIsAnInputError) {
  Volume air;
  air.size = {64, 64, 40};
  air.values.assign(air.voxel_count(), -1000.0f);
  EXPECT_THROW(extract_skin(air), InputError);
  // A 3 cm ball of tissue (14 mL) is not a head either.
  Volume ball = air;
  for (int k = 0; k < 40; ++k)
    for (int j = 0; j < 64; ++j)
      for (int i = 0; i < 64; ++i)
        if ((Vec3(i, j, k) - Vec3(32, 32, 20)).norm() < 15) ball.values[ball.index(i, j, k)] = 40;
  try {
    extract_skin(ball);
    ADD_FAILURE() << "a ball was taken for a head";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no head"), std::string::npos) << e.what();
  }
}

TEST(Skin, SampledPointsCoverTheSurfaceEvenly) {
  const Mesh& skin = sample_skin();
  double area = 0;
  for (const auto& t : skin.triangles)
    area += 0.5 * (skin.vertices[t[1]] - skin.vertices[t[0]]).cross(skin.vertices[t[2]] - skin.vertices[t[0]]).norm();
  const PointCloud cloud = sample_surface(skin, 2.0);
  ASSERT_TRUE(cloud.has_normals());
  // One point per 2 mm grid cell the surface crosses: between 1 and 2 per 4 mm^2 of area.
  EXPECT_GT(cloud.size(), area / 4.0 * 0.9);
  EXPECT_LT(cloud.size(), area / 4.0 * 2.0);
  std::vector<Vec3> vertices;
  for (const auto& p : skin.vertices) vertices.push_back(p.cast<double>());
  const NearestPoint near(vertices);
  const NearestPoint self(cloud.points);
  size_t off = 0;
  for (size_t i = 0; i < cloud.size(); i += 10) {
    off += near.distance(cloud.points[i]) > 2.0;
    EXPECT_NEAR(cloud.normals[i].norm(), 1.0, 1e-6);
  }
  EXPECT_EQ(off, 0u);
  EXPECT_EQ(sample_surface(skin, 2.0).points.front(), cloud.points.front());  // deterministic
}

TEST(Skin, PlyRoundTrip) {
  const Mesh& skin = sample_skin();
  const std::string path = scratch_dir("skin_ply") + "/skin.ply";
  write_ply(skin, path);
  const Mesh back = read_ply(path);
  ASSERT_EQ(back.vertices.size(), skin.vertices.size());
  ASSERT_EQ(back.triangles.size(), skin.triangles.size());
  EXPECT_EQ(back.vertices[1234], skin.vertices[1234]);
  EXPECT_EQ(back.normals[77], skin.normals[77]);
  EXPECT_EQ(back.triangles.back(), skin.triangles.back());
}

// A header whose counts the file cannot hold (a lying or wrapped vertex count, a cut file) is
// an InputError before anything is allocated, not a heap overflow or an 11 GB allocation.
TEST(Skin, PlyWithLyingCountsIsAnInputError) {
  Mesh tri;
  tri.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.normals.assign(3, Vec3f(0, 0, 1));
  tri.triangles = {{0, 1, 2}};
  const std::string dir = scratch_dir("skin_ply_bad");
  write_ply(tri, dir + "/ok.ply");
  std::ifstream in(dir + "/ok.ply", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(read_ply(dir + "/ok.ply").vertices.size(), 3u);
  auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir + "/" + name, std::ios::binary) << content;
    return dir + "/" + name;
  };
  std::string lying = bytes;
  lying.replace(lying.find("element vertex 3"), 16, "element vertex 3074457345618258603");
  std::string many_faces = bytes;
  many_faces.replace(many_faces.find("element face 1"), 14, "element face 99999999999");
  for (const std::string& path :
       {write("lying.ply", lying), write("faces.ply", many_faces), write("cut.ply", bytes.substr(0, bytes.size() - 5))}) {
    try {
      read_ply(path);
      ADD_FAILURE() << path << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace facereg::test
