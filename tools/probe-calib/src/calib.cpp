// probe-calib computations (calib.hpp; methods and choices: README.md).
#include "probe_calib/calib.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace probe::calib {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kEarthRate_dps = 7.2921150e-5 / kDeg;
constexpr size_t kMin3dSamples = 500;
constexpr size_t kMin2dSamples = 200;
constexpr size_t kMinAccelRests = 12;

bool finite(const V3& v) { return v.allFinite(); }

std::string fmt(double v, int prec = 3) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(prec);
  o << v;
  return o.str();
}

/// The 26 bin directions: (i, j, k) in {-1, 0, 1}^3 without 0, normalised.
const std::array<V3, 26>& bin_dirs() {
  static const std::array<V3, 26> dirs = [] {
    std::array<V3, 26> d;
    size_t n = 0;
    for (int i = -1; i <= 1; ++i) {
      for (int j = -1; j <= 1; ++j) {
        for (int k = -1; k <= 1; ++k) {
          if (i == 0 && j == 0 && k == 0) continue;
          d[n++] = V3(i, j, k).normalized();
        }
      }
    }
    return d;
  }();
  return dirs;
}

/// Symmetric matrix from the 6 parameters (xx, yy, zz, xy, xz, yz).
M3 sym3(const Eigen::Matrix<double, 6, 1>& p) {
  M3 A;
  A << p(0), p(3), p(4), p(3), p(1), p(5), p(4), p(5), p(2);
  return A;
}

/// Rotation vector (rad) of a rotation matrix.
V3 log_so3(const M3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
M3 exp_so3(const V3& w) {
  const double a = w.norm();
  if (a < 1e-12) return M3::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

/// Rows n, e, d of the sensor's attitude (v_ned = C v_s) from specific force
/// f (points up at rest) and field m, both calibrated (TRIAD).
M3 triad(const V3& f, const V3& m) {
  const V3 d = -f.normalized();
  const V3 e = d.cross(m).normalized();
  const V3 n = e.cross(d);
  M3 C;
  C.row(0) = n.transpose();
  C.row(1) = e.transpose();
  C.row(2) = d.transpose();
  return C;
}

}  // namespace

const char* method_name(Method m) {
  switch (m) {
    case Method::kHorizontal2d: return "2d";
    case Method::kMinMax: return "minmax";
    case Method::kEllipsoid: return "ellipsoid";
  }
  return "?";
}

fusion::calib::MagMethod to_blob_method(Method m) {
  switch (m) {
    case Method::kHorizontal2d: return fusion::calib::MagMethod::kHorizontal2d;
    case Method::kMinMax: return fusion::calib::MagMethod::kMinMax;
    case Method::kEllipsoid: return fusion::calib::MagMethod::kEllipsoid;
  }
  return fusion::calib::MagMethod::kNone;
}

M3 sqrtm_spd(const M3& A) {
  const Eigen::SelfAdjointEigenSolver<M3> es(0.5 * (A + A.transpose()));
  const V3 ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

Coverage sphere_coverage(const std::vector<V3>& m, const V3& centre, double radius) {
  const auto& dirs = bin_dirs();
  std::array<size_t, 26> count{};
  for (const V3& v : m) {
    const V3 d = v - centre;
    // Only points on a shell of about the field's radius count (a probe at
    // rest has its noise all around the mid-range centre, and covers nothing).
    if (!(d.norm() > 0.0) || (radius > 0.0 && (d.norm() < 0.3 * radius || d.norm() > 3.0 * radius))) continue;
    size_t best = 0;
    double best_dot = -2.0;
    for (size_t j = 0; j < 26; ++j) {
      const double c = dirs[j].dot(d);
      if (c > best_dot) {
        best_dot = c;
        best = j;
      }
    }
    ++count[best];
  }
  // A bin counts when it holds at least 1/2000 of the samples (and 3).
  const size_t need = std::max<size_t>(3, m.size() / 2000);
  Coverage c;
  size_t occupied = 0;
  for (size_t j = 0; j < 26; ++j) occupied += count[j] >= need ? 1 : 0;
  c.fraction = static_cast<double>(occupied) / 26.0;
  static const char* names[3] = {"x", "y", "z"};
  for (size_t j = 0; j < 26; ++j) {
    const V3& d = dirs[j];
    int axis = -1;
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(d[a]) > 0.99) axis = a;
    }
    if (axis >= 0 && count[j] < need) {
      if (!c.missing.empty()) c.missing += ", ";
      c.missing += std::string(d[axis] > 0 ? "+" : "-") + names[axis];
    }
  }
  return c;
}

