/// Z-buffer rasterisation of a triangle mesh: per pixel, the exact ray/surface hit
/// (depth, triangle, interpolated normal). One renderer serves the simulated camera
/// (pinhole) and the CT face picture (orthographic), so both see the same geometry. @file
#pragma once

#include "facereg/core/types.hpp"

namespace facereg {

/// Pinhole intrinsics in pixels (pixel centres at integer coordinates).
struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Vector2d project(const Vec3& p) const { return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy}; }
  Vec3 unproject(double u, double v, double z) const { return {(u - cx) / fx * z, (v - cy) / fy * z, z}; }
};

/// Orthographic view: pixel (x, y) looks along `forward` from origin + x*mm_per_px*right + y*mm_per_px*down.
struct OrthoView {
  Vec3 origin = Vec3::Zero();
  Vec3 right = Vec3::UnitX();
  Vec3 down = Vec3::UnitY();
  Vec3 forward = Vec3::UnitZ();
  double mm_per_px = 0.5;
  int width = 0;
  int height = 0;
  Vec3 pixel_ray_origin(double x, double y) const { return origin + x * mm_per_px * right + y * mm_per_px * down; }
};

/// Every surface is rendered whatever its winding (no back-face culling): the nearest hit along
/// each pixel-centre ray wins. Pinhole: triangles with a vertex nearer than 1 mm to the camera
/// are dropped (no near-plane clipping). Ortho: nearest along `forward`, including surfaces behind
/// the origin plane (negative depth), so place the origin in front of the mesh. `triangle == -1`
/// is the authoritative "no hit" flag.
struct RenderResult {
  Image<float> depth;   ///< pinhole: camera z (mm); ortho: distance along forward from the pixel origin; 0 = no hit
  Image<int> triangle;  ///< hit triangle index, -1 = none
  Image<Vec3f> normal;  ///< interpolated outward unit normal in the view frame (pinhole) or mesh frame (ortho)
};

/// Renders `mesh` transformed by `mesh_to_camera` into the pinhole camera.
RenderResult render_pinhole(const Mesh& mesh, const Rigid& mesh_to_camera, const PinholeCamera& camera);
/// Renders `mesh` (in its own frame) through the orthographic view.
RenderResult render_ortho(const Mesh& mesh, const OrthoView& view);

}  // namespace facereg
