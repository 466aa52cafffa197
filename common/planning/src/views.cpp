// The mission's own views (see views.hpp).
#include "vsearch/planning/views.hpp"

#include <cmath>

namespace vsearch::planning {

bool same_view(const core::SensorConfiguration& a, const core::SensorConfiguration& b, const RepeatRule& rule) {
  return std::hypot(a.x - b.x, a.y - b.y) < rule.distance && std::abs(core::wrap_angle(a.pan - b.pan)) < rule.angle &&
         (!rule.tilt || std::abs(a.tilt - b.tilt) < rule.angle);
}

bool seen_before(const core::SensorConfiguration& v, const std::vector<core::SensorConfiguration>& seen,
                 const RepeatRule& rule) {
  for (const auto& s : seen)
    if (same_view(v, s, rule)) return true;
  return false;
}

std::vector<RingView> ring_views(const Eigen::Vector3d& position, double z_head, double tilt_min, double tilt_max) {
  std::vector<RingView> out;
  const double radii[] = {1.5, 2.0, 1.2, 2.5};
  for (int ring = 0; ring < 4; ++ring) {
    const double r = radii[ring];
    for (int k = 0; k < 16; ++k) {
      const double a = 2 * M_PI * k / 16;
      const double x = position.x() + r * std::cos(a), y = position.y() + r * std::sin(a);
      const core::SensorConfiguration v{x, y, std::atan2(position.y() - y, position.x() - x),
                                        std::atan2(position.z() - z_head, r)};
      if (v.tilt < tilt_min || v.tilt > tilt_max) continue;
      out.push_back({v, r, ring});
    }
  }
  return out;
}

std::vector<core::SensorConfiguration> look_around_views(const core::SensorConfiguration& here,
                                                         const std::vector<double>& tilts) {
  std::vector<core::SensorConfiguration> out;
  for (double tilt : tilts)
    for (int k = 0; k < 8; ++k) {
      const int step = (k + 1) / 2 * (k % 2 ? 1 : -1);  // 0, +1, -1, +2, ...
      out.push_back({here.x, here.y, core::wrap_angle(here.pan + step * M_PI / 4), tilt});
    }
  return out;
}

}  // namespace vsearch::planning
