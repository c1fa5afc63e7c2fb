// Depth noise from the capture's own surface (depth_noise.hpp).
//
// Per window (W x W px): z(u, v) ~ quadric (6 terms), refit twice on the pixels within 3 robust
// sigma (1.4826 MAD), then sigma_w = the RMS of the residuals within 3 sigma. The stereo noise is correlated (Gaussian
// ACF rho(d) = exp(-d^2 / (4 s^2)) for noise blurred by a Gaussian of sigma s), so the quadric
// absorbs more of it than of white noise: E[residual^2] = sigma^2 * tr((I - H) C) / N with H the
// fit's hat matrix and C the correlation matrix, i.e. the fraction absorbed is tr(H C) / N. Both
// the quadric's monomials and rho separate in u and v, so tr(H C) = tr((X'X)^-1 X'CX) comes from
// 1-D sums. Quantisation (unit^2 / 12, white) is taken out before that correction.
//
// The correlation width s is measured, not assumed (a unit's stereo window is its own, and the
// absorbed share grows with s): the residuals' autocorrelation at lags 1-3 px along rows and
// columns, normalised by their variance (quantisation out), against what a quadric leaves of
// Gaussian-correlated noise of width s, diag / lag sums of (I - H) C(s) (I - H) over a full
// window; s is the width whose prediction fits the measured three best.
//
// Both are read on the windows of noise alone (Inlier): a window whose noise variance is far beyond
// the median window's holds a tube, a hose or a tape strip's edge, not noise.
#include "facereg/capture/depth_noise.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "facereg/core/select.hpp"

namespace facereg {
namespace {

constexpr int kTerms = 6;
// Monomial exponents (in u, in v) of the quadric 1, u, v, u^2, uv, v^2.
constexpr std::array<std::array<int, 2>, kTerms> kExponents{{{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}}};
using Mat6 = Eigen::Matrix<double, kTerms, kTerms>;
using Vec6 = Eigen::Matrix<double, kTerms, 1>;

// Fraction of the correlated noise variance a full window's quadric fit absorbs: tr(H C) / N.
double absorbed_fraction(int half, double corr_sigma_px) {
  const int w = 2 * half + 1;
  auto x = [half](int i) { return static_cast<double>(i - half) / half; };
  double s[5] = {0, 0, 0, 0, 0};  // sum over the window's row of x^k
  double m[3][3] = {};            // sum over pixel pairs of x^a rho(d) x'^b
  for (int i = 0; i < w; ++i) {
    for (int k = 0; k < 5; ++k) s[k] += std::pow(x(i), k);
    for (int j = 0; j < w; ++j) {
      const double rho = std::exp(-(i - j) * (i - j) / (4 * corr_sigma_px * corr_sigma_px));
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m[a][b] += std::pow(x(i), a) * rho * std::pow(x(j), b);
    }
  }
  Mat6 xtx, xtcx;
  for (int a = 0; a < kTerms; ++a)
    for (int b = 0; b < kTerms; ++b) {
      const auto& ea = kExponents[a];
      const auto& eb = kExponents[b];
      xtx(a, b) = s[ea[0] + eb[0]] * s[ea[1] + eb[1]];
      xtcx(a, b) = m[ea[0]][eb[0]] * m[ea[1]][eb[1]];
    }
  return (xtx.ldlt().solve(xtcx)).trace() / (static_cast<double>(w) * w);
}

Vec6 monomials(double u, double v) { return (Vec6() << 1, u, v, u * u, u * v, v * v).finished(); }

constexpr int kLags = 3;
using Acf = std::array<double, kLags>;

// What a full window's quadric fit leaves of noise with the Gaussian ACF of width s: the residual
// covariance (I - H) C (I - H), averaged over the pixel pairs kLags apart along rows and columns,
// over its average diagonal.
Acf residual_acf(int half, double corr_sigma_px) {
  const int w = 2 * half + 1, n = w * w;
  Eigen::MatrixXd x(n, kTerms), c(n, n);
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i % w - half) / half, v = static_cast<double>(i / w - half) / half;
    x.row(i) = monomials(u, v).transpose();
    for (int j = 0; j < n; ++j) {
      const int du = i % w - j % w, dv = i / w - j / w;
      c(i, j) = std::exp(-(du * du + dv * dv) / (4 * corr_sigma_px * corr_sigma_px));
    }
  }
  const Eigen::MatrixXd a = (x.transpose() * x).inverse();
  const Eigen::MatrixXd xtc = x.transpose() * c;                        // 6 x n
  const Eigen::MatrixXd hc = x * (a * xtc);                             // H C
  const Eigen::MatrixXd hch = x * (a * (xtc * x) * a) * x.transpose();  // H C H
  const Eigen::MatrixXd m = c - hc - hc.transpose() + hch;
  Acf acf{};
  for (int k = 1; k <= kLags; ++k) {
    double sum = 0;
    int pairs = 0;
    for (int y = 0; y < w; ++y)
      for (int xx = 0; xx + k < w; ++xx) {
        sum += m(y * w + xx, y * w + xx + k) + m(xx * w + y, (xx + k) * w + y);
        pairs += 2;
      }
    acf[k - 1] = sum / pairs;
  }
  const double diag = m.trace() / n;
  for (double& v : acf) v /= diag;
  return acf;
}

