// Initial structure and Jang's hybrid learning (thesis §4.1.2; Jang 1993,
// "ANFIS: adaptive-network-based fuzzy inference system").
#include "probe_train/train.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "probe_train/detmath.hpp"

namespace probe_train {

namespace {

constexpr double kSqrt2Ln2 = 1.17741002251547469101;  // sqrt(2 ln 2)
constexpr double kSqrt8 = 2.82842712474619009760;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Squared distances between rows (upper triangle used).
Eigen::MatrixXd pairwise_sq(const Eigen::MatrixXd& p) {
  const Eigen::Index n = p.rows();
  Eigen::MatrixXd d(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d(i, i) = 0.0;
    for (Eigen::Index j = i + 1; j < n; ++j) {
      double s = 0.0;
      for (Eigen::Index k = 0; k < p.cols(); ++k) {
        const double t = p(i, k) - p(j, k);
        s += t * t;
      }
      d(i, j) = s;
      d(j, i) = s;
    }
  }
  return d;
}

// Chiu's subtractive clustering on precomputed squared distances; returns
// the indices of the accepted centres in order of acceptance.
std::vector<Eigen::Index> chiu(const Eigen::MatrixXd& p, const Eigen::MatrixXd& d2, const ClusterOptions& opt,
                               Eigen::Index max_centres) {
  const Eigen::Index n = p.rows();
  std::vector<Eigen::Index> centres;
  if (n == 0) return centres;
  const double ra = opt.radius, rb = opt.squash * opt.radius;
  const double alpha = 4.0 / (ra * ra), beta = 4.0 / (rb * rb);
  std::vector<double> pot(static_cast<std::size_t>(n), 1.0);  // exp(0) for j == i
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double e = det::exp(-alpha * d2(i, j));
      pot[static_cast<std::size_t>(i)] += e;
      pot[static_cast<std::size_t>(j)] += e;
    }
  }
  auto argmax = [&]() {
    Eigen::Index best = 0;
    for (Eigen::Index i = 1; i < n; ++i) {
      if (pot[static_cast<std::size_t>(i)] > pot[static_cast<std::size_t>(best)]) best = i;
    }
    return best;
  };
  auto accept = [&](Eigen::Index k) {
    centres.push_back(k);
    const double pk = pot[static_cast<std::size_t>(k)];
    for (Eigen::Index i = 0; i < n; ++i) pot[static_cast<std::size_t>(i)] -= pk * det::exp(-beta * d2(i, k));
    pot[static_cast<std::size_t>(k)] = 0.0;
  };
  const Eigen::Index first = argmax();
  const double p1 = pot[static_cast<std::size_t>(first)];
  accept(first);
  while (max_centres == 0 || static_cast<Eigen::Index>(centres.size()) < max_centres) {
    const Eigen::Index k = argmax();
    const double pk = pot[static_cast<std::size_t>(k)];
    if (pk > opt.accept * p1) {
      accept(k);
    } else if (pk < opt.reject * p1 || pk <= 0.0) {
      break;
    } else {
      double dmin2 = d2(k, centres.front());
      for (Eigen::Index c : centres) dmin2 = std::min(dmin2, d2(k, c));
      if (std::sqrt(dmin2) / ra + pk / p1 >= 1.0) {
        accept(k);
      } else {
        pot[static_cast<std::size_t>(k)] = 0.0;  // rejected as a centre; try the next
      }
    }
  }
  return centres;
}

// Normalised copies of a dataset (z in [0,1] per input over the training
// range, t standardised).
void normalise(const Dataset& d, const Normaliser& nz, Eigen::MatrixXd& z, Eigen::VectorXd& t) {
  z.resize(d.rows(), d.inputs());
  t.resize(d.rows());
  for (Eigen::Index i = 0; i < d.rows(); ++i) {
    for (Eigen::Index j = 0; j < d.inputs(); ++j) {
      const auto uj = static_cast<std::size_t>(j);
      z(i, j) = (d.x(i, j) - nz.lo[uj]) / (nz.hi[uj] - nz.lo[uj]);
    }
    t(i) = (d.y(i) - nz.y_mean) / nz.y_scale;
  }
}

Fis empty_fis(const Dataset& train) {
  Fis f;
  f.input_names = train.input_names;
  f.output_name = train.target_name;
  f.in_min.assign(static_cast<std::size_t>(train.inputs()), 0.0);
  f.in_max.assign(static_cast<std::size_t>(train.inputs()), 1.0);
  return f;
}

// Per-row quantities of the forward pass.
struct Forward {
  std::vector<double> mu, wbar, f;
  double yhat = 0.0, sw = 0.0;
};

