#include "facereg/pipeline/skin_crop.hpp"

#include "face_pixels.hpp"

namespace facereg {

SkinColour forehead_skin_colour(const CtModel& model, const Capture& cap, const std::vector<Vec3>& points, const Rigid& ct_to_camera,
                                const SkinColourOptions& o) {
  const Rigid cam_to_ct = ct_to_camera.inverse();
  const FaceRegion forehead = forehead_region(model.region.frame);
  std::vector<Eigen::Vector2i> reference, face;
  for (const Vec3& p : points) {
    const Vec3 q = cam_to_ct * p;
    if (forehead.contains(q)) reference.push_back(nearest_pixel(cap.camera, p));
    if (model.region.contains(q)) face.push_back(nearest_pixel(cap.camera, p));
  }
  size_t in_locus = 0;
  const SkinColour colour = learn_skin_colour(cap, reference, o, &in_locus);
  // A forehead that is not skin-coloured is covered (a surgical cap, a drape over the head): its
  // colour would make the skin itself "not skin". Then the face's pixels in the skin locus teach
  // the skin's colour, as the surface search learns it (register.cpp), and the cover is left out.
  if (2 * in_locus >= colour.reference_pixels) return colour;
  SkinColour from_face = learn_skin_colour_in_locus(cap, face, o);
  from_face.from_face = true;
  return from_face;
}

FaceCrop crop_skin_face(const CtModel& model, const Capture& cap, const std::vector<Vec3>& points, const Rigid& ct_to_camera,
                        const SkinColour& colour, size_t max_points, const SkinColourOptions& o, Image<uint8_t>* not_skin_out) {
  // Judged only where the CT face's target (the region and its margin) falls under the pose: the
  // smoothing is find_not_skin's cost.
  Eigen::AlignedBox2i face_box;
  for (const Vec3f& q : model.target.points) face_box.extend(nearest_pixel(cap.camera, ct_to_camera * q.cast<double>()));
  face_box.min().array() -= 8;  // a face point off the CT skin (a wrong pose, tape) may project beside it
  face_box.max().array() += 8;
  Image<uint8_t> not_skin = find_not_skin(cap, colour, o, &face_box);
  FaceCrop crop =
      crop_face(model, points, ct_to_camera, max_points, [&](const Vec3& p) { return marked(not_skin, nearest_pixel(cap.camera, p)); });
  if (not_skin_out) *not_skin_out = std::move(not_skin);
  return crop;
}

}  // namespace facereg
