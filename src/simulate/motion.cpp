// A moving head: drift, breathing, jumps, a swapped head (motion.hpp).
#include "facereg/simulate/motion.hpp"

#include <cmath>
#include <random>
#include <sstream>

#include "facereg/core/error.hpp"

namespace facereg {
namespace {

constexpr double kDeg = M_PI / 180.0;

[[noreturn]] void bad(const std::string& item, const std::string& what) { throw InputError("--motion \"" + item + "\": " + what); }

std::vector<double> numbers(const std::string& item, const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string field;
  while (std::getline(ss, field, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(field, &used);
    } catch (const std::exception&) {
      bad(item, "\"" + field + "\" is not a number");
    }
    if (used != field.size() || !std::isfinite(v)) bad(item, "\"" + field + "\" is not a number");
    out.push_back(v);
  }
  return out;
}

// Unit vectors drawn from one seeded stream (the standard fixes mt19937_64's output; the
// Gaussian is built here, not by std::normal_distribution, whose output differs between libraries).
class Directions {
 public:
  explicit Directions(uint64_t seed) : rng_(seed ^ 0x6d6f74696f6eULL) {}
  double uniform() { return (static_cast<double>(rng_() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
  Vec3 unit() {
    Vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = std::sqrt(-2.0 * std::log(uniform())) * std::cos(2 * M_PI * uniform());
    return v.normalized();
  }

 private:
  std::mt19937_64 rng_;
};

Rigid about(const Vec3& pivot, const Mat3& rotation, const Vec3& translation) {
  Rigid t = Rigid::Identity();
  t.linear() = rotation;
  t.translation() = pivot - rotation * pivot + translation;
  return t;
}

}  // namespace

MotionSpec parse_motion_spec(const std::string& spec) {
  MotionSpec m;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ';')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos) bad(item, "expected NAME=VALUES (drift, breathing, jump, swap, fps)");
    const std::string name = item.substr(0, eq);
    const std::vector<double> v = numbers(item, item.substr(eq + 1));
    auto need = [&](size_t lo, size_t hi) {
      if (v.size() < lo || v.size() > hi) bad(item, "expected " + std::to_string(lo) + ".." + std::to_string(hi) + " numbers");
    };
    if (name == "drift") {
      need(2, 2);
      if (!(v[0] >= 0 && v[0] <= 50 && v[1] >= 0 && v[1] <= 30)) bad(item, "drift must be 0..50 mm/s and 0..30 deg/s");
      m.drift_mm_per_s = v[0];
      m.drift_deg_per_s = v[1];
    } else if (name == "breathing") {
      need(2, 2);
      if (!(v[0] >= 0 && v[0] <= 20 && v[1] > 0 && v[1] <= 5)) bad(item, "breathing must be 0..20 mm at (0, 5] Hz");
      m.breathing_mm = v[0];
      m.breathing_hz = v[1];
    } else if (name == "jump") {
      if (v.size() != 1 && v.size() != 3) bad(item, "expected FRAME or FRAME,MM,DEG");
      if (!(v[0] >= 1 && v[0] == std::floor(v[0]))) bad(item, "the jump frame must be an integer >= 1");
      MotionSpec::Jump jump;
      jump.frame = static_cast<int>(v[0]);
      if (v.size() == 3) {
        if (!(v[1] >= 0 && v[1] <= 100 && v[2] >= 0 && v[2] <= 45)) bad(item, "a jump must be 0..100 mm and 0..45 deg");
        jump.mm = v[1];
        jump.deg = v[2];
      }
      m.jumps.push_back(jump);
    } else if (name == "swap") {
      need(1, 1);
      if (!(v[0] >= 0 && v[0] == std::floor(v[0]))) bad(item, "the swap frame must be an integer >= 0");
      m.swap_frame = static_cast<int>(v[0]);
    } else if (name == "fps") {
      need(1, 1);
      if (!(v[0] >= 1 && v[0] <= 1000)) bad(item, "fps must be 1..1000");
      m.fps = v[0];
    } else {
      bad(item, "unknown motion \"" + name + "\" (drift, breathing, jump, swap, fps)");
    }
  }
  return m;
}

Rigid head_motion(const MotionSpec& m, uint64_t seed, int frame, const Vec3& pivot) {
  const double t = frame / m.fps;
  Directions dir(seed);
  const Vec3 drift_dir = dir.unit(), drift_axis = dir.unit();
  // Breathing lifts and lowers a supine head: mostly along the optical axis, a little off it.
  const Vec3 breathing_dir = (Vec3(0, 0, 1) + 0.3 * dir.unit()).normalized();
  const double phase = 2 * M_PI * dir.uniform();
  Rigid motion = about(pivot, Eigen::AngleAxisd(m.drift_deg_per_s * t * kDeg, drift_axis).toRotationMatrix(),
                       m.drift_mm_per_s * t * drift_dir + m.breathing_mm * std::sin(2 * M_PI * m.breathing_hz * t + phase) * breathing_dir);
  for (const MotionSpec::Jump& jump : m.jumps) {
    const Vec3 jump_dir = dir.unit(), jump_axis = dir.unit();  // drawn for every jump: later ones stay put
    if (frame >= jump.frame)
      motion = about(motion * pivot, Eigen::AngleAxisd(jump.deg * kDeg, jump_axis).toRotationMatrix(), jump.mm * jump_dir) * motion;
  }
  return motion;
}

Rigid moving_pose(const Mesh& head, const SimulateOptions& options, const MotionSpec& spec, int frame) {
  const SimulatedPose still = simulated_pose(head, options);
  return head_motion(spec, options.seed, frame, still.ct_to_camera * still.head_centre_ct) * still.ct_to_camera;
}

MovingFrame simulate_moving_frame(const Mesh& skin, const Mesh* other_skin, const SimulateOptions& options, const MotionSpec& spec,
                                  int frame) {
  MovingFrame out;
  out.swapped = spec.swap_frame >= 0 && frame >= spec.swap_frame;
  if (out.swapped && !other_skin) throw InputError("--motion swap=" + std::to_string(spec.swap_frame) + " needs the other head");
  const Mesh& head = out.swapped ? *other_skin : skin;
  SimulateOptions o = options;
  o.head_motion = moving_pose(head, options, spec, frame) * simulated_pose(head, options).ct_to_camera.inverse();
  const SimulatedScene scene = render_scene(head, o);
  out.capture = simulate_frame(scene, o, frame);
  out.ct_to_camera = scene.pose.ct_to_camera;
  out.time_s = frame / spec.fps;
  return out;
}

}  // namespace facereg