// The width whose residual ACF (residual_acf) fits the measured one best, with a white share
// beside it (the skin's fine relief, per-pixel matching noise: lag 0 only), so the measured ACF is
// (1 - white) x residual_acf(s): golden section over log s, the share by least squares at each s.
double fit_correlation_sigma(int half, const Acf& measured, double lo, double hi, double* white = nullptr) {
  auto share = [&](const Acf& m) {
    double mm = 0, mr = 0;
    for (int k = 0; k < kLags; ++k) {
      mm += m[k] * m[k];
      mr += m[k] * measured[k];
    }
    return std::clamp(mr / mm, 0.0, 1.0);
  };
  auto misfit = [&](double log_s) {
    const Acf m = residual_acf(half, std::exp(log_s));
    const double a = share(m);
    double e = 0;
    for (int k = 0; k < kLags; ++k) e += (a * m[k] - measured[k]) * (a * m[k] - measured[k]);
    return e;
  };
  const double g = (std::sqrt(5.0) - 1) / 2;
  double a = std::log(lo), b = std::log(hi);
  double c = b - g * (b - a), d = a + g * (b - a), fc = misfit(c), fd = misfit(d);
  for (int it = 0; it < 24; ++it) {  // interval (hi / lo = 20) to within 0.1 %
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = misfit(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = misfit(d);
    }
  }
  const double s = std::exp((a + b) / 2);
  if (white) *white = 1 - share(residual_acf(half, s));
  return s;
}

struct Sample {
  double u, v, z;  // u, v normalised to [-1, 1] over the window
};

// Least squares over the samples with |residual| <= limit (all when limit is infinite).
bool fit(const std::vector<Sample>& pts, const std::vector<double>& residual, double limit, Vec6& coef) {
  Mat6 a = Mat6::Zero();
  Vec6 b = Vec6::Zero();
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!residual.empty() && std::abs(residual[i]) > limit) continue;
    const Vec6 m = monomials(pts[i].u, pts[i].v);
    a.selfadjointView<Eigen::Lower>().rankUpdate(m);
    b += m * pts[i].z;
    ++n;
  }
  if (n < 3 * kTerms) return false;
  coef = a.selfadjointView<Eigen::Lower>().ldlt().solve(b);
  return coef.allFinite();
}

double robust_sigma(const std::vector<double>& r) {
  std::vector<double> a(r.size());
  for (size_t i = 0; i < r.size(); ++i) a[i] = std::abs(r[i]);
  return 1.4826 * median(a);
}

// One pass of windows (side 2 half + 1) over the pixels in `use`: each usable window's noise
// variance, incidence and depth, and the pooled residual lag products (below).
struct Window {
  double variance, grazing, z;
  /// Over the variance the noise model expects in this window (its incidence and depth, as
  /// sigma_z = c grazing z^2): the factor that makes windows of pure noise alike.
  double model_weight() const { return 1 / (grazing * grazing * z * z * z * z); }
};
// A window's lag-k residual products (k = 0..kLags) in units of the variance the noise model
// expects there (its depth and incidence): the same for every window of pure noise.
struct Lags {
  double lag0;
  Acf lag;
};
struct Scan {
  std::vector<Window> windows;
  std::vector<Lags> lags;  // the windows with enough noise above the quantisation to read it
};

