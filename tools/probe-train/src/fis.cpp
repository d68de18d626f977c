// The trainer's double-precision Sugeno model (thesis eq 4.1.8-4.1.11).
#include "probe_train/fis.hpp"

#include <algorithm>
#include <cmath>

#include "probe_train/dataset.hpp"
#include "probe_train/detmath.hpp"

namespace probe_train {

int Fis::mfs_of_input(int j) const {
  int n = 0;
  for (const BellD& m : mf) n += m.input == j ? 1 : 0;
  return n;
}

int Fis::local_index(int k) const {
  int n = 0;
  for (int i = 0; i <= k; ++i) n += mf[static_cast<std::size_t>(i)].input == mf[static_cast<std::size_t>(k)].input ? 1 : 0;
  return n;
}

double bell(double x, const BellD& m) {
  const double u = (x - m.c) / m.a;
  const double v = u * u;
  if (v == 0.0) return 1.0;
  return 1.0 / (1.0 + det::exp(m.b * det::log(v)));  // |u|^(2b) = (u^2)^b
}

double evaluate(const Fis& f, const double* x, std::vector<double>* wbar) {
  const int r = f.rules(), n = f.inputs();
  std::vector<double> mu(f.mf.size());
  // Clamped to the trained range, as the probe's inference does.
  std::vector<double> xc(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    xc[uj] = std::clamp(x[j], f.in_min[uj], f.in_max[uj]);
  }
  x = xc.data();
  for (std::size_t k = 0; k < f.mf.size(); ++k) mu[k] = bell(x[f.mf[k].input], f.mf[k]);
  double sw = 0.0, swf = 0.0;
  if (wbar) wbar->assign(static_cast<std::size_t>(r), 0.0);
  for (int i = 0; i < r; ++i) {
    double w = 1.0;
    for (int j = 0; j < n; ++j) w *= mu[static_cast<std::size_t>(f.antecedent[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)])];
    double fi = f.consequent(i, n);
    for (int j = 0; j < n; ++j) fi += f.consequent(i, j) * x[j];
    sw += w;
    swf += w * fi;
    if (wbar) (*wbar)[static_cast<std::size_t>(i)] = w;
  }
  if (!(sw > 0.0)) return f.fallback;
  if (wbar) {
    for (double& w : *wbar) w /= sw;
  }
  return swf / sw;
}

double rmse(const Fis& f, const Eigen::MatrixXd& x, const Eigen::VectorXd& y) {
  if (x.rows() == 0) return 0.0;
  double s = 0.0;
  std::vector<double> row(static_cast<std::size_t>(x.cols()));
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index j = 0; j < x.cols(); ++j) row[static_cast<std::size_t>(j)] = x(i, j);
    const double e = y(i) - evaluate(f, row.data());
    s += e * e;
  }
  return std::sqrt(s / static_cast<double>(x.rows()));
}

Fis rounded_to_float(const Fis& f) {
  auto r = [](double v) { return static_cast<double>(static_cast<float>(v)); };
  Fis g = f;
  for (double& v : g.in_min) v = r(v);
  for (double& v : g.in_max) v = r(v);
  g.out_min = r(g.out_min);
  g.out_max = r(g.out_max);
  for (BellD& m : g.mf) {
    m.a = r(m.a);
    m.b = r(m.b);
    m.c = r(m.c);
  }
  for (Eigen::Index i = 0; i < g.consequent.rows(); ++i) {
    for (Eigen::Index j = 0; j < g.consequent.cols(); ++j) g.consequent(i, j) = r(g.consequent(i, j));
  }
  g.fallback = r(g.fallback);
  return g;
}

void check_structure(const Fis& f) {
  const int n = f.inputs();
  if (n < 1) throw Error("model has no inputs");
  if (static_cast<int>(f.in_min.size()) != n || static_cast<int>(f.in_max.size()) != n) throw Error("model ranges do not match its inputs");
  for (std::size_t k = 1; k < f.mf.size(); ++k) {
    if (f.mf[k].input < f.mf[k - 1].input) throw Error("model MFs are not ordered by input");
  }
  for (const BellD& m : f.mf) {
    if (m.input < 0 || m.input >= n) throw Error("model MF on a missing input");
  }
  if (f.consequent.rows() != f.rules() || f.consequent.cols() != n + 1) throw Error("model consequents do not match its rules");
  for (const auto& a : f.antecedent) {
    if (static_cast<int>(a.size()) != n) throw Error("rule with the wrong number of antecedents");
    for (int j = 0; j < n; ++j) {
      const int k = a[static_cast<std::size_t>(j)];
      if (k < 0 || k >= f.mfs() || f.mf[static_cast<std::size_t>(k)].input != j) throw Error("rule antecedent points at the wrong MF");
    }
  }
  if (f.rules() < 1 || f.rules() > 255 || f.mfs() > 255) throw Error("1..255 rules and at most 255 MFs are supported");
}

Fis reference_sugeno2x4_fis() {
  Fis f;
  f.name = "reference_sugeno2x4";
  f.input_names = {"x1", "x2"};
  f.output_name = "y";
  f.in_min = {0.0, 0.0};
  f.in_max = {1.0, 1.0};
  f.mf = {{0, 0.45, 2.5, 0.05}, {0, 0.55, 1.8, 0.9}, {1, 0.5, 2.2, 0.1}, {1, 0.4, 2.0, 0.85}};
  f.antecedent = {{0, 2}, {0, 3}, {1, 2}, {1, 3}};
  f.consequent.resize(4, 3);
  f.consequent << 1.0, -2.0, 0.5,  //
      -1.0, 0.5, 2.0,              //
      3.0, 1.0, -1.0,              //
      0.5, -1.5, 1.0;
  f.fallback = 0.0;
  f.out_min = -2.0;
  f.out_max = 4.0;
  return f;
}

double reference_sugeno2x4(double x1, double x2) {
  static const Fis f = reference_sugeno2x4_fis();
  const double x[2] = {x1, x2};
  return evaluate(f, x);
}

}  // namespace probe_train
