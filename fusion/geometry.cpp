#include "fusion/geometry.hpp"

namespace fusion {

bool geometry_valid(const Geometry& g) {
  return finite(g.rho_a_m) && finite(g.rho_b_m) && g.rho_a_m >= 0.0f && g.rho_b_m <= kGeometryMaxM &&
         g.d_m() >= kGeometryMinDM;
}

}  // namespace fusion
