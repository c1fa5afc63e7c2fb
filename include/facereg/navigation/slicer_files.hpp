/// The registration as files 3D Slicer loads (docs/navigation.md derives the conventions):
/// two ITK transform files, named by what they do in Slicer once applied, and the camera's
/// face points as a model in the camera frame. @file
#pragma once

#include <string>
#include <vector>

#include "facereg/core/types.hpp"

namespace facereg {

/// Holds ct_to_camera (LPS). Slicer makes it the node's transform *from* parent, so applied to
/// a model in the camera frame (camera_face.vtk) it puts that model onto the CT.
inline constexpr const char* kCameraModelToCtFile = "camera_model_to_ct.tfm";
/// Holds camera_to_ct (LPS). Applied to the CT volume (or its models) it puts them into the camera frame.
inline constexpr const char* kCtVolumeToCameraFile = "ct_volume_to_camera.tfm";
/// The cropped camera face points, camera mm, VTK legacy polydata whose header says SPACE=LPS:
/// the camera's x, y, z are written as the file's L, P, S axes, the labelling both .tfm files assume.
inline constexpr const char* kCameraFaceModelFile = "camera_face.vtk";

/// F T F with F = diag(-1, -1, 1, 1): the same rigid transform with both its input and its
/// output axes relabelled from LPS to RAS (F is its own inverse, so this also maps RAS to LPS).
Mat4 lps_to_ras(const Mat4& transform);

/// Writes the three files into `out_dir`, each to a temporary name first and then renamed, so a
/// reader never sees half a file. Throws InputError naming the file that cannot be written.
void write_slicer_files(const Rigid& ct_to_camera, const std::vector<Vec3>& camera_face_points, const std::string& out_dir);

/// Removes the three files (and leftovers of an interrupted write) from `out_dir`: a run that
/// fails or refuses must not leave an earlier run's transform behind.
void remove_slicer_files(const std::string& out_dir);

}  // namespace facereg