// Whether a window's noise, in the model's units (noise variance over grazing^2 z^4), lies within
// `max_ratio` of the median window's. Beyond it a window holds a step or a shape no quadric follows
// -- the tube, the hose, a tape strip's edge, the nose's ridge: its excess is shape, not noise. Such
// windows are a minority the median of the noise tolerates, but not when a tube and tape cover a
// third of the head (the median then reads the 65th-80th percentile of the skin's); and they
// dominated the pooled ACF, whose sums weigh each window by its variance, with residuals falling off
// faster than the noise's (session 8: tube + tape captures read 0.50-0.77 x the 7 px width, 0.95-0.99 x
// without those windows; docs/verdict.md). Where they are half the windows or more (a tube and
// tape filling the view) the median is theirs; so the reference is the median of the windows kept,
// to its fixed point: each pass keeps a subset of the last (the limit only falls), a few passes.
struct Inlier {
  double limit;
  Inlier(const std::vector<double>& normalised, double max_ratio) : limit(max_ratio * median(normalised)) {
    // Each pass keeps a subset of the last one's; done when a pass keeps them all (or none).
    for (size_t last = normalised.size();;) {
      std::vector<double> kept;
      for (double v : normalised)
        if (v <= limit) kept.push_back(v);
      if (kept.empty()) break;
      limit = max_ratio * median(kept);
      if (kept.size() == last) break;
      last = kept.size();
    }
  }
  bool operator()(double normalised) const { return normalised <= limit; }
};

// The pooled residual ACF over the inlier windows (ratio of pooled sums: a per-window ratio is
// biased where a window holds few independent patches). False: fewer than 10 windows.
bool pooled_acf(const std::vector<Lags>& lags, double max_ratio, Acf& acf, int& windows) {
  if (lags.size() < 10) return false;
  std::vector<double> lag0(lags.size());
  for (size_t i = 0; i < lags.size(); ++i) lag0[i] = lags[i].lag0;
  const Inlier inlier(lag0, max_ratio);
  Acf sum{};
  double sum0 = 0;
  windows = 0;
  for (const Lags& l : lags) {
    if (!inlier(l.lag0)) continue;
    for (int k = 0; k < kLags; ++k) sum[k] += l.lag[k];
    sum0 += l.lag0;
    ++windows;
  }
  if (windows < 10 || !(sum0 > 0)) return false;
  for (int k = 0; k < kLags; ++k) acf[k] = sum[k] / sum0;
  return true;
}