void forward(const Fis& fz, const double* z, Forward& out) {
  const int n = fz.inputs(), r = fz.rules();
  out.mu.resize(fz.mf.size());
  out.wbar.resize(static_cast<std::size_t>(r));
  out.f.resize(static_cast<std::size_t>(r));
  for (std::size_t k = 0; k < fz.mf.size(); ++k) out.mu[k] = bell(z[fz.mf[k].input], fz.mf[k]);
  double sw = 0.0;
  for (int i = 0; i < r; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    double w = 1.0;
    for (int j = 0; j < n; ++j) w *= out.mu[static_cast<std::size_t>(fz.antecedent[ui][static_cast<std::size_t>(j)])];
    double fi = fz.consequent(i, n);
    for (int j = 0; j < n; ++j) fi += fz.consequent(i, j) * z[j];
    out.wbar[ui] = w;
    out.f[ui] = fi;
    sw += w;
  }
  out.sw = sw;
  double y = 0.0;
  if (sw > 0.0) {
    for (int i = 0; i < r; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      out.wbar[ui] /= sw;
      y += out.wbar[ui] * out.f[ui];
    }
  } else {
    std::fill(out.wbar.begin(), out.wbar.end(), 0.0);
    y = fz.fallback;
  }
  out.yhat = y;
}

}  // namespace

Eigen::MatrixXd subtractive_clustering(const Eigen::MatrixXd& points, const ClusterOptions& opt,
                                       Eigen::Index max_centres) {
  if (!(opt.radius > 0.0) || !(opt.squash > 0.0) || !(opt.accept > opt.reject) || !(opt.reject >= 0.0)) {
    throw Error("clustering needs radius > 0, squash > 0 and 0 <= reject < accept");
  }
  const Eigen::MatrixXd d2 = pairwise_sq(points);
  const std::vector<Eigen::Index> idx = chiu(points, d2, opt, max_centres);
  Eigen::MatrixXd c(static_cast<Eigen::Index>(idx.size()), points.cols());
  for (std::size_t k = 0; k < idx.size(); ++k) c.row(static_cast<Eigen::Index>(k)) = points.row(idx[k]);
  return c;
}

Normaliser make_normaliser(const Dataset& train) {
  Normaliser nz;
  for (Eigen::Index j = 0; j < train.inputs(); ++j) {
    nz.lo.push_back(train.x.col(j).minCoeff());
    nz.hi.push_back(train.x.col(j).maxCoeff());
  }
  const double n = static_cast<double>(train.rows());
  double s = 0.0;
  for (Eigen::Index i = 0; i < train.rows(); ++i) s += train.y(i);
  nz.y_mean = s / n;
  double v = 0.0;
  for (Eigen::Index i = 0; i < train.rows(); ++i) v += (train.y(i) - nz.y_mean) * (train.y(i) - nz.y_mean);
  const double sd = std::sqrt(v / n);
  nz.y_scale = sd > 1e-12 * std::max(1.0, std::fabs(nz.y_mean)) ? sd : 1.0;
  nz.y_min = train.y.minCoeff();
  nz.y_max = train.y.maxCoeff();
  return nz;
}

