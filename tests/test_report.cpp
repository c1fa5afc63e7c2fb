// The report page: an accepted and a refused registration opened in headless Chromium (every
// image decodes, no console error, every verdict rule listed, the failed one marked), the
// overlay's CT outline on the face's depth edge, `facereg report` rebuilding the same page.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facereg/capture/capture.hpp"
#include "facereg/core/select.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/report/pictures.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/verdict/verdict.hpp"
#include "reg_fixture.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(slurp(path)); }

Rigid rigid_of(const nlohmann::json& rows) {
  Rigid t;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = rows[r][c].get<double>();
  return t;
}

// Headless Chromium, bounded in time. The flags keep it off the network and out of any profile.
test::RunResult chromium(const std::string& args) {
  const std::string profile = test::scratch_dir("report_chromium_profile_" + std::to_string(::getpid()));
  return test::run_command(
      "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking "
      "--disable-component-update --disable-sync --enable-logging=stderr --v=0 --user-data-dir=" +
      profile + " " + args);
}

// Chromium's stderr logs what the page writes to the console as "CONSOLE(line)".
bool has_console_message(const std::string& err) { return err.find("CONSOLE") != std::string::npos; }

// The page under a probe: a copy with a script that, once everything loaded, writes into the
// DOM which images decoded, the verdict rows, and any error event (the report itself has none).
nlohmann::json probe_page(const std::string& html_path, std::string* console) {
  std::string html = slurp(html_path);
  const std::string script = R"(<script>
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push(String(e.message || (e.target && e.target.id))); }, true);
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var rows = function (sel) { return Array.prototype.map.call(document.querySelectorAll(sel), function (r) { return r.getAttribute('data-rule'); }); };
  var out = document.createElement('pre');
  out.id = 'probe';
  out.textContent = JSON.stringify({images: imgs.length,
    undecoded: imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).map(function (i) { return i.id; }),
    rules: rows('#verdict tr[data-rule]'), failed: rows('#verdict tr.failed'), errors: window.__errors});
  document.body.appendChild(out);
});
</script>)";
  const size_t head = html.find("<head>");
  EXPECT_NE(head, std::string::npos);
  html.insert(head + 6, script);
  const std::string probe = html_path + ".probe.html";
  std::ofstream(probe) << html;
  const auto r = chromium("--virtual-time-budget=10000 --dump-dom file://" + fs::absolute(probe).string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  *console = r.err;
  const size_t a = r.out.find("<pre id=\"probe\">"), b = r.out.find("</pre>", a);
  if (a == std::string::npos || b == std::string::npos) {
    ADD_FAILURE() << "no probe result in the DOM:\n" << r.out.substr(0, 2000);
    return {};
  }
  std::string text = r.out.substr(a + 16, b - a - 16);
  for (size_t p; (p = text.find("&quot;")) != std::string::npos;) text.replace(p, 6, "\"");
  return nlohmann::json::parse(text);
}

const std::vector<std::string> kRules = {"face_points", "converged",  "fine_vs_coarse", "inliers", "noise_ratio", "biased_cells",
                                         "cell_chi2",   "tre_spread", "precision",      "overlap", "landmarks",   "free_space"};

void expect_page_ok(const std::string& html, const std::string& failed_rule, int images) {
  std::string console;
  const nlohmann::json p = probe_page(html, &console);
  EXPECT_FALSE(has_console_message(console)) << console;
  EXPECT_TRUE(p["errors"].empty()) << p.dump();
  EXPECT_EQ(p["images"].get<int>(), images) << p.dump();
  EXPECT_TRUE(p["undecoded"].empty()) << p.dump();
  for (const auto& rule : kRules)
    EXPECT_NE(std::find(p["rules"].begin(), p["rules"].end(), rule), p["rules"].end()) << rule << " missing: " << p.dump();
  if (failed_rule.empty())
    EXPECT_TRUE(p["failed"].empty()) << p.dump();
  else
    EXPECT_EQ(p["failed"], nlohmann::json::array({failed_rule})) << p.dump();
}