Scan scan_windows(const Capture& cap, const DepthNoiseOptions& o, const Image<uint8_t>& use, int half) {
  const PinholeCamera& cam = cap.camera;
  const int w = cap.depth.width, h = cap.depth.height;
  const double unit = cap.depth_scale * 1000.0;
  const int side = 2 * half + 1, n_full = side * side;
  const double quantisation = (1 - static_cast<double>(kTerms) / n_full) * unit * unit / 12.0;
  Scan scan;
  std::vector<Window>& windows = scan.windows;
  std::vector<std::array<int, 2>> centres;
  for (int cy = half; cy + half < h; cy += half)
    for (int cx = half; cx + half < w; cx += half)
      if (use(cx, cy)) centres.push_back({cx, cy});
  centres = evenly_spaced(centres, o.max_windows);

  std::vector<Sample> pts;
  std::vector<int> at;  // each sample's index in the window's side x side grid
  std::vector<double> r, grid;
  const double missing = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [cx, cy] : centres) {
    pts.clear();
    at.clear();
    for (int y = cy - half; y <= cy + half; ++y)
      for (int x = cx - half; x <= cx + half; ++x)
        if (use(x, y)) {
          pts.push_back({static_cast<double>(x - cx) / half, static_cast<double>(y - cy) / half, cap.depth_mm(x, y)});
          at.push_back((y - cy + half) * side + (x - cx + half));
        }
    if (pts.size() < o.min_valid * n_full) continue;
    Vec6 coef;
    r.clear();
    if (!fit(pts, r, 0, coef)) continue;
    double sigma = 0;
    bool good = true;
    for (int pass = 0; pass < 3 && good; ++pass) {
      r.resize(pts.size());
      for (size_t i = 0; i < pts.size(); ++i) r[i] = pts[i].z - monomials(pts[i].u, pts[i].v).dot(coef);
      sigma = robust_sigma(r);
      if (pass < 2) good = fit(pts, r, 3 * sigma, coef);
    }
    if (!good) continue;
    // RMS over the inliers, not the MAD: with 1 mm depth units the residual is Gaussian noise plus
    // uniform quantisation, whose MAD is not its RMS. A Gaussian cut at 3 sigma keeps 97.3 % of
    // its variance.
    double ss = 0;
    size_t inliers = 0;
    grid.assign(static_cast<size_t>(n_full), missing);
    for (size_t i = 0; i < r.size(); ++i)
      if (std::abs(r[i]) <= 3 * sigma) {
        ss += r[i] * r[i];
        ++inliers;
        grid[static_cast<size_t>(at[i])] = r[i];
      }
    if (inliers < o.min_inliers * pts.size()) continue;  // two surfaces, an edge: not one quadric
    const double variance = ss / inliers / 0.973;

    // Surface at the centre: depth and its slopes per pixel, the normal, the incidence.
    const double z = coef[0], zu = coef[1] / half, zv = coef[2] / half;
    const double px = (cx - cam.cx) / cam.fx, py = (cy - cam.cy) / cam.fy;
    const Vec3 du((z + (cx - cam.cx) * zu) / cam.fx, (cy - cam.cy) * zu / cam.fy, zu);
    const Vec3 dv((cx - cam.cx) * zv / cam.fx, (z + (cy - cam.cy) * zv) / cam.fy, zv);
    const double cos_inc = std::abs(du.cross(dv).normalized().dot(Vec3(px, py, 1).normalized()));
    if (cos_inc < std::cos(o.max_incidence_deg * M_PI / 180.0)) continue;  // the head's flanks: not a quadric over the window
    windows.push_back({variance, std::min(1.0 / std::max(cos_inc, 1e-6), o.grazing_cap), z});

    // The noise's own share of the residual variance (quantisation is white: lag 0 only), and its
    // lag products, in units of the variance the noise model expects there (pooled_acf).
    const double noise_variance = ss / inliers - quantisation;
    if (noise_variance <= 0.25 * ss / inliers) continue;  // mostly quantisation: no correlation to read
    const double weight = windows.back().model_weight();
    Lags lags{weight * noise_variance, {}};
    for (int k = 1; k <= kLags; ++k) {
      double sum = 0;
      int pairs = 0;
      for (int a = 0; a < side; ++a)
        for (int b = 0; b + k < side; ++b)
          for (const auto& [i, j] :
               {std::array<int, 2>{a * side + b, a * side + b + k}, std::array<int, 2>{b * side + a, (b + k) * side + a}}) {
            const double ri = grid[static_cast<size_t>(i)], rj = grid[static_cast<size_t>(j)];
            if (std::isnan(ri) || std::isnan(rj)) continue;
            sum += ri * rj;
            ++pairs;
          }
      if (pairs) lags.lag[k - 1] = weight * sum / pairs;
    }
    scan.lags.push_back(lags);
  }
  return scan;
}

}  // namespace