Fis initial_structure(const Dataset& train, const Normaliser& nz, const StructureOptions& opt, StructureInfo* info) {
  const int n = static_cast<int>(train.inputs());
  Fis f = empty_fis(train);
  if (opt.method == Method::kGrid) {
    int m = opt.mfs_per_input;
    if (m <= 0) {
      m = static_cast<int>(std::lround(std::pow(static_cast<double>(opt.rules), 1.0 / n)));
      long long p = 1;
      for (int j = 0; j < n; ++j) p *= m;
      if (m < 1 || p != opt.rules) {
        throw Error("grid partition needs --rules = m^" + std::to_string(n) + " (m MFs per input) or --mfs m; " +
                    std::to_string(opt.rules) + " is not a power");
      }
    }
    long long r = 1;
    for (int j = 0; j < n; ++j) r *= m;
    if (m < 1 || r > 255 || m * n > 255) throw Error("grid partition: " + std::to_string(m) + "^" + std::to_string(n) + " rules is more than 255");
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < m; ++k) {
        BellD b;
        b.input = j;
        b.b = 2.0;
        if (m == 1) {
          b.c = 0.5, b.a = 0.5;
        } else {
          b.c = static_cast<double>(k) / static_cast<double>(m - 1);
          b.a = 0.5 / static_cast<double>(m - 1);
        }
        f.mf.push_back(b);
      }
    }
    // Rules in odometer order, the last input varying fastest (genfis1).
    for (long long i = 0; i < r; ++i) {
      std::vector<int> a(static_cast<std::size_t>(n));
      long long rest = i;
      for (int j = n - 1; j >= 0; --j) {
        a[static_cast<std::size_t>(j)] = j * m + static_cast<int>(rest % m);
        rest /= m;
      }
      f.antecedent.push_back(a);
    }
    if (info) info->description = "grid partition, " + std::to_string(m) + " MFs per input";
  } else {
    // Points: normalised inputs and the target scaled to [0,1].
    Eigen::MatrixXd z;
    Eigen::VectorXd t;
    normalise(train, nz, z, t);
    const double ys = nz.y_max - nz.y_min;
    Eigen::MatrixXd all(train.rows(), n + 1);
    all.leftCols(n) = z;
    for (Eigen::Index i = 0; i < train.rows(); ++i) all(i, n) = ys > 0.0 ? (train.y(i) - nz.y_min) / ys : 0.0;
    Eigen::MatrixXd pts = all;
    if (all.rows() > opt.cluster.max_points) {
      const std::vector<Eigen::Index> idx = shuffled_indices(all.rows(), opt.seed ^ 0x9E3779B97F4A7C15ULL);
      std::vector<Eigen::Index> pick(idx.begin(), idx.begin() + opt.cluster.max_points);
      std::sort(pick.begin(), pick.end());
      pts.resize(opt.cluster.max_points, n + 1);
      for (std::size_t k = 0; k < pick.size(); ++k) pts.row(static_cast<Eigen::Index>(k)) = all.row(pick[k]);
    }
    const Eigen::MatrixXd d2 = pairwise_sq(pts);
    ClusterOptions co = opt.cluster;
    std::vector<Eigen::Index> centres;
    if (opt.fixed_radius) {
      centres = chiu(pts, d2, co, opt.rules > 0 ? opt.rules : 0);
    } else {
      if (opt.rules < 1) throw Error("clustering needs --rules >= 1");
      double lo = 0.02, hi = 1.5;
      co.radius = lo;
      std::vector<Eigen::Index> c_lo = chiu(pts, d2, co, opt.rules);
      if (static_cast<int>(c_lo.size()) < opt.rules) {
        throw Error("subtractive clustering finds only " + std::to_string(c_lo.size()) + " clusters even at radius " +
                    fmt("%g", lo) + ": ask for fewer --rules or use --method grid");
      }
      co.radius = hi;
      std::vector<Eigen::Index> c_hi = chiu(pts, d2, co, opt.rules);
      if (static_cast<int>(c_hi.size()) >= opt.rules) {
        lo = hi;
        c_lo = c_hi;
      } else {
        for (int it = 0; it < 20; ++it) {  // keep count(lo) >= rules > count(hi)
          const double mid = 0.5 * (lo + hi);
          co.radius = mid;
          std::vector<Eigen::Index> c_mid = chiu(pts, d2, co, opt.rules);
          if (static_cast<int>(c_mid.size()) >= opt.rules) {
            lo = mid;
            c_lo = std::move(c_mid);
          } else {
            hi = mid;
          }
        }
      }
      co.radius = lo;
      centres = c_lo;
    }
    if (centres.empty()) throw Error("subtractive clustering found no cluster");
    const auto r = static_cast<int>(centres.size());
    const double a = co.radius * kSqrt2Ln2 / kSqrt8;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < r; ++i) {
        BellD b;
        b.input = j;
        b.a = a;
        b.b = 2.0;
        b.c = pts(centres[static_cast<std::size_t>(i)], j);
        f.mf.push_back(b);
      }
    }
    for (int i = 0; i < r; ++i) {
      std::vector<int> ant(static_cast<std::size_t>(n));
      for (int j = 0; j < n; ++j) ant[static_cast<std::size_t>(j)] = j * r + i;
      f.antecedent.push_back(ant);
    }
    if (info) {
      info->radius = co.radius;
      info->description = "subtractive clustering (radius " + fmt("%.6g", co.radius) + ", squash " +
                          fmt("%g", co.squash) + ", accept " + fmt("%g", co.accept) + ", reject " +
                          fmt("%g", co.reject) + ", " + std::to_string(pts.rows()) + " points)";
    }
  }
  f.consequent = Eigen::MatrixXd::Zero(f.rules(), n + 1);
  f.fallback = 0.0;
  return f;
}