double field_residual(const std::vector<V3>& m, const V3& h, const M3& W, double radius, double* max_abs) {
  double s = 0.0, mx = 0.0;
  for (const V3& v : m) {
    const double r = (W * (v - h)).norm() - radius;
    s += r * r;
    mx = std::max(mx, std::fabs(r));
  }
  if (max_abs) *max_abs = mx;
  return m.empty() ? 0.0 : std::sqrt(s / static_cast<double>(m.size()));
}

std::optional<std::string> fit_ellipsoid(const std::vector<V3>& m, double radius, V3& centre, M3& W) {
  if (m.size() < 10) return "too few points for an ellipsoid fit (" + std::to_string(m.size()) + ", need 10)";
  // Normalise (mean, RMS distance) so the normal matrix is well conditioned.
  V3 mu = V3::Zero();
  for (const V3& v : m) mu += v;
  mu /= static_cast<double>(m.size());
  double s2 = 0.0;
  for (const V3& v : m) s2 += (v - mu).squaredNorm();
  const double s = std::sqrt(s2 / static_cast<double>(m.size()));
  if (!(s > 0.0)) return "all points equal: no ellipsoid";
  // Quadric pᵀAp + 2bᵀp + c = 0: row [x², y², z², 2xy, 2xz, 2yz, 2x, 2y, 2z, 1].
  Eigen::Matrix<double, 10, 10> N = Eigen::Matrix<double, 10, 10>::Zero();
  for (const V3& v : m) {
    const V3 p = (v - mu) / s;
    Eigen::Matrix<double, 10, 1> r;
    r << p.x() * p.x(), p.y() * p.y(), p.z() * p.z(), 2 * p.x() * p.y(), 2 * p.x() * p.z(), 2 * p.y() * p.z(),
        2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0;
    N.selfadjointView<Eigen::Lower>().rankUpdate(r);
  }
  N = N.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 10, 10>> es(N);
  const Eigen::Matrix<double, 10, 1> q = es.eigenvectors().col(0);
  M3 A = sym3(q.head<6>());
  V3 b = q.segment<3>(6);
  double c = q(9);
  Eigen::SelfAdjointEigenSolver<M3> ea(A);
  if (ea.eigenvalues()(2) < 0.0) {  // negative definite: flip the sign of the quadric
    A = -A;
    b = -b;
    c = -c;
    ea.compute(A);
  }
  if (!(ea.eigenvalues()(0) > 0.0)) return "the points do not lie on an ellipsoid (quadric not definite)";
  const V3 p0 = -A.ldlt().solve(b);
  const double k = p0.dot(A * p0) - c;
  if (!(k > 0.0)) return "the points do not lie on an ellipsoid (empty quadric)";
  // (p − p0)ᵀ (A/k) (p − p0) = 1 with p = (x − mu)/s.
  V3 h = mu + s * p0;
  M3 Wm = radius * sqrtm_spd(A / (k * s * s));
  // Gauss-Newton on the reported residual r = |W(m − h)| − radius over
  // h (3) and the symmetric W (6); a step is kept only if the cost falls.
  auto cost = [&](const V3& hh, const M3& WW) {
    double acc = 0.0;
    for (const V3& v : m) {
      const double r = (WW * (v - hh)).norm() - radius;
      acc += r * r;
    }
    return acc;
  };
  double best = cost(h, Wm);
  for (int it = 0; it < 8; ++it) {
    Eigen::Matrix<double, 9, 9> JtJ = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> Jtr = Eigen::Matrix<double, 9, 1>::Zero();
    for (const V3& v : m) {
      const V3 d = v - h;
      const V3 y = Wm * d;
      const double ny = y.norm();
      if (!(ny > 0.0)) continue;
      const V3 u = y / ny;
      Eigen::Matrix<double, 9, 1> J;
      J.head<3>() = -(Wm.transpose() * u);
      J(3) = u.x() * d.x();
      J(4) = u.y() * d.y();
      J(5) = u.z() * d.z();
      J(6) = u.x() * d.y() + u.y() * d.x();
      J(7) = u.x() * d.z() + u.z() * d.x();
      J(8) = u.y() * d.z() + u.z() * d.y();
      JtJ.selfadjointView<Eigen::Lower>().rankUpdate(J);
      Jtr += J * (ny - radius);
    }
    JtJ = JtJ.selfadjointView<Eigen::Lower>();
    const Eigen::Matrix<double, 9, 1> step = -JtJ.ldlt().solve(Jtr);
    if (!step.allFinite()) break;
    const V3 h2 = h + step.head<3>();
    Eigen::Matrix<double, 6, 1> dw;
    dw << step(3), step(4), step(5), step(6), step(7), step(8);
    const M3 W2 = Wm + sym3(dw);
    const double c2 = cost(h2, W2);
    if (!(c2 < best)) break;
    const bool small = best - c2 < 1e-12 * best;
    h = h2;
    Wm = W2;
    best = c2;
    if (small) break;
  }
  if (!h.allFinite() || !Wm.allFinite()) return "ellipsoid fit did not converge";
  centre = h;
  W = Wm;
  return std::nullopt;
}