// The face's depth edge in the simulated scene (exact depth, drape behind the head): the near
// side of a jump of more than 10 mm.
Image<uint8_t> depth_edge(const Image<float>& depth) {
  Image<uint8_t> edge(depth.width, depth.height, 0);
  for (int y = 1; y + 1 < depth.height; ++y)
    for (int x = 1; x + 1 < depth.width; ++x)
      for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}})
        if (depth(x + dx, y + dy) - depth(x, y) > 10.0f) edge(x, y) = 1;
  return edge;
}

// Distance (px) from each outline pixel to the nearest edge pixel.
std::vector<double> outline_to_edge_px(const Image<uint8_t>& outline, const Image<uint8_t>& edge) {
  std::vector<uint8_t> not_edge(edge.data.size());
  for (size_t i = 0; i < edge.data.size(); ++i) not_edge[i] = edge.data[i] ? 0 : 1;
  const auto d2 = squared_distance_to_zero(not_edge, {edge.width, edge.height, 1}, Vec3::Ones());
  std::vector<double> d;
  for (size_t i = 0; i < outline.data.size(); ++i)
    if (outline.data[i]) d.push_back(std::sqrt(d2[i]));
  return d;
}

double fraction_within(const std::vector<double>& d, double px) {
  return static_cast<double>(std::count_if(d.begin(), d.end(), [&](double v) { return v <= px; })) / static_cast<double>(d.size());
}

TEST(ReportCli, AcceptedAndRefusedPagesInChromium) {
  const auto& ct = test::prepared_ct();
  const std::string model = test::scratch_dir("report_ct_model");
  auto r = test::run_cli("ct-face --ct " + test::sample_nrrd() + " --out " + model);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // Accepted: a simulated capture of the CT's own skin, turned 12 deg (not a pose tuned on).
  SimulateOptions so;
  so.yaw_deg = 12;
  so.pitch_deg = -5;
  so.seed = 33;
  const Simulation sim = simulate(ct.skin, so);
  const std::string cap = test::scratch_dir("report_genuine");
  write_capture(cap, sim.frames[0], 0);
  const std::string out = test::scratch_dir("report_genuine_out");
  r = test::run_cli("register --ct-model " + model + " --capture " + cap + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out + "/report.html"));
  const auto j = read_json(out + "/registration.json");
  ASSERT_EQ(j["verdict_rules"].size(), 16u);    // 14 rules; fine_vs_coarse and tre_spread have two rows each
  expect_page_ok(out + "/report.html", "", 8);  // overlay, zoom, residuals, bar, 3 slices, landmarks

  // The overlay is right: the CT outline drawn through the registered pose lies on the face's
  // depth edge; the same outline 4 mm to the side does not (the check can fail).
  const Rigid pose = rigid_of(j["ct_to_camera"]);
  const Image<uint8_t> edge = depth_edge(sim.scene.depth);
  const auto d = outline_to_edge_px(render_outline(render_pinhole(ct.skin, pose, sim.scene.camera)), edge);
  ASSERT_GT(d.size(), 500u);
  std::printf("outline to depth edge: %zu px, %.1f %% within 2 px, 99th percentile %.2f px, max %.2f px\n", d.size(),
              100 * fraction_within(d, 2.0), quantile(d, 0.99), quantile(d, 1.0));
  EXPECT_GE(fraction_within(d, 2.0), 0.99);
  Rigid shifted = pose;
  shifted.translation().x() += 4.0;
  const auto ds = outline_to_edge_px(render_outline(render_pinhole(ct.skin, shifted, sim.scene.camera)), edge);
  std::printf("shifted 4 mm: %.1f %% within 2 px\n", 100 * fraction_within(ds, 2.0));
  EXPECT_LT(fraction_within(ds, 2.0), 0.8);

  // Refused: another head. The page shows the tried pose, the failed rule marked.
  const Mesh other = warp_head(ct.skin, ct.head_centre, Vec3(1.07, 0.94, 1.05), {ct.nose_tip + Vec3(0, 5, 45)}, 3.0, 12.0);
  const std::string wcap = test::scratch_dir("report_wrong");
  write_capture(wcap, simulate(other, SimulateOptions{}).frames[0], 0);
  const std::string wout = test::scratch_dir("report_wrong_out");
  r = test::run_cli("register --ct-model " + model + " --capture " + wcap + " --out " + wout);
  ASSERT_EQ(r.exit_code, 3) << r.err;
  const auto wj = read_json(wout + "/registration.json");
  EXPECT_FALSE(wj.contains("ct_to_camera"));
  ASSERT_TRUE(wj.contains("tried_ct_to_camera"));
  const std::string rule = wj["failed_rule"];
  // The surface search's pose, refused: no landmark pairs to draw.
  expect_page_ok(wout + "/report.html", rule, wj["landmarks"]["ids"].empty() ? 7 : 8);
  EXPECT_NE(slurp(wout + "/report.html").find(wj["reason"].get<std::string>()), std::string::npos);

  // `facereg report` rebuilds the same page from registration.json alone.
  r = test::run_cli("report --registration " + wout + "/registration.json --out " + wout + "/rebuilt.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(wout + "/rebuilt.html"), slurp(wout + "/report.html"));

  // --no-report: no page, and no stale one left from the run before.
  r = test::run_cli("register --ct-model " + model + " --capture " + wcap + " --out " + wout + " --no-report");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_FALSE(fs::exists(wout + "/report.html"));
}

