#pragma once
// Initial structure (grid partition or Chiu's subtractive clustering) and
// Jang's hybrid learning for first-order Sugeno ANFIS (thesis §4.1.2).
#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "probe_train/dataset.hpp"
#include "probe_train/fis.hpp"

namespace probe_train {

/// Subtractive clustering (Chiu 1994) in the unit hypercube of the inputs
/// and the target. Defaults are the usual ones (MATLAB's subclust).
struct ClusterOptions {
  double radius = 0.5;   ///< ra: range of influence, fraction of each normalised axis
  double squash = 1.25;  ///< rb = squash * ra: neighbourhood whose potential an accepted centre removes
  double accept = 0.5;   ///< accept a centre whose potential is above accept * first potential
  double reject = 0.15;  ///< stop when the best remaining potential is below reject * first potential
  Eigen::Index max_points = 1000;  ///< O(n^2): a seeded random subset of at most this many rows is clustered
};

/// Centres (rows) in the coordinates of `points` (rows = points, assumed in
/// [0,1] per column). Between accept and reject a point is accepted when
/// d_min/ra + P/P1 >= 1 (Chiu's rule), otherwise its potential is zeroed
/// and the next one tried. At most max_centres centres (0: no limit).
Eigen::MatrixXd subtractive_clustering(const Eigen::MatrixXd& points, const ClusterOptions& opt,
                                       Eigen::Index max_centres = 0);

enum class Method { kGrid, kCluster };

struct StructureOptions {
  Method method = Method::kCluster;
  int rules = 5;           ///< cluster: wanted number of rules (radius searched); grid: mfs^N
  int mfs_per_input = 0;   ///< grid: MFs per input (0: the N-th root of rules)
  bool fixed_radius = false;  ///< cluster: use cluster.radius as given, rules = what it finds (at most `rules`)
  ClusterOptions cluster;
  std::uint64_t seed = 1;  ///< the clustering subset
};

/// What the initial structure step decided (for the header).
struct StructureInfo {
  std::string description;  ///< e.g. "grid partition, 4 MFs per input" or "subtractive clustering (radius 0.28, ...)"
  double radius = 0.0;
};

struct TrainOptions {
  int epochs = 100;        ///< maximum epochs
  int patience = 20;       ///< early stop after this many epochs without a better validation RMSE
  double step = 0.01;      ///< Jang's initial step size k (length of the premise step, normalised units)
  double step_increase = 1.1;  ///< k *= this after 4 consecutive decreases of the training error
  double step_decrease = 0.9;  ///< k *= this after two consecutive increase-decrease oscillations
  double ridge = 1e-8;     ///< LSE regularisation, relative to the mean diagonal of the normal matrix
  bool fix_premise = false;  ///< least squares only (no gradient step)
  /// > 0: every MF's slope b is set to this and not trained (a and c still
  /// are). 2 is the initial slope of both structures and the one the probe
  /// evaluates without log2/exp2 (anfis::Model::slope2(), anfis/README.md).
  double fixed_slope = 0.0;
  double min_a = 0.01;     ///< bounds of the premise parameters in normalised input units [0,1]
  double max_a = 2.0;
  double min_b = 0.5, max_b = 5.0;
  double min_c = -0.5, max_c = 1.5;
};

struct EpochLog {
  int epoch;
  double train_rmse, validation_rmse, step;
};

struct TrainResult {
  Fis fis;               ///< best epoch, in the data's units, parameters rounded to float
  int best_epoch = 0;
  int epochs_run = 0;
  std::string stop_reason;  ///< "epoch limit", "early stop (no better validation RMSE for 20 epochs)", "exact fit"
  double train_rmse = 0.0, validation_rmse = 0.0;  ///< of `fis` (float parameters), data units
  std::vector<EpochLog> log;
};

using Progress = std::function<void(const EpochLog&)>;

/// Builds the initial FIS in normalised coordinates: inputs mapped to [0,1]
/// by the training rows' min/max, target standardised. Grid: centres evenly
/// spaced on [0,1], a = half the spacing, b = 2 (MATLAB genfis1). Cluster: one
/// rule per centre, c = the centre's input coordinates, a = ra*sqrt(2 ln 2)/sqrt(8)
/// (the half-height width of genfis2's Gaussian sigma = ra/sqrt(8)), b = 2.
/// Cluster with !fixed_radius: bisection on ra in [0.02, 1.5] for the largest
/// radius giving at least `rules` centres, the first `rules` kept (Chiu's
/// centres come in order of potential).
struct Normaliser {
  std::vector<double> lo, hi;  ///< per input
  double y_mean = 0.0, y_scale = 1.0;
  double y_min = 0.0, y_max = 0.0;
};
Normaliser make_normaliser(const Dataset& train);
Fis initial_structure(const Dataset& train, const Normaliser& nz, const StructureOptions& opt, StructureInfo* info);

/// Least-squares consequents for a fixed premise (Jang's forward pass):
/// minimises sum (y - sum wbar_i f_i)^2 + lambda |theta|^2 with
/// lambda = ridge * mean diag(A'A), solved by LDLT of the normal equations
/// (accumulated in a fixed order: reproducible; see tools/probe-train/README.md).
void solve_consequents(Fis& f, const Eigen::MatrixXd& x, const Eigen::VectorXd& y, double ridge);

/// Hybrid learning from `init` (normalised coordinates, as initial_structure
/// returns). Per epoch: LSE for the consequents, training and validation RMSE,
/// gradient step on a, b, c with Jang's adaptive step (unless fix_premise).
/// The epoch with the lowest validation RMSE is kept.
TrainResult train(const Fis& init, const Normaliser& nz, const Dataset& train, const Dataset& validation,
                  const TrainOptions& opt, const Progress& progress = {});

/// Normalised-coordinate FIS -> data units (inputs x = lo + z (hi - lo),
/// target y = mean + scale * t), with names and ranges filled in.
Fis denormalise(const Fis& fz, const Normaliser& nz);

}  // namespace probe_train