std::optional<std::string> fit_minmax(const std::vector<V3>& m, double radius, V3& centre, M3& W) {
  if (m.size() < 6) return "too few points for min/max";
  V3 lo = m.front(), hi = m.front();
  for (const V3& v : m) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // Eq 3.3.8: hard iron = mid-range; eq 3.3.15–3.3.17: half-ranges.
  centre = 0.5 * (hi + lo);
  const V3 avg = 0.5 * (hi - lo);
  if (!(avg.minCoeff() > 0.0)) return "an axis does not change: no min/max calibration";
  // Eq 3.3.12–3.3.14: B_SO,ii = mean half-range / half-range_i, a correction
  // that multiplies; scaled by B_ref / mean half-range so |B_cal| = B_ref.
  const double mean = avg.sum() / 3.0;
  W = M3::Zero();
  for (int i = 0; i < 3; ++i) W(i, i) = (mean / avg[i]) * (radius / mean);
  return std::nullopt;
}

std::vector<Rest> find_rests(const UnitData& d, double dt_s) {
  std::vector<Rest> rests;
  const size_t n = d.mag_mgauss.size();
  const size_t half = static_cast<size_t>(std::lround(0.5 / dt_s));  // 0.5 s halves
  const size_t trim = static_cast<size_t>(std::lround(0.25 / dt_s));
  const size_t min_len = static_cast<size_t>(std::lround(1.5 / dt_s));
  if (n < 2 * half + 1) return rests;
  // Prefix sums of the three triads.
  std::vector<V3> pg(n + 1, V3::Zero()), pa(n + 1, V3::Zero()), pm(n + 1, V3::Zero());
  for (size_t i = 0; i < n; ++i) {
    pg[i + 1] = pg[i] + d.gyro_dps[i];
    pa[i + 1] = pa[i] + d.accel_g[i];
    pm[i + 1] = pm[i] + d.mag_mgauss[i];
  }
  auto mean = [&](const std::vector<V3>& p, size_t a, size_t b) { return V3((p[b] - p[a]) / static_cast<double>(b - a)); };
  // Still at i: the means of [i − half, i) and [i, i + half) agree within
  // 3 mg, 3 mgauss and 0.2 deg/s (noise of the difference: 0.7 mg, 0.34
  // mgauss, 0.03 deg/s). A turn of 1 deg/s moves a 560 mgauss field ~5 mgauss.
  std::vector<char> still(n, 0);
  for (size_t i = half; i + half <= n; ++i) {
    const V3 da = mean(pa, i - half, i) - mean(pa, i, i + half);
    const V3 dm = mean(pm, i - half, i) - mean(pm, i, i + half);
    const V3 dg = mean(pg, i - half, i) - mean(pg, i, i + half);
    still[i] = da.cwiseAbs().maxCoeff() < 3e-3 && dm.cwiseAbs().maxCoeff() < 3.0 && dg.cwiseAbs().maxCoeff() < 0.2;
  }
  size_t i = 0;
  while (i < n) {
    if (!still[i]) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < n && still[j]) ++j;
    // The run [i, j) of window centres is still; the samples [i − half, j + half) are.
    size_t a = i >= half ? i - half : 0, b = std::min(n, j + half);
    a += trim;
    b = b > trim ? b - trim : 0;
    if (b > a && b - a >= min_len) {
      Rest r;
      r.begin = a;
      r.end = b;
      r.gyro_dps = mean(pg, a, b);
      r.accel_g = mean(pa, a, b);
      r.mag_mgauss = mean(pm, a, b);
      rests.push_back(r);
    }
    i = j;
  }
  return rests;
}

