#pragma once
// Training data for probe-train: a matrix of inputs and a target column, from
// a CSV file or a built-in synthetic generator, and the deterministic 5:1
// training/validation split (thesis §4.1.3: "the ratio of the training data
// to the verification data was 5:1").
#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace probe_train {

/// Every failure the trainer reports to the user: one line, no newline.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Dataset {
  std::vector<std::string> input_names;
  std::string target_name;
  Eigen::MatrixXd x;  ///< rows x inputs
  Eigen::VectorXd y;  ///< rows
  std::string source;       ///< as given: a CSV path or "synthetic:..."
  std::string fingerprint;  ///< FNV-1a 64 of the file bytes (CSV) or of the generated values
  Eigen::Index rows() const { return x.rows(); }
  Eigen::Index inputs() const { return x.cols(); }
};

/// Random numbers whose sequence is fixed by the C++ standard: the raw
/// std::mt19937_64 output (its 10000th value is specified), turned into
/// doubles and bounded integers here rather than by std::uniform_*_distribution
/// or std::shuffle, whose algorithms are left to the library (libstdc++ and
/// libc++ give different sequences). So a seed means the same split and the
/// same synthetic data on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : g_(seed) {}
  /// Uniform in [0, 1): the top 53 bits of one draw.
  double uniform() { return static_cast<double>(g_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n), n >= 1, by rejection (no modulo bias).
  std::uint64_t below(std::uint64_t n);

 private:
  std::mt19937_64 g_;
};

/// Fisher-Yates shuffle of 0..n-1 driven by Rng::below.
std::vector<Eigen::Index> shuffled_indices(Eigen::Index n, std::uint64_t seed);

/// Reads `path` (header row of column names, comma-separated numbers) and
/// picks the named input columns and the target. Columns not named may hold
/// anything (even be empty). Throws Error with one line: file missing,
/// unknown column, a row with a different number of fields, a field that is
/// not a finite number (row and column named).
Dataset load_csv(const std::string& path, const std::vector<std::string>& inputs,
                 const std::string& target, const std::string& display_path = {});

/// "synthetic:NAME[:key=value...]": keys `seed` (default 1) and `n` (rows,
/// default 1000). Generators (columns x1..xN, y):
///   sinc2d     x1, x2 ~ U[-10, 10], y = sinc(x1) sinc(x2), sinc(u) = sin(u)/u
///              (Jang 1993's two-input example)
///   errmodel3  x1, x2, x3 ~ U[0, 10], y = 2 tanh(0.3 x1) exp(-0.02 x2^2)
///              + 0.1 x3 + 0.5 sin(0.5 x3): a smooth, saturating "error model"
///   plane2d    x1, x2 ~ U[-1, 1], y = 1 + 2 x1 - 3 x2 (exact for any model)
///   sugeno2x4  x1, x2 ~ U[0, 1], y = the known 2-input 4-rule Sugeno system
///              reference_sugeno2x4() (recovery tests)
///   blobs4     x1, x2: four well-separated Gaussian blobs (sd 0.03) at
///              (0.2,0.2), (0.8,0.2), (0.2,0.8), (0.8,0.8); y = 1, 2, 3, 4 by
///              blob (clustering tests)
/// The requested inputs/target must be among the generator's columns.
Dataset synthetic(const std::string& spec, const std::vector<std::string>& inputs, const std::string& target);

/// True if `source` names a synthetic generator.
bool is_synthetic(const std::string& source);

/// Loads either kind; relative CSV paths are resolved against base_dir (when
/// not empty) but recorded as given.
Dataset load_data(const std::string& source, const std::vector<std::string>& inputs, const std::string& target,
                  const std::string& base_dir = {});

/// Rejects data the trainer cannot use (throws Error): fewer than
/// `min_rows` rows, or an input column with (near) zero spread.
void check_usable(const Dataset& d, Eigen::Index min_rows);

/// Training/validation split 5:1: the rows shuffled with `seed`, the first
/// n - round(n/6) for training, the rest for validation.
struct Split {
  std::vector<Eigen::Index> train, validation;
};
Split split_5to1(Eigen::Index n, std::uint64_t seed);
Dataset subset(const Dataset& d, const std::vector<Eigen::Index>& rows);

/// FNV-1a 64-bit hash (provenance of the training data in generated headers).
std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ULL);

}  // namespace probe_train
