#include "core/kinematics/types.hpp"

#include <cmath>

namespace mecanumd {

WorldTwist BodyToWorld(const BodyTwist& twist_B, double phi_rad) {
  const double c = std::cos(phi_rad);
  const double s = std::sin(phi_rad);
  return {twist_B.wz_rad_s, c * twist_B.vx_m_s - s * twist_B.vy_m_s, s * twist_B.vx_m_s + c * twist_B.vy_m_s};
}

BodyTwist WorldToBody(const WorldTwist& twist_W, double phi_rad) {
  const double c = std::cos(phi_rad);
  const double s = std::sin(phi_rad);
  return {twist_W.wz_rad_s, c * twist_W.vx_m_s + s * twist_W.vy_m_s, -s * twist_W.vx_m_s + c * twist_W.vy_m_s};
}

}  // namespace mecanumd