namespace {

std::optional<std::string> mag_3d(const UnitData& d, const Options& o, MagResult& r) {
  const std::vector<V3>& m = d.mag_mgauss;
  if (m.size() < kMin3dSamples) {
    return std::string(method_name(o.method)) + ": too few samples (" + std::to_string(m.size()) + ", need " +
           std::to_string(kMin3dSamples) + ")";
  }
  V3 lo = m.front(), hi = m.front();
  for (const V3& v : m) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Coverage cov = sphere_coverage(m, 0.5 * (lo + hi), o.field_mgauss);
  r.coverage = cov.fraction;
  if (cov.fraction < o.min_coverage || (o.method == Method::kMinMax && !cov.missing.empty())) {
    std::string msg = std::string(method_name(o.method)) + ": poor coverage of field directions (" +
                      fmt(cov.fraction, 2) + " of 26 bins, need " + fmt(o.min_coverage, 2) + ")";
    if (!cov.missing.empty()) msg += "; no samples with the field along " + cov.missing;
    msg += ": tumble the probe through all attitudes, turning it about its own axis too (a two-axis rig keeps y_s "
           "horizontal)";
    return msg;
  }
  std::optional<std::string> err = o.method == Method::kMinMax ? fit_minmax(m, o.field_mgauss, r.hard_iron, r.soft_iron)
                                                                : fit_ellipsoid(m, o.field_mgauss, r.hard_iron, r.soft_iron);
  if (err) return std::string(method_name(o.method)) + ": " + *err;
  r.samples_used = m.size();
  r.residual_rms_mgauss = field_residual(m, r.hard_iron, r.soft_iron, o.field_mgauss, &r.residual_max_mgauss);
  r.raw_residual_rms_mgauss = field_residual(m, V3::Zero(), M3::Identity(), o.field_mgauss);
  return std::nullopt;
}

/// Thesis §3.3.2, 2D calibration (eq 3.3.7 replaced by a true rotation built
/// from the computed tilt; calib.hpp and README.md).
std::optional<std::string> mag_2d(const UnitData& d, const Options& o, MagResult& r) {
  const size_t n = d.mag_mgauss.size();
  if (n < kMin2dSamples) {
    return "2d: too few samples (" + std::to_string(n) + ", need " + std::to_string(kMin2dSamples) + ")";
  }
  if (!(o.field_horizontal_mgauss > 0.0) || !(o.field_horizontal_mgauss < o.field_mgauss)) {
    return "2d: the horizontal field must be > 0 and below the total field";
  }
  // Down direction per sample from the accelerometer, averaged over 0.25 s.
  const size_t w = 25;
  std::vector<V3> pa(n + 1, V3::Zero());
  for (size_t i = 0; i < n; ++i) pa[i + 1] = pa[i] + d.accel_g[i];
  std::vector<V3> down(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t a = i >= w ? i - w : 0, b = std::min(n, i + w + 1);
    const V3 f = (pa[b] - pa[a]) / static_cast<double>(b - a);
    down[i] = f.norm() > 0.1 ? V3(-f.normalized()) : V3::Zero();
  }
  // The dominant tilt: of candidates every ~n/400 samples, the down direction
  // with the most samples within 3 degrees of it.
  const double cos3 = std::cos(3.0 * kDeg);
  const size_t stride = std::max<size_t>(1, n / 400);
  V3 dref = V3::Zero();
  size_t best = 0;
  for (size_t c = 0; c < n; c += stride) {
    if (down[c].isZero()) continue;
    size_t cnt = 0;
    for (size_t i = 0; i < n; i += 4) cnt += down[i].dot(down[c]) > cos3 ? 1 : 0;
    if (cnt > best) {
      best = cnt;
      dref = down[c];
    }
  }
  if (best == 0) return "2d: no usable accelerometer samples for the tilt";
  // Samples within 3 degrees of it; their mean down direction is the tilt.
  std::vector<size_t> sel;
  V3 dsum = V3::Zero();
  for (size_t i = 0; i < n; ++i) {
    if (!down[i].isZero() && down[i].dot(dref) > cos3) {
      sel.push_back(i);
      dsum += down[i];
    }
  }
  if (sel.size() < kMin2dSamples) {
    return "2d: too few samples at one tilt (" + std::to_string(sel.size()) + ", need " +
           std::to_string(kMin2dSamples) + "): turn the probe at constant tilt";
  }
  // The tilt itself from the rests at that tilt when there are any: while the
  // probe turns, the centripetal and tangential accelerations (IMU B at 1 m,
  // 11 deg/s: 4 mg) tilt the apparent vertical, and B_v times that tilt would
  // land in the horizontal hard iron.
  V3 dn = dsum.normalized();
  {
    V3 rsum = V3::Zero();
    for (const Rest& rs : find_rests(d, o.dt_s)) {
      const V3 rd = -rs.accel_g.normalized();
      if (rd.dot(dref) > cos3) rsum += static_cast<double>(rs.end - rs.begin) * rd;
    }
    if (rsum.norm() > 0.0) dn = rsum.normalized();
  }
  r.tilt_deg = std::acos(std::clamp(-dn.x(), -1.0, 1.0)) / kDeg;
  // Horizontal frame: e1 = the tool axis x_s made horizontal (y_s when the
  // tool is near vertical), e2 = d × e1, so [e1; e2; d] is a rotation.
  V3 e1 = V3::UnitX() - dn.x() * dn;
  if (e1.norm() < 0.3) e1 = V3::UnitY() - dn.y() * dn;
  e1.normalize();
  const V3 e2 = dn.cross(e1);
  M3 R;
  R.row(0) = e1.transpose();
  R.row(1) = e2.transpose();
  R.row(2) = dn.transpose();
  std::vector<Eigen::Vector2d> H;
  std::vector<V3> msel;
  double vsum = 0.0;
  H.reserve(sel.size());
  for (size_t i : sel) {
    const V3 l = R * d.mag_mgauss[i];
    H.emplace_back(l.x(), l.y());
    vsum += l.z();
    msel.push_back(d.mag_mgauss[i]);
  }
  // Heading coverage: 36 bins of 10 degrees about the mid-range centre.
  Eigen::Vector2d lo = H.front(), hi = H.front();
  for (const auto& h : H) {
    lo = lo.cwiseMin(h);
    hi = hi.cwiseMax(h);
  }
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  std::array<size_t, 36> hb{};
  for (const auto& h : H) {
    const double rr = (h - mid).norm();
    if (rr < 0.3 * o.field_horizontal_mgauss || rr > 3.0 * o.field_horizontal_mgauss) continue;
    const double a = std::atan2(h.y() - mid.y(), h.x() - mid.x()) / kDeg + 180.0;
    ++hb[std::min<size_t>(35, static_cast<size_t>(a / 10.0))];
  }
  size_t occ = 0;
  for (size_t c : hb) occ += c >= std::max<size_t>(2, H.size() / 1000) ? 1 : 0;
  r.coverage = static_cast<double>(occ) / 36.0;
  if (r.coverage < o.min_coverage) {
    return "2d: poor coverage: the turn at tilt " + fmt(r.tilt_deg, 1) + " deg covers " +
           std::to_string(occ * 10) + " of 360 deg of heading (need " + fmt(o.min_coverage * 360.0, 0) +
           "): turn the probe through a full 360 deg at constant tilt";
  }
  // Ellipse a x² + c y² + 2b xy + 2d x + 2e y + f = 0, normalised data,
  // smallest eigenvector of the normal matrix (as the 3D fit).
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  for (const auto& h : H) mu += h;
  mu /= static_cast<double>(H.size());
  double s2 = 0.0;
  for (const auto& h : H) s2 += (h - mu).squaredNorm();
  const double s = std::sqrt(s2 / static_cast<double>(H.size()));
  if (!(s > 0.0)) return "2d: the field does not change: no turn in the data";
  Eigen::Matrix<double, 6, 6> N = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& h : H) {
    const Eigen::Vector2d p = (h - mu) / s;
    Eigen::Matrix<double, 6, 1> row;
    row << p.x() * p.x(), p.y() * p.y(), 2 * p.x() * p.y(), 2 * p.x(), 2 * p.y(), 1.0;
    N.selfadjointView<Eigen::Lower>().rankUpdate(row);
  }
  N = N.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(N);
  Eigen::Matrix<double, 6, 1> q = es.eigenvectors().col(0);
  Eigen::Matrix2d A;
  A << q(0), q(2), q(2), q(1);
  Eigen::Vector2d b(q(3), q(4));
  double c = q(5);
  if (A.trace() < 0.0) {
    A = -A;
    b = -b;
    c = -c;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> ea(A);
  if (!(ea.eigenvalues()(0) > 0.0)) return "2d: the horizontal field does not lie on an ellipse";
  const Eigen::Vector2d p0 = -A.ldlt().solve(b);
  const double k = p0.dot(A * p0) - c;
  if (!(k > 0.0)) return "2d: the horizontal field does not lie on an ellipse";
  const Eigen::Vector2d ch = mu + s * p0;
  const Eigen::Matrix2d Q = A / (k * s * s);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eq(Q);
  const Eigen::Matrix2d W2 = o.field_horizontal_mgauss * eq.eigenvectors() *
                             eq.eigenvalues().cwiseSqrt().asDiagonal() * eq.eigenvectors().transpose();
  // Vertical axis: a turn at one tilt cannot separate the vertical hard iron
  // from the vertical scale. Take the scale as the mean horizontal one and the
  // offset from the known vertical field B_v = √(B² − B_h²) (DESIGN.md §4).
  const double wv = 0.5 * W2.trace();
  const double bv = std::sqrt(o.field_mgauss * o.field_mgauss - o.field_horizontal_mgauss * o.field_horizontal_mgauss);
  const double hv = vsum / static_cast<double>(sel.size()) - bv / wv;
  M3 Wl = M3::Zero();
  Wl.topLeftCorner<2, 2>() = W2;
  Wl(2, 2) = wv;
  r.hard_iron = R.transpose() * V3(ch.x(), ch.y(), hv);
  r.soft_iron = R.transpose() * Wl * R;
  r.samples_used = sel.size();
  double hs = 0.0;
  for (const auto& h : H) {
    const double e = (W2 * (h - ch)).norm() - o.field_horizontal_mgauss;
    hs += e * e;
  }
  r.horizontal_residual_rms_mgauss = std::sqrt(hs / static_cast<double>(H.size()));
  r.residual_rms_mgauss = field_residual(msel, r.hard_iron, r.soft_iron, o.field_mgauss, &r.residual_max_mgauss);
  r.raw_residual_rms_mgauss = field_residual(msel, V3::Zero(), M3::Identity(), o.field_mgauss);
  r.note = "vertical axis: scale taken as the mean horizontal scale, offset from the reference vertical field";
  return std::nullopt;
}

void accel_from_rests(const std::vector<Rest>& rests, AccelResult& a) {
  a.rests = rests.size();
  std::vector<V3> f;
  for (const Rest& r : rests) f.push_back(r.accel_g);
  a.raw_rest_rms_g = field_residual(f, V3::Zero(), M3::Identity(), 1.0);
  a.rest_rms_g = a.raw_rest_rms_g;
  if (rests.size() < kMinAccelRests) {
    a.note = "not calibrated: " + std::to_string(rests.size()) + " rests, need " + std::to_string(kMinAccelRests) +
             " in attitudes spread over the sphere (six-position or tumble)";
    return;
  }
  // Gravity directions must reach both ends of every axis and span 3D.
  M3 scatter = M3::Zero();
  V3 lo = V3::Constant(1.0), hi = V3::Constant(-1.0);
  for (const V3& v : f) {
    const V3 u = v.normalized();
    scatter += u * u.transpose() / static_cast<double>(f.size());
    lo = lo.cwiseMin(u);
    hi = hi.cwiseMax(u);
  }
  const double min_eig = Eigen::SelfAdjointEigenSolver<M3>(scatter).eigenvalues()(0);
  if (min_eig < 0.1 || lo.maxCoeff() > -0.7 || hi.minCoeff() < 0.7) {
    a.note = "not calibrated: the rests do not put gravity along both ends of every axis (six-position or tumble)";
    return;
  }
  V3 b;
  M3 W;
  if (auto err = fit_ellipsoid(f, 1.0, b, W)) {
    a.note = "not calibrated: " + *err;
    return;
  }
  a.calibrated = true;
  a.bias = b;
  a.matrix = W;
  a.rest_rms_g = field_residual(f, b, W, 1.0);
  a.note = "symmetric scale/misalignment from gravity; the rotation part is not observable without a reference";
}

/// Gyro bias from the rests, the Earth rate (in sensor axes, from the
/// accel+mag attitude at each rest) removed.
void gyro_bias_from_rests(const std::vector<Rest>& rests, const AccelResult& a, const MagResult& m,
                          const Options& o, GyroResult& g) {
  g.rests = rests.size();
  if (rests.empty()) {
    g.note = "not calibrated: no rest segment found (hold the probe still for 2 s or more)";
    return;
  }
  const double lat = o.latitude_deg * kDeg;
  const V3 we_ned = kEarthRate_dps * V3(std::cos(lat), 0.0, -std::sin(lat));
  V3 sum = V3::Zero();
  double wsum = 0.0;
  for (const Rest& r : rests) {
    const V3 f = a.matrix * (r.accel_g - a.bias);
    const V3 b = m.soft_iron * (r.mag_mgauss - m.hard_iron);
    const M3 C = triad(f, b);
    const double wgt = static_cast<double>(r.end - r.begin);
    sum += wgt * (r.gyro_dps - C.transpose() * we_ned);
    wsum += wgt;
  }
  g.bias = sum / wsum;
  g.bias_calibrated = true;
  g.rest_s = wsum * o.dt_s;
}

/// Gyro scale and misalignment: each move between two rests is integrated
/// with the candidate matrix and compared with the change of the accel+mag
/// attitude; Gauss-Newton over the 9 entries of the matrix.
void gyro_matrix_from_moves(const UnitData& d, const std::vector<Rest>& rests, const AccelResult& a,
                            const MagResult& m, const Options& o, GyroResult& g) {
  if (!a.calibrated || !g.bias_calibrated) {
    g.note = "scale/misalignment not calibrated: needs a calibrated accelerometer (tumble rests)";
    return;
  }
  struct Move {
    size_t begin, end;
    M3 C0, C1;  // attitudes (v_ned = C v_s) at the rests before and after
  };
  std::vector<Move> moves;
  M3 axes = M3::Zero();
  for (size_t k = 0; k + 1 < rests.size(); ++k) {
    auto att = [&](const Rest& r) {
      return triad(a.matrix * (r.accel_g - a.bias), m.soft_iron * (r.mag_mgauss - m.hard_iron));
    };
    Move mv{rests[k].end, rests[k + 1].begin, att(rests[k]), att(rests[k + 1])};
    const V3 rot = log_so3(mv.C0.transpose() * mv.C1);
    if (rot.norm() < 20.0 * kDeg) continue;
    axes += rot * rot.transpose();
    moves.push_back(mv);
  }
  const Eigen::SelfAdjointEigenSolver<M3> ea(axes);
  if (moves.size() < 6 || ea.eigenvalues()(0) < 0.05 * ea.eigenvalues()(2)) {
    g.note = "scale/misalignment not calibrated: needs 6 or more turns of 20 deg or more between rests, about "
             "axes in every direction";
    return;
  }
  const double lat = o.latitude_deg * kDeg;
  const V3 we_ned = (kEarthRate_dps * kDeg) * V3(std::cos(lat), 0.0, -std::sin(lat));
  // Fixed-size Eigen only: fusion's EIGEN_NO_MALLOC reaches this library too.
  auto residuals = [&](const M3& G) {
    std::vector<V3> r(moves.size());
    for (size_t i = 0; i < moves.size(); ++i) {
      M3 C = moves[i].C0;
      for (size_t k = moves[i].begin; k < moves[i].end; ++k) {
        const V3 w = G * (d.gyro_dps[k] - g.bias) * kDeg - C.transpose() * we_ned;
        C = C * exp_so3(w * o.dt_s);
      }
      r[i] = log_so3(moves[i].C1.transpose() * C);
    }
    return r;
  };
  auto sq = [](const std::vector<V3>& r) {
    double s = 0.0;
    for (const V3& v : r) s += v.squaredNorm();
    return s;
  };
  M3 G = M3::Identity();
  std::vector<V3> r = residuals(G);
  g.raw_move_rms_deg = std::sqrt(sq(r) / static_cast<double>(moves.size())) / kDeg;
  for (int it = 0; it < 5; ++it) {
    // Numerical Jacobian, one column per matrix entry; normal equations 9x9.
    std::vector<std::array<V3, 9>> J(moves.size());
    for (int p = 0; p < 9; ++p) {
      M3 Gp = G;
      Gp(p / 3, p % 3) += 1e-6;
      const std::vector<V3> rp = residuals(Gp);
      for (size_t i = 0; i < moves.size(); ++i) J[i][static_cast<size_t>(p)] = (rp[i] - r[i]) / 1e-6;
    }
    Eigen::Matrix<double, 9, 9> JtJ = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> Jtr = Eigen::Matrix<double, 9, 1>::Zero();
    for (size_t i = 0; i < moves.size(); ++i) {
      for (size_t p = 0; p < 9; ++p) {
        Jtr(static_cast<Eigen::Index>(p)) += J[i][p].dot(r[i]);
        for (size_t q = 0; q < 9; ++q) {
          JtJ(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(q)) += J[i][p].dot(J[i][q]);
        }
      }
    }
    const Eigen::Matrix<double, 9, 1> step = -JtJ.ldlt().solve(Jtr);
    if (!step.allFinite()) break;
    M3 G2 = G;
    for (int p = 0; p < 9; ++p) G2(p / 3, p % 3) += step(p);
    const std::vector<V3> r2 = residuals(G2);
    if (!(sq(r2) < sq(r))) break;
    G = G2;
    r = r2;
    if (step.norm() < 1e-9) break;
  }
  g.matrix = G;
  g.matrix_calibrated = true;
  g.moves = moves.size();
  g.move_rms_deg = std::sqrt(sq(r) / static_cast<double>(moves.size())) / kDeg;
}

fusion::calib::Vec3 to_f(const V3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
fusion::calib::Mat3 to_f(const M3& m) {
  fusion::calib::Mat3 r{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r[static_cast<size_t>(i)][static_cast<size_t>(j)] = static_cast<float>(m(i, j));
  }
  return r;
}

}  // namespace

std::optional<std::string> calibrate_unit(const UnitData& d, const Options& o, UnitResult& out) {
  out = UnitResult{};
  const size_t n = d.mag_mgauss.size();
  if (d.gyro_dps.size() != n || d.accel_g.size() != n) return "internal: triads of different lengths";
  for (size_t i = 0; i < n; ++i) {
    if (!finite(d.gyro_dps[i]) || !finite(d.accel_g[i]) || !finite(d.mag_mgauss[i])) {
      return "sample " + std::to_string(i) + " is not finite (NaN or Inf)";
    }
  }
  if (!(o.field_mgauss > 0.0) || !std::isfinite(o.field_mgauss)) return "the reference field must be > 0";
  std::optional<std::string> err =
      o.method == Method::kHorizontal2d ? mag_2d(d, o, out.mag) : mag_3d(d, o, out.mag);
  if (err) return err;
  out.rests = find_rests(d, o.dt_s);
  accel_from_rests(out.rests, out.accel);
  gyro_bias_from_rests(out.rests, out.accel, out.mag, o, out.gyro);
  gyro_matrix_from_moves(d, out.rests, out.accel, out.mag, o, out.gyro);

  fusion::calib::UnitCalibration& c = out.cal;
  c.mag.hard_iron_mgauss = to_f(out.mag.hard_iron);
  c.mag.soft_iron = to_f(out.mag.soft_iron);
  c.accel.bias_g = to_f(out.accel.bias);
  c.accel.scale_misalignment = to_f(out.accel.matrix);
  c.gyro.bias_dps = to_f(out.gyro.bias);
  c.gyro.scale_misalignment = to_f(out.gyro.matrix);
  if (const char* why = fusion::calib::check_parameters(c)) {
    return std::string("result outside the calibration limits (") + why + "): the data is not a usable calibration run";
  }
  return std::nullopt;
}

}  // namespace probe::calib