TEST(ReportCli, ChromiumProbeSeesConsoleErrors) {
  // The console check above means something only if a page that does write to the console is seen.
  const std::string dir = test::scratch_dir("report_console_probe");
  std::ofstream(dir + "/bad.html") << "<!DOCTYPE html><html><body><script>console.error('probe error')</script></body></html>";
  const auto r = chromium("--dump-dom file://" + dir + "/bad.html");
  EXPECT_TRUE(has_console_message(r.err)) << r.err;
}

TEST(Verdict, ChecksAgreeWithDecide) {
  // The report's table and the verdict are one rule set: decide() refuses on the first failing row.
  Evidence e;
  e.face_points = 5000;
  e.fine_converged = true;
  e.inlier_fraction = 0.95;
  e.noise_ratio = 0.9;
  e.overlap = 0.9;
  e.tre_spread_mm = 0.5;
  e.landmark_residual_mm = 8;
  std::vector<std::pair<const char*, void (*)(Evidence&)>> spoil = {
      {"", [](Evidence&) {}},
      {"face_points", [](Evidence& x) { x.face_points = 10; }},
      {"converged", [](Evidence& x) { x.fine_converged = false; }},
      {"fine_vs_coarse", [](Evidence& x) { x.fine_coarse_translation_mm = 50; }},
      {"inliers", [](Evidence& x) { x.inlier_fraction = 0.5; }},
      {"noise_ratio", [](Evidence& x) { x.noise_ratio = 2; }},
      {"shape_scale",
       [](Evidence& x) {
         x.shape_scale = Vec3(1, 1.05, 1);
         x.shape_scale_se = Vec3(0.01, 0.01, 0.01);
       }},
      {"depth_scale",
       [](Evidence& x) {
         x.depth_scale = 1.01;  // 10 standard errors, 5 mm at 500 mm
         x.depth_scale_se = 0.001;
         x.face_range_mm = 500;
       }},
      {"tre_spread", [](Evidence& x) { x.tre_spread_mm = 3; }},
      {"precision", [](Evidence& x) { x.predicted_spread_mm = 1; }},
      {"overlap", [](Evidence& x) { x.overlap = 0.2; }},
      {"landmarks", [](Evidence& x) { x.landmark_residual_mm = 40; }},
      {"free_space", [](Evidence& x) { x.free_space_fraction = 0.2; }},
  };
  for (const auto& [rule, f] : spoil) {
    Evidence x = e;
    f(x);
    const Verdict v = decide(x);
    EXPECT_EQ(v.rule, rule);
    const auto rows = verdict_checks(x);
    const auto first = std::find_if(rows.begin(), rows.end(), [](const RuleCheck& c) { return !c.pass; });
    EXPECT_EQ(first == rows.end() ? std::string() : first->rule, rule);
  }
}

}  // namespace
}  // namespace facereg
