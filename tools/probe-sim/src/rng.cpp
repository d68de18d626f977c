#include "probe_sim/rng.hpp"

#include <cmath>

#include "probe_sim/vec3.hpp"

namespace probe::sim {

double RandomStream::normal() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const double u1 = uniform();  // (0, 1]: log never sees 0
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * kPi * u2;
  spare_ = r * std::sin(a);
  have_spare_ = true;
  return r * std::cos(a);
}

}  // namespace probe::sim
