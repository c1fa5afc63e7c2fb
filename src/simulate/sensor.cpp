// One D415 frame of a scene: correlated stereo depth noise, dropouts, quantisation, and the
// colour image (Lambertian skin and drape, sensor noise).
#include <algorithm>
#include <cmath>
#include <random>

#include "edge_mixing.hpp"
#include "facereg/simulate/simulate.hpp"
#include "random_streams.hpp"

namespace facereg {
namespace {

// Portable standard normals (std::normal_distribution differs between standard libraries, and
// a seed must give the same capture everywhere): Box-Muller on the 53-bit uniforms of mt19937_64.
class Normal {
 public:
  explicit Normal(std::mt19937_64& rng) : rng_(rng) {}
  double operator()() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u1 = uniform_open(), u2 = uniform_open();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * M_PI * u2);
    have_ = true;
    return r * std::cos(2 * M_PI * u2);
  }
  double uniform_open() { return sim_random::uniform_open(rng_); }

 private:
  std::mt19937_64& rng_;
  bool have_ = false;
  double spare_ = 0;
};

// A unit-variance Gaussian field correlated over the stereo matching window: white noise blurred
// by a Gaussian whose FWHM is the window (in output pixels), renormalised so each pixel has
// variance 1 exactly. Generated on a padded grid so borders are as correlated as the middle.
Image<float> correlated_field(int w, int h, double sigma_px, Normal& normal) {
  const int rad = std::max(1, static_cast<int>(std::ceil(3 * sigma_px)));
  std::vector<double> k(2 * rad + 1);
  double sum2 = 0;
  for (int i = -rad; i <= rad; ++i) {
    k[i + rad] = std::exp(-0.5 * i * i / (sigma_px * sigma_px));
    sum2 += k[i + rad] * k[i + rad];
  }
  const double norm = 1.0 / sum2;  // separable 2D blur of unit white noise: variance (sum k^2)^2
  const int pw = w + 2 * rad, ph = h + 2 * rad;
  std::vector<double> white(static_cast<size_t>(pw) * ph);
  for (double& v : white) v = normal();
  std::vector<double> tmp(static_cast<size_t>(w) * ph);
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      const double* row = &white[static_cast<size_t>(y) * pw + x];
      for (int i = 0; i <= 2 * rad; ++i) acc += k[i] * row[i];
      tmp[static_cast<size_t>(y) * w + x] = acc;
    }
  Image<float> out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      for (int i = 0; i <= 2 * rad; ++i) acc += k[i] * tmp[static_cast<size_t>(y + i) * w + x];
      out(x, y) = static_cast<float>(acc * norm);
    }
  return out;
}

uint8_t to_dn(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

using sim_random::kFrameTag;
using sim_random::kShineTag;
using sim_random::kStaticTag;
using sim_random::stream;

// Ointment and tear film are mirrors to the projector (it sits beside the lens): where the surface
// faces the camera its dots come back saturated or not at all, so the D415 matches nothing (a hole)
// or a reflection of the room (an outlier behind the surface, as a mirror image lies). The lobe's
// exponent, the hole rate 0.15 + 0.8 x lobe and 8 % outliers 2-15 mm deep are our choice, not a
// measurement (docs/simulator.md).
double specular_lobe(double cos_view) { return std::pow(std::max(0.0, cos_view), 30.0); }

// The noise correlation length is the matching window, converted from the depth mode's pixels to
// the rendered camera's by the ratio of focal lengths; FWHM = window -> sigma = window / 2.355.
double noise_sigma_px(const PinholeCamera& cam, const SimulateOptions& o) {
  return std::max(0.5, o.stereo_window_px / 2.355 * depth_mode_px_in_camera(cam, o));
}

// own = sqrt(share) * shared + sqrt(1 - share) * own: unit variance stays unit variance.
void mix_in(const Image<float>& shared, double share, Image<float>& own) {
  const float a = static_cast<float>(std::sqrt(share)), b = static_cast<float>(std::sqrt(1 - share));
  for (size_t i = 0; i < own.data.size(); ++i) own.data[i] = a * shared.data[i] + b * own.data[i];
}

// static_depth_noise for a scene rendered frame by frame (simulate --motion renders every frame
// at its own pose): the last one drawn, per thread, is kept (a pure function of these keys).
const Image<float>& static_noise_of(const PinholeCamera& cam, const SimulateOptions& o) {
  struct Key {
    uint64_t seed;
    int w, h;
    double share, sigma_px;
    bool operator==(const Key& k) const { return seed == k.seed && w == k.w && h == k.h && share == k.share && sigma_px == k.sigma_px; }
  };
  thread_local Key key{0, 0, 0, -1, 0};
  thread_local Image<float> field;
  const Key now{o.seed, cam.width, cam.height, o.static_noise_share, noise_sigma_px(cam, o)};
  if (!(now == key)) {
    field = static_depth_noise(cam, o);
    key = now;
  }
  return field;
}

// The unit's own depth error at pixel (x, y) as a factor on z (SimulateOptions::depth_bias_pct,
// depth_ring_pct): a global scale and a concentric ring about the principal point, whose shape is
// the flat-wall reports' (docs/simulator.md, "Depth bias"), in % of z at every distance.
double depth_error_factor(const PinholeCamera& cam, const SimulateOptions& o, int x, int y) {
  double f = 1.0 + o.depth_bias_pct / 100.0;
  if (o.depth_ring_pct != 0) {
    const double half_diagonal = 0.5 * std::hypot(cam.width, cam.height);
    const double r = std::hypot(x - cam.cx, y - cam.cy) / half_diagonal;
    f += o.depth_ring_pct / 200.0 * std::cos(2 * M_PI * r);
  }
  return f;
}

}  // namespace