void solve_consequents(Fis& f, const Eigen::MatrixXd& x, const Eigen::VectorXd& y, double ridge) {
  const int n = f.inputs(), r = f.rules();
  const Eigen::Index p = static_cast<Eigen::Index>(r) * (n + 1);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(p);
  std::vector<double> phi(static_cast<std::size_t>(p));
  std::vector<double> row(static_cast<std::size_t>(n));
  Forward fw;
  for (Eigen::Index k = 0; k < x.rows(); ++k) {
    for (int j = 0; j < n; ++j) row[static_cast<std::size_t>(j)] = x(k, j);
    forward(f, row.data(), fw);
    if (!(fw.sw > 0.0)) continue;
    for (int i = 0; i < r; ++i) {
      const double w = fw.wbar[static_cast<std::size_t>(i)];
      for (int j = 0; j < n; ++j) phi[static_cast<std::size_t>(i * (n + 1) + j)] = w * row[static_cast<std::size_t>(j)];
      phi[static_cast<std::size_t>(i * (n + 1) + n)] = w;
    }
    for (Eigen::Index a = 0; a < p; ++a) {
      const double pa = phi[static_cast<std::size_t>(a)];
      if (pa == 0.0) continue;
      for (Eigen::Index b = a; b < p; ++b) g(a, b) += pa * phi[static_cast<std::size_t>(b)];
      h(a) += pa * y(k);
    }
  }
  double tr = 0.0;
  for (Eigen::Index a = 0; a < p; ++a) tr += g(a, a);
  const double lambda = ridge * (tr > 0.0 ? tr / static_cast<double>(p) : 1.0) + 1e-300;
  for (Eigen::Index a = 0; a < p; ++a) {
    g(a, a) += lambda;
    for (Eigen::Index b = a + 1; b < p; ++b) g(b, a) = g(a, b);
  }
  Eigen::LDLT<Eigen::MatrixXd> ldlt(g);
  const Eigen::VectorXd theta = ldlt.solve(h);
  f.consequent.resize(r, n + 1);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double v = theta(i * (n + 1) + j);
      f.consequent(i, j) = std::isfinite(v) ? v : 0.0;
    }
  }
}

Fis denormalise(const Fis& fz, const Normaliser& nz) {
  Fis f = fz;
  const int n = fz.inputs();
  for (BellD& m : f.mf) {
    const auto j = static_cast<std::size_t>(m.input);
    const double s = nz.hi[j] - nz.lo[j];
    m.c = nz.lo[j] + m.c * s;
    m.a = m.a * s;
  }
  for (int i = 0; i < fz.rules(); ++i) {
    double r = fz.consequent(i, n);
    for (int j = 0; j < n; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const double s = nz.hi[uj] - nz.lo[uj];
      const double pz = fz.consequent(i, j);
      f.consequent(i, j) = nz.y_scale * pz / s;
      r -= pz * nz.lo[uj] / s;
    }
    f.consequent(i, n) = nz.y_mean + nz.y_scale * r;
  }
  f.in_min = nz.lo;
  f.in_max = nz.hi;
  f.out_min = nz.y_min;
  f.out_max = nz.y_max;
  f.fallback = nz.y_mean;
  return f;
}

