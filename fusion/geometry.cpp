#include "fusion/geometry.hpp"

#include <initializer_list>

namespace fusion {

bool geometry_valid(const Geometry& g) {
  for (float o : {g.offset_a_y_m, g.offset_a_z_m, g.offset_b_y_m, g.offset_b_z_m}) {
    if (!finite(o) || o > kGeometryMaxOffsetM || o < -kGeometryMaxOffsetM) return false;
  }
  return finite(g.rho_a_m) && finite(g.rho_b_m) && g.rho_a_m >= 0.0f && g.rho_b_m <= kGeometryMaxM &&
         g.d_m() >= kGeometryMinDM;
}

}  // namespace fusion