Image<float> static_depth_noise(const PinholeCamera& cam, const SimulateOptions& o) {
  // S = sqrt(s) F0 + sqrt(1 - s) H, F0 frame 0's field and H independent: frame 0 (= F0) and
  // every later frame sqrt(s) S + sqrt(1 - s) T_k correlate by s, as any two later frames do.
  const double sigma_px = noise_sigma_px(cam, o);
  std::mt19937_64 rng0 = stream(o.seed, 0, kFrameTag), rng = stream(o.seed, 0, kStaticTag);
  Normal normal0(rng0), normal(rng);
  const Image<float> f0 = correlated_field(cam.width, cam.height, sigma_px, normal0);
  Image<float> h = correlated_field(cam.width, cam.height, sigma_px, normal);
  mix_in(f0, o.static_noise_share, h);
  return h;
}

Capture simulate_frame(const SimulatedScene& s, const SimulateOptions& o, int frame) {
  const PinholeCamera& cam = s.camera;
  const int w = cam.width, h = cam.height;
  // One stream per (seed, frame): the temporal noise, dropouts and colour noise of frames are
  // independent and any one can be regenerated alone.
  std::mt19937_64 rng = stream(o.seed, static_cast<uint32_t>(frame), kFrameTag);
  Normal normal(rng);

  Capture c;
  c.camera = cam;
  c.depth_scale = o.depth_scale;
  c.depth_focal_px = simulated_depth_focal_px(o);
  c.depth = Image<uint16_t>(w, h, 0);
  c.color = Image<Rgb>(w, h);

  // Depth: frame 0's noise is its own field; a later frame's mixes in the capture's static part.
  Image<float> field = correlated_field(w, h, noise_sigma_px(cam, o), normal);
  if (frame > 0 && o.static_noise_share > 0)
    mix_in(s.static_noise.empty() ? static_noise_of(cam, o) : s.static_noise, o.static_noise_share, field);
  const double unit_mm = o.depth_scale * 1000.0;
  const bool biased = o.depth_bias_pct != 0 || o.depth_ring_pct != 0;
  const HairLayout& hair = s.occluders.hair;
  std::mt19937_64 shine_rng = stream(o.seed, static_cast<uint32_t>(frame), kShineTag);  // its own: the other draws stay aligned
  Normal shine(shine_rng);
  const Image<float> mixed = mixed_depth_of_frame(s, o, frame);  // its own stream too
  const double min_z = simulated_min_z_mm(o);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool on_hair = s.label(x, y) == static_cast<uint8_t>(SceneLabel::kHair);
      const bool drop = normal.uniform_open() < (on_hair ? std::max(o.dropout, hair.dropout) : o.dropout);  // drawn for every pixel
      const bool shiny = !s.ointment.empty() && s.ointment(x, y);
      const double shine_u = shiny ? shine.uniform_open() : 1, shine_v = shiny ? shine.uniform_open() : 1;
      if (s.invalid(x, y) || drop || mixed(x, y) < 0) continue;
      const double z = mixed(x, y) > 0 ? mixed(x, y) : s.depth(x, y);
      if (z < min_z) continue;  // a mixed depth nearer than Min-Z: beyond the search range too
      const double z_seen = biased ? z * depth_error_factor(cam, o, x, y) : z;  // the sensor's error; the noise is z's
      const Vec3 ray = cam.unproject(x, y, 1.0).normalized();
      const double cos_inc = std::max(1e-6, -static_cast<double>(s.normal(x, y).cast<double>().dot(ray)));
      const double grazing = std::min(1.0 / cos_inc, o.grazing_noise_cap);
      const double gain = (s.noise_gain.empty() ? 1.0 : s.noise_gain(x, y)) * (on_hair ? hair.noise_gain : 1.0);
      double zn = z_seen + d415_depth_rms_mm(z, o) * gain * grazing * field(x, y);
      if (shiny) {
        const double lobe = specular_lobe(cos_inc);
        if (shine_u < 0.15 + 0.8 * lobe) continue;
        if (shine_v < 0.08) zn += 2 + 13 * (shine_v / 0.08);
      }
      const long units = std::lround(zn / unit_mm);
      if (units >= 1 && units <= 65535) c.depth(x, y) = static_cast<uint16_t>(units);
    }

  // Colour: a light 60 mm above the lens (the D415 sits under an OR lamp or ring light), Lambertian
  // reflectance, a little ambient, then per-channel sensor noise.
  // Other lamps, their shadows, a haze and shiny ointment when the options ask (appearance.hpp).
  const Lighting lit = lighting(o);
  const Vec3& light = lit.position_mm;
  const double ambient = lit.ambient;
  const Vec3& skin = o.skin_colour;
  const Vec3 background(70, 125, 150), tube(205, 220, 228), hose(95, 145, 205), headrest(72, 74, 80);
  constexpr double kVeilDn = 200;  // a lit plastic cover in front of the lens scatters the room's light
  auto albedo_of = [&](SceneLabel l) -> const Vec3& {
    switch (l) {
      case SceneLabel::kSkin:
        return skin;
      case SceneLabel::kTube:
      case SceneLabel::kPilotLine:  // the same clear PVC
        return tube;
      case SceneLabel::kHose:
        return hose;
      case SceneLabel::kTape:
        return s.occluders.tape.colour;
      case SceneLabel::kEyePad:
        return s.occluders.eye_pads.colour;
      case SceneLabel::kDrape:
        return s.occluders.drape.colour;
      case SceneLabel::kHeadrest:
        return headrest;
      case SceneLabel::kHair:
        return s.occluders.hair.colour;
      case SceneLabel::kCap:
        return s.occluders.cap.colour;
      case SceneLabel::kBackground:
        break;
    }
    return background;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec3 p = cam.unproject(x, y, s.depth(x, y));
      const Vec3 l = (light - p).normalized();
      const bool in_shadow = !s.shadow.empty() && s.shadow(x, y);
      const double lambert = in_shadow ? 0.0 : std::max(0.0, static_cast<double>(s.normal(x, y).cast<double>().dot(l)));
      const Vec3& albedo = albedo_of(static_cast<SceneLabel>(s.label(x, y)));
      Vec3 v = albedo * (ambient + (1 - ambient) * lambert);
      if (!s.ointment.empty() && s.ointment(x, y) && !in_shadow) {  // the lamp's highlight (Blinn-Phong)
        const Vec3 half = (l - p.normalized()).normalized();
        v += Vec3::Constant(150.0 * std::pow(std::max(0.0, static_cast<double>(s.normal(x, y).cast<double>().dot(half))), 40.0));
      }
      if (o.haze > 0) v = (1 - o.haze) * v + Vec3::Constant(o.haze * kVeilDn);
      const double nr = normal(), ng = normal(), nb = normal();
      c.color(x, y) = {to_dn(v.x() + o.color_noise_dn * nr), to_dn(v.y() + o.color_noise_dn * ng), to_dn(v.z() + o.color_noise_dn * nb)};
    }
  return c;
}

Simulation simulate(const Mesh& skin, const SimulateOptions& options) {
  Simulation sim;
  sim.scene = render_scene(skin, options);
  if (options.frames > 1 && options.static_noise_share > 0) sim.scene.static_noise = static_depth_noise(sim.scene.camera, options);
  sim.frames.reserve(options.frames);
  for (int f = 0; f < options.frames; ++f) sim.frames.push_back(simulate_frame(sim.scene, options, f));
  return sim;
}

}  // namespace facereg