DepthNoiseEstimate estimate_depth_noise(const Capture& cap, const DepthNoiseOptions& o, const Image<uint8_t>& mask,
                                        const Image<uint8_t>& skip) {
  DepthNoiseEstimate est;
  const PinholeCamera& cam = cap.camera;
  const int w = cap.depth.width, h = cap.depth.height;
  const double unit = cap.depth_scale * 1000.0;
  // The assumed width sizes the windows (the face's relief, not the noise, sets how large they can
  // be: docs/verdict.md); the measured one corrects for what they absorb.
  // The window is fixed in the depth mode's pixels: the capture's own mode when it says it.
  const double depth_focal = cap.depth_focal_px > 0 ? cap.depth_focal_px : o.depth_focal_px;
  const double corr_sigma = est.assumed_correlation_sigma_px = o.matching_window_px / 2.355 * cam.fx / depth_focal;
  const int half = std::max(3, static_cast<int>(std::ceil(o.window_sigmas * corr_sigma)));
  const int side = 2 * half + 1;
  const double quantisation = (1 - static_cast<double>(kTerms) / (side * side)) * unit * unit / 12.0;

  // Which pixels: the mask, or the head (nearest depths).
  auto usable = [&](int x, int y) { return cap.depth(x, y) != 0 && (skip.empty() || !skip(x, y)); };
  Image<uint8_t> use(w, h, 0);
  if (!mask.empty()) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) use(x, y) = mask(x, y) && usable(x, y);
  } else {
    double near = o.near_mm;
    if (!(near > 0)) {
      std::vector<uint16_t> valid;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (usable(x, y)) valid.push_back(cap.depth(x, y));
      if (valid.empty()) return est;
      near = quantile(valid, 0.02) * unit;
    }
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) use(x, y) = usable(x, y) && cap.depth_mm(x, y) <= near + o.near_band_mm;
  }

  Scan scan = scan_windows(cap, o, use, half);
  std::vector<Window>& windows = scan.windows;
  if (windows.size() < 10) return est;
  // Noise only (Inlier): the absorbed share divides every window alike, so it is left out here.
  std::vector<double> normalised(windows.size());
  for (size_t i = 0; i < windows.size(); ++i) {
    normalised[i] = std::max(0.0, windows[i].variance - quantisation) * windows[i].model_weight();
  }
  const Inlier inlier(normalised, o.max_variance_ratio);
  size_t kept_windows = 0;
  for (size_t i = 0; i < windows.size(); ++i)
    if (inlier(normalised[i])) windows[kept_windows++] = windows[i];
  windows.resize(kept_windows);
  est.windows = static_cast<int>(windows.size());
  if (est.windows < 10) return est;

  // The width that fits the pooled ACF; too few windows to read it: the assumed one. A width
  // beyond a third of the window leaves its residuals little of the correlation to read (a 12 px
  // stereo window read 8 % short on a plane, 30 % on faces, in the 13 px windows): then it is read
  // again in windows of +-window_sigmas of the last reading, up to twice (the noise itself stays
  // measured in the first windows, whose size the face's relief allows).
  double corr_measured = corr_sigma;
  auto read = [&](const Scan& sc, int hf) {
    Acf acf;
    int n = 0;
    if (!pooled_acf(sc.lags, o.max_variance_ratio, acf, n)) return false;
    corr_measured = est.correlation_sigma_px = fit_correlation_sigma(hf, acf, 0.3, 6.0, &est.white_share);
    est.correlation_windows = n;
    return true;
  };
  int read_half = half;
  for (bool more = read(scan, half); more && o.window_sigmas * corr_measured > read_half && read_half < 3 * half;) {
    read_half = static_cast<int>(std::ceil(o.window_sigmas * corr_measured));
    more = read(scan_windows(cap, o, use, read_half), read_half);
  }
  // A reading within the tolerance of the assumed width keeps the assumed one: on 7 px captures the
  // reading scatters 0.83-1.08 x (faces: the relief adds its own structure), and the absorbed share
  // is steep in the width (0.51-0.67 over that range), so using it there would only add that scatter
  // to a noise estimate the thresholds were calibrated on.
  const double ratio = corr_measured / corr_sigma;
  est.used_correlation_sigma_px = ratio > o.correlation_tolerance || ratio < 1 / o.correlation_tolerance ? corr_measured : corr_sigma;
  est.absorbed = absorbed_fraction(half, est.used_correlation_sigma_px);
  const double kept = 1 - est.absorbed;

  std::vector<double> coefficients, depths;
  for (const Window& win : windows) {
    const double noise_var = std::max(0.0, win.variance - quantisation) / kept;
    coefficients.push_back(std::sqrt(noise_var) / (win.grazing * win.z * win.z));
    depths.push_back(win.z);
  }
  est.ok = true;
  est.coefficient = median(coefficients);
  std::vector<double> dev(coefficients.size());
  for (size_t i = 0; i < dev.size(); ++i) dev[i] = std::abs(coefficients[i] - est.coefficient);
  est.standard_error = 1.4826 * median(dev) / std::sqrt(static_cast<double>(est.windows));
  est.median_depth_mm = median(depths);
  return est;
}

}  // namespace facereg
