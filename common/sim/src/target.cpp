// The search target: supports (top faces of box solids), seeded placement on one of them with a
// clearance check by scene.occupied on a grid, and the target added as a box solid (target.hpp).
#include "vsearch/sim/target.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>  // std::mt19937_64
#include <stdexcept>

namespace vsearch::sim {
namespace {

constexpr double kMargin = 0.02;     // footprint to support edge, each side
constexpr double kGridStep = 0.02;   // clearance grid spacing, at most
constexpr double kAbove = 1e-6;      // the grid's lowest plane, above the support's top
constexpr double kTolerance = 1e-9;  // height range and bounds
constexpr int kDraws = 1000;

bool room_solid_but_floor(const std::string& name) {
  static const std::array<const char*, 5> kOthers = {"room/ceiling", "room/wall_xmin", "room/wall_xmax",
                                                     "room/wall_ymin", "room/wall_ymax"};
  return std::any_of(kOthers.begin(), kOthers.end(), [&](const char* n) { return name == n; });
}

// Half extents, in the support's frame, of a footprint of half extents (hx, hy) turned by rel.
Eigen::Vector2d turned_extent(double hx, double hy, double rel) {
  const double c = std::abs(std::cos(rel)), s = std::abs(std::sin(rel));
  return {c * hx + s * hy, s * hx + c * hy};
}

// The room left on a support for the footprint's centre (half ranges along its x, y), negative
// when the footprint with its margin does not fit.
Eigen::Vector2d free_range(const Support& sup, double hx, double hy, double yaw) {
  const Eigen::Vector2d e = turned_extent(hx, hy, yaw - sup.yaw);
  return {sup.half.x() - e.x() - kMargin, sup.half.y() - e.y() - kMargin};
}

bool inside_bounds(const Scene& scene, const TargetPlacement& t) {
  const double c = std::cos(t.yaw), s = std::sin(t.yaw);
  for (int k = 0; k < 8; ++k) {
    const double lx = (k & 1 ? 1 : -1) * t.half_size.x(), ly = (k & 2 ? 1 : -1) * t.half_size.y();
    const double lz = (k & 4 ? 1 : -1) * t.half_size.z();
    const Eigen::Vector3d p = t.center + Eigen::Vector3d(c * lx - s * ly, s * lx + c * ly, lz);
    for (int a = 0; a < 3; ++a) {
      if (p[a] < scene.bounds_min()[a] - kTolerance || p[a] > scene.bounds_max()[a] + kTolerance)
        return false;
    }
  }
  return true;
}

// No solid's point in the target's box grown by clearance on its sides and above (its bottom
// stays on the support), sampled on a grid of at most kGridStep spacing, faces included.
bool clear(const Scene& scene, const TargetPlacement& t, double clearance) {
  const double gx = t.half_size.x() + clearance, gy = t.half_size.y() + clearance;
  const double z0 = t.center.z() - t.half_size.z() + kAbove, z1 = t.center.z() + t.half_size.z() + clearance;
  const int nx = std::max(1, static_cast<int>(std::ceil(2.0 * gx / kGridStep)));
  const int ny = std::max(1, static_cast<int>(std::ceil(2.0 * gy / kGridStep)));
  const int nz = std::max(1, static_cast<int>(std::ceil((z1 - z0) / kGridStep)));
  const double c = std::cos(t.yaw), s = std::sin(t.yaw);
  for (int k = 0; k <= nz; ++k) {
    const double z = z0 + (z1 - z0) * k / nz;
    for (int i = 0; i <= nx; ++i) {
      const double lx = -gx + 2.0 * gx * i / nx;
      for (int j = 0; j <= ny; ++j) {
        const double ly = -gy + 2.0 * gy * j / ny;
        const Eigen::Vector3d p(t.center.x() + c * lx - s * ly, t.center.y() + s * lx + c * ly, z);
        if (scene.occupied(p)) return false;
      }
    }
  }
  return true;
}

}  // namespace

std::vector<Support> supports(const Scene& scene, double z_min, double z_max) {
  std::vector<Support> out;
  const double floor = scene.bounds_min().z();
  const std::vector<Solid>& solids = scene.solids();
  for (std::size_t i = 0; i < solids.size(); ++i) {
    const Solid& s = solids[i];
    if (s.kind != Solid::Kind::kBox || room_solid_but_floor(s.name)) continue;
    const double top = s.center.z() + s.half_size.z();
    const double above = top - floor;
    if (above < z_min - kTolerance || above > z_max + kTolerance) continue;
    Support sup;
    sup.solid = static_cast<std::uint32_t>(i);
    sup.top_z = top;
    sup.center = s.center.head<2>();
    sup.half = s.half_size.head<2>();
    sup.yaw = s.yaw;
    out.push_back(sup);
  }
  return out;
}

std::optional<TargetPlacement> place_target(const Scene& scene, const Eigen::Vector3d& size,
                                            std::uint64_t seed, double clearance) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(size[a]) || !(size[a] > 0.0)) {
      throw std::invalid_argument("place_target: size must be finite and > 0 along x, y and z");
    }
  }
  if (!std::isfinite(clearance) || !(clearance >= 0.0)) {
    throw std::invalid_argument("place_target: clearance must be finite and >= 0");
  }
  const std::vector<Support> sups = supports(scene);
  if (sups.empty()) return std::nullopt;
  const Eigen::Vector3d half = 0.5 * size;

  // Uniform [0, 1) from the generator's top 53 bits (not std::uniform_real_distribution, whose
  // algorithm the standard leaves open): the same placements with every standard library.
  std::mt19937_64 rng(seed);
  auto uni = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<std::size_t> fits;
  for (int draw = 0; draw < kDraws; ++draw) {
    const double yaw = -M_PI + 2.0 * M_PI * uni();
    fits.clear();
    for (std::size_t k = 0; k < sups.size(); ++k) {
      const Eigen::Vector2d r = free_range(sups[k], half.x(), half.y(), yaw);
      if (r.x() >= 0.0 && r.y() >= 0.0) fits.push_back(k);
    }
    if (fits.empty()) continue;
    const std::size_t pick =
        std::min(fits.size() - 1, static_cast<std::size_t>(uni() * static_cast<double>(fits.size())));
    const Support& sup = sups[fits[pick]];
    const Eigen::Vector2d r = free_range(sup, half.x(), half.y(), yaw);
    const double lx = r.x() * (2.0 * uni() - 1.0), ly = r.y() * (2.0 * uni() - 1.0);
    const double c = std::cos(sup.yaw), s = std::sin(sup.yaw);

    TargetPlacement t;
    t.center = Eigen::Vector3d(sup.center.x() + c * lx - s * ly, sup.center.y() + s * lx + c * ly,
                               sup.top_z + half.z());
    t.half_size = half;
    t.yaw = yaw;
    t.support = scene.solids()[sup.solid].name;
    if (!inside_bounds(scene, t)) continue;
    if (!clear(scene, t, clearance)) continue;
    return t;
  }
  return std::nullopt;
}

std::uint32_t add_target(Scene& scene, const TargetPlacement& t) {
  Solid s;
  s.kind = Solid::Kind::kBox;
  s.center = t.center;
  s.half_size = t.half_size;
  s.yaw = t.yaw;
  s.name = "target";
  return scene.add_solid(s);
}

}  // namespace vsearch::sim
