#pragma once
// The trainer's model: a first-order Sugeno FIS in double (thesis eq
// 4.1.8-4.1.11), the same structure as anfis::Table, plus names and ranges
// for the exports.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace probe_train {

struct BellD {
  int input = 0;
  double a = 1.0, b = 2.0, c = 0.0;  ///< mu = 1/(1+|(x-c)/a|^(2b)), MATLAB gbellmf [a b c]
};

struct Fis {
  std::string name;
  std::vector<std::string> input_names;
  std::string output_name;
  std::vector<double> in_min, in_max;  ///< trained range of each input
  double out_min = 0.0, out_max = 0.0; ///< range of the training target (.fis Range)
  /// Ordered by input (all MFs of input 0 first, ...): the .fis numbering.
  std::vector<BellD> mf;
  std::vector<std::vector<int>> antecedent;  ///< rules x inputs, indices into mf
  Eigen::MatrixXd consequent;                ///< rules x (inputs + 1): p_1..p_N, r
  double fallback = 0.0;                     ///< mean of the training targets

  int inputs() const { return static_cast<int>(input_names.size()); }
  int rules() const { return static_cast<int>(antecedent.size()); }
  int mfs() const { return static_cast<int>(mf.size()); }
  /// MFs of input j in .fis order, and the 1-based position of mf[k] on its input.
  int mfs_of_input(int j) const;
  int local_index(int k) const;
};

/// mu of the generalized bell (deterministic math, see detmath.hpp).
double bell(double x, const BellD& m);

/// Evaluates y at one input row (no clamping): sum w_i f_i / sum w_i, or
/// `fallback` when sum w_i == 0. Optionally returns wbar.
double evaluate(const Fis& f, const double* x, std::vector<double>* wbar = nullptr);

/// RMSE of the model over a data matrix.
double rmse(const Fis& f, const Eigen::MatrixXd& x, const Eigen::VectorXd& y);

/// Every parameter rounded to float (what the probe runs and the exports hold).
Fis rounded_to_float(const Fis& f);

/// Structural check (throws Error): sizes, MF order by input, indices.
void check_structure(const Fis& f);

/// A known 2-input, 4-rule (2 x 2 grid) first-order Sugeno system on
/// [0,1]^2, the ground truth of the recovery tests and of synthetic:sugeno2x4.
Fis reference_sugeno2x4_fis();
double reference_sugeno2x4(double x1, double x2);

}  // namespace probe_train
