// The mission's own views (see views.hpp).
#include "vsearch/planning/views.hpp"

#include <algorithm>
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
  return ring_views(position, z_head, tilt_min, tilt_max, {1.5, 2.0, 1.2, 2.5});
}

std::vector<double> sure_distances(double dz, double rmin, double r0, double elevation_full) {
  const double h = std::abs(dz);
  double near = std::sqrt(std::max(0.0, rmin * rmin - h * h));
  if (elevation_full < M_PI / 2 - 1e-9) near = std::max(near, elevation_full > 1e-9 ? h / std::tan(elevation_full) : HUGE_VAL);
  const double far = std::sqrt(std::max(0.0, r0 * r0 - h * h));
  if (!(far >= near) || !std::isfinite(near)) return {};
  const double band = far - near;
  return {near + 0.1 * band, near + 0.5 * band, far - 0.1 * band};
}

std::vector<RingView> ring_views(const Eigen::Vector3d& position, double z_head, double tilt_min, double tilt_max,
                                 const std::vector<double>& radii, int bearings) {
  std::vector<RingView> out;
  for (int ring = 0; ring < static_cast<int>(radii.size()); ++ring) {
    const double r = radii[ring];
    for (int k = 0; k < bearings; ++k) {
      const double a = 2 * M_PI * k / bearings;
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
