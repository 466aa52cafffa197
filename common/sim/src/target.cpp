// The search target: supports (top faces of box solids), seeded placement on one of them with a
// clearance check by scene.occupied on a grid, and the target added as a box solid (target.hpp).
#include "vsearch/sim/target.hpp"

#include "vsearch/world_model/ground.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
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

// A .bt truth: the surfaces of the scene's ground model (top faces with free space above, within
// [z_min, z_max] above the floor there) as supports; a draw takes one uniformly, a position in
// its cell and a yaw, and is accepted where every column under the footprint holds a surface
// within one voxel of it and the box is clear.
std::optional<TargetPlacement> place_on_tree(const Scene& scene, const Eigen::Vector3d& half, std::uint64_t seed,
                                             double clearance, double z_min, double z_max) {
  const world::Surfaces& s = *scene.surfaces();
  const world::GroundModel& g = *scene.ground();
  const double res = s.resolution;
  const double median = g.median_floor();  // the floor under surfaces off the main floor
  std::vector<std::pair<std::uint32_t, float>> tops;  // (column, height)
  for (int y = 0; y < s.ny; ++y)
    for (int x = 0; x < s.nx; ++x) {
      const auto c = static_cast<std::uint32_t>(y * s.nx + x);
      const double floor = g.region(x, y) == 0 ? g.height(x, y) : median;
      if (!std::isfinite(floor)) continue;
      for (std::uint32_t j = s.begin[c]; j < s.begin[c + 1]; ++j) {
        const double above = s.heights[j] - floor;
        if (above >= z_min - res && above <= z_max) tops.emplace_back(c, s.heights[j]);
      }
    }
  if (tops.empty()) return std::nullopt;
  std::mt19937_64 rng(seed);
  auto uni = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  auto flat = [&](const TargetPlacement& t, double h) {
    const double c = std::cos(t.yaw), sn = std::sin(t.yaw);
    for (double lx = -t.half_size.x(); lx <= t.half_size.x() + 1e-9; lx += kGridStep)
      for (double ly = -t.half_size.y(); ly <= t.half_size.y() + 1e-9; ly += kGridStep) {
        const double px = t.center.x() + c * lx - sn * ly, py = t.center.y() + sn * lx + c * ly;
        const double fx = std::floor((px - s.origin_x) / res), fy = std::floor((py - s.origin_y) / res);
        if (fx < 0 || fy < 0 || fx >= s.nx || fy >= s.ny) return false;
        const auto col = static_cast<std::size_t>(fy) * s.nx + static_cast<std::size_t>(fx);
        bool found = false;
        for (std::uint32_t j = s.begin[col]; j < s.begin[col + 1] && !found; ++j)
          found = std::abs(s.heights[j] - h) <= res + 1e-6;
        if (!found) return false;
      }
    return true;
  };
  for (int draw = 0; draw < kDraws; ++draw) {
    const double yaw = -M_PI + 2.0 * M_PI * uni();
    const auto& top = tops[std::min(tops.size() - 1, static_cast<std::size_t>(uni() * static_cast<double>(tops.size())))];
    const int x = static_cast<int>(top.first % static_cast<std::uint32_t>(s.nx)),
              y = static_cast<int>(top.first / static_cast<std::uint32_t>(s.nx));
    TargetPlacement t;
    // On the support voxel's top face (a surface's height is its voxel's centre).
    t.center = Eigen::Vector3d(s.origin_x + (x + uni()) * res, s.origin_y + (y + uni()) * res,
                               top.second + 0.5 * res + half.z());
    t.half_size = half;
    t.yaw = yaw;
    const bool main_floor = g.region(x, y) == 0;
    const double above = top.second - (main_floor ? g.height(x, y) : median);
    char name[64];
    std::snprintf(name, sizeof name, "surface %.2f m above the floor", above);
    t.support = main_floor && std::abs(above) <= 2 * res ? "floor" : name;
    if (!flat(t, top.second) || !inside_bounds(scene, t) || !clear(scene, t, clearance)) continue;
    return t;
  }
  return std::nullopt;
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
  const Eigen::Vector3d half = 0.5 * size;
  if (scene.octree()) return place_on_tree(scene, half, seed, clearance, 0.0, 1.8);
  const std::vector<Support> sups = supports(scene);
  if (sups.empty()) return std::nullopt;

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