TrainResult train(const Fis& init, const Normaliser& nz, const Dataset& train_set, const Dataset& validation,
                  const TrainOptions& opt, const Progress& progress) {
  check_structure(init);
  Eigen::MatrixXd ztr, zva;
  Eigen::VectorXd ttr, tva;
  normalise(train_set, nz, ztr, ttr);
  normalise(validation, nz, zva, tva);
  const int n = init.inputs();
  const std::size_t nm = init.mf.size();

  TrainResult res;
  Fis cur = init;
  cur.fallback = 0.0;  // mean target in normalised units
  if (opt.fixed_slope > 0.0) {
    for (BellD& b : cur.mf) b.b = opt.fixed_slope;
  }
  Fis best = cur;
  double best_val = std::numeric_limits<double>::infinity();
  double k = opt.step;
  std::vector<double> errors;  // training SSE per epoch
  std::size_t window_start = 0;  // errors before this index are not used for step decisions
  Forward fw;
  std::vector<double> row(static_cast<std::size_t>(n));
  std::vector<double> grad(3 * nm), gsum(nm);

  for (int epoch = 1; epoch <= std::max(1, opt.epochs); ++epoch) {
    solve_consequents(cur, ztr, ttr, opt.ridge);
    // Forward pass for the error and the gradient.
    std::fill(grad.begin(), grad.end(), 0.0);
    double sse = 0.0;
    for (Eigen::Index s = 0; s < ztr.rows(); ++s) {
      for (int j = 0; j < n; ++j) row[static_cast<std::size_t>(j)] = ztr(s, j);
      forward(cur, row.data(), fw);
      const double e = ttr(s) - fw.yhat;
      sse += e * e;
      if (opt.fix_premise || !(fw.sw > 0.0)) continue;
      std::fill(gsum.begin(), gsum.end(), 0.0);
      for (int i = 0; i < cur.rules(); ++i) {
        const auto ui = static_cast<std::size_t>(i);
        const double gi = fw.wbar[ui] * (fw.f[ui] - fw.yhat);  // d yhat / d ln w_i
        for (int j = 0; j < n; ++j) gsum[static_cast<std::size_t>(cur.antecedent[ui][static_cast<std::size_t>(j)])] += gi;
      }
      for (std::size_t m = 0; m < nm; ++m) {
        if (gsum[m] == 0.0) continue;
        const BellD& b = cur.mf[m];
        const double mu = fw.mu[m];
        const double u = (row[static_cast<std::size_t>(b.input)] - b.c) / b.a;
        const double one_minus = 1.0 - mu;
        const double dlda = 2.0 * b.b * one_minus / b.a;
        const double dldc = u != 0.0 ? 2.0 * b.b * one_minus / (u * b.a) : 0.0;
        const double dldb = u != 0.0 ? -one_minus * det::log(u * u) : 0.0;
        const double common = -2.0 * e * gsum[m];  // dE/d ln mu_m
        grad[3 * m + 0] += common * dlda;
        if (!(opt.fixed_slope > 0.0)) grad[3 * m + 1] += common * dldb;  // fixed b: no component
        grad[3 * m + 2] += common * dldc;
      }
    }
    const double train_rmse = std::sqrt(sse / static_cast<double>(ztr.rows())) * nz.y_scale;
    const double val_rmse = rmse(cur, zva, tva) * nz.y_scale;
    res.log.push_back({epoch, train_rmse, val_rmse, k});
    res.epochs_run = epoch;
    if (progress) progress(res.log.back());
    if (val_rmse < best_val) {
      best_val = val_rmse;
      best = cur;
      res.best_epoch = epoch;
    }
    if (opt.fix_premise) {
      res.stop_reason = "premise fixed (least squares only)";
      break;
    }
    if (epoch - res.best_epoch >= opt.patience) {
      res.stop_reason = "early stop (no better validation RMSE for " + std::to_string(opt.patience) + " epochs)";
      break;
    }
    if (train_rmse <= 1e-12 * std::max(1.0, std::fabs(nz.y_mean))) {
      res.stop_reason = "exact fit";
      break;
    }
    if (epoch == opt.epochs) {
      res.stop_reason = "epoch limit";
      break;
    }
    // Jang's step-size rule on the training error history since the last change.
    errors.push_back(sse);
    if (errors.size() - window_start >= 5) {
      const std::size_t t = errors.size() - 1;
      const bool four_down = errors[t] < errors[t - 1] && errors[t - 1] < errors[t - 2] && errors[t - 2] < errors[t - 3] &&
                             errors[t - 3] < errors[t - 4];
      const bool oscillating = errors[t] < errors[t - 1] && errors[t - 1] > errors[t - 2] && errors[t - 2] < errors[t - 3] &&
                               errors[t - 3] > errors[t - 4];
      if (four_down) {
        k *= opt.step_increase;
        window_start = t;
      } else if (oscillating) {
        k *= opt.step_decrease;
        window_start = t;
      }
    }
    // Gradient step of length k (eta = k / |dE/dtheta|), then projection onto the bounds.
    double norm2 = 0.0;
    for (double g : grad) norm2 += g * g;
    if (!(norm2 > 0.0) || !std::isfinite(norm2)) continue;
    const double eta = k / std::sqrt(norm2);
    for (std::size_t m = 0; m < nm; ++m) {
      BellD& b = cur.mf[m];
      b.a = std::clamp(b.a - eta * grad[3 * m + 0], opt.min_a, opt.max_a);
      if (!(opt.fixed_slope > 0.0)) b.b = std::clamp(b.b - eta * grad[3 * m + 1], opt.min_b, opt.max_b);
      b.c = std::clamp(b.c - eta * grad[3 * m + 2], opt.min_c, opt.max_c);
    }
  }
  Fis out = rounded_to_float(denormalise(best, nz));
  res.fis = out;
  res.train_rmse = rmse(out, train_set.x, train_set.y);
  res.validation_rmse = rmse(out, validation.x, validation.y);
  return res;
}

}  // namespace probe_train
