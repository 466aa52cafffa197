// The robot body's collision with the truth (see collision.hpp): separating axes of two
// rectangles, circle against rectangle, and a height interval for JSON solids; a voxel scan of
// the body's box for .bt truth.
#include "vsearch/sim/collision.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace vsearch::sim {
namespace {

using Vec2 = Eigen::Vector2d;

// An oriented rectangle: centre, unit x axis (its y axis is the x axis turned by +90 deg) and
// half extents along both.
struct Rect {
  Vec2 c = Vec2::Zero();
  Vec2 u = Vec2(1.0, 0.0);
  double hx = 0.0;
  double hy = 0.0;
  Vec2 v() const { return Vec2(-u.y(), u.x()); }
};

// The rectangle's extent (half width of its projection) along a unit axis.
inline double radius_along(const Rect& r, const Vec2& axis) {
  return r.hx * std::abs(r.u.dot(axis)) + r.hy * std::abs(r.v().dot(axis));
}

// Separating axis test of two oriented rectangles (closed: touching overlaps).
bool rects_overlap(const Rect& a, const Rect& b) {
  const Vec2 d = b.c - a.c;
  const std::array<Vec2, 4> axes{a.u, a.v(), b.u, b.v()};
  for (const Vec2& axis : axes) {
    if (std::abs(d.dot(axis)) > radius_along(a, axis) + radius_along(b, axis)) return false;
  }
  return true;
}

// A point of a's rectangle nearest to p.
Vec2 nearest_in(const Rect& a, const Vec2& p) {
  const Vec2 d = p - a.c;
  const double lx = std::clamp(d.dot(a.u), -a.hx, a.hx);
  const double ly = std::clamp(d.dot(a.v()), -a.hy, a.hy);
  return a.c + lx * a.u + ly * a.v();
}

std::vector<Vec2> corners(const Rect& r) {
  const Vec2 ex = r.hx * r.u, ey = r.hy * r.v();
  return {r.c - ex - ey, r.c + ex - ey, r.c + ex + ey, r.c - ex + ey};
}

// A point in both rectangles (they overlap): the mean of the vertices of their intersection
// polygon (b clipped by a's four sides), which is inside the convex intersection.
Vec2 overlap_point(const Rect& a, const Rect& b) {
  std::vector<Vec2> poly = corners(b);
  const double eps = 1e-12;
  // a's sides as half-planes n . (p - a.c) <= h.
  const std::array<std::pair<Vec2, double>, 4> planes{
      std::make_pair(a.u, a.hx), std::make_pair(Vec2(-a.u), a.hx), std::make_pair(a.v(), a.hy),
      std::make_pair(Vec2(-a.v()), a.hy)};
  for (const auto& [n, h] : planes) {
    std::vector<Vec2> out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Vec2& p = poly[i];
      const Vec2& q = poly[(i + 1) % poly.size()];
      const double sp = n.dot(p - a.c) - h, sq = n.dot(q - a.c) - h;
      if (sp <= eps) out.push_back(p);
      if ((sp < -eps && sq > eps) || (sp > eps && sq < -eps)) out.push_back(p + (sp / (sp - sq)) * (q - p));
    }
    poly.swap(out);
    if (poly.empty()) break;
  }
  if (poly.empty()) return nearest_in(b, a.c);  // grazing contact lost to rounding
  Vec2 m = Vec2::Zero();
  for (const Vec2& p : poly) m += p;
  return m / static_cast<double>(poly.size());
}

std::optional<Contact> solids_collision(const Scene& scene, const Rect& body, double z_min, double z_max) {
  const double body_r = std::hypot(body.hx, body.hy);
  for (const Solid& s : scene.solids()) {
    const double s_lo = s.center.z() - s.half_size.z(), s_hi = s.center.z() + s.half_size.z();
    if (s_hi < z_min || s_lo > z_max) continue;
    const Vec2 c(s.center.x(), s.center.y());
    const double dist = (c - body.c).norm();
    const double z = 0.5 * (std::max(z_min, s_lo) + std::min(z_max, s_hi));
    if (s.kind == Solid::Kind::kCylinder) {
      const double r = s.half_size.x();
      if (dist > body_r + r) continue;
      const Vec2 p = nearest_in(body, c);
      if ((p - c).squaredNorm() > r * r) continue;
      return Contact{Eigen::Vector3d(p.x(), p.y(), z), s.name};
    }
    if (dist > body_r + std::hypot(s.half_size.x(), s.half_size.y())) continue;
    Rect box;
    box.c = c;
    box.u = s.yaw == 0.0 ? Vec2(1.0, 0.0) : Vec2(std::cos(s.yaw), std::sin(s.yaw));
    box.hx = s.half_size.x();
    box.hy = s.half_size.y();
    if (!rects_overlap(body, box)) continue;
    const Vec2 p = overlap_point(body, box);
    return Contact{Eigen::Vector3d(p.x(), p.y(), z), s.name};
  }
  return std::nullopt;
}

// Voxel index of a coordinate on the tree's grid (octomap's coordToKey before the offset),
// clamped to the keys' range.
int voxel_index(double coord, double inv_res, int max_val) {
  const double i = std::floor(coord * inv_res);
  return static_cast<int>(std::clamp(i, -static_cast<double>(max_val), static_cast<double>(max_val - 1)));
}

std::optional<Contact> octree_collision(const octomap::OcTree& tree, const Rect& body, double z_min,
                                        double z_max) {
  const double res = tree.getResolution();
  const double inv = 1.0 / res;
  const int max_val = 1 << 15;  // octomap's tree_max_val (16 levels)
  const double eps = 1e-9 * res;
  const double ex = radius_along(body, Vec2(1.0, 0.0)), ey = radius_along(body, Vec2(0.0, 1.0));
  // Voxels whose open cubes meet the body's box: shrink the box by eps before indexing.
  const int x0 = voxel_index(body.c.x() - ex + eps, inv, max_val);
  const int x1 = voxel_index(body.c.x() + ex - eps, inv, max_val);
  const int y0 = voxel_index(body.c.y() - ey + eps, inv, max_val);
  const int y1 = voxel_index(body.c.y() + ey - eps, inv, max_val);
  const int z0 = voxel_index(z_min + eps, inv, max_val);
  const int z1 = voxel_index(z_max - eps, inv, max_val);
  Rect inner = body;
  inner.hx = std::max(0.0, body.hx - eps);
  inner.hy = std::max(0.0, body.hy - eps);
  for (int ix = x0; ix <= x1; ++ix) {
    for (int iy = y0; iy <= y1; ++iy) {
      Rect cell;
      cell.c = Vec2((ix + 0.5) * res, (iy + 0.5) * res);
      cell.hx = cell.hy = 0.5 * res;
      if (!rects_overlap(inner, cell)) continue;
      for (int iz = z0; iz <= z1; ++iz) {
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(ix + max_val),
                                     static_cast<octomap::key_type>(iy + max_val),
                                     static_cast<octomap::key_type>(iz + max_val));
        const octomap::OcTreeNode* n = tree.search(key);
        if (n && n->getOccupancy() > 0.5) {
          return Contact{Eigen::Vector3d(cell.c.x(), cell.c.y(), (iz + 0.5) * res), ""};
        }
      }
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<Contact> body_collision(const Scene& scene, double x, double y, double yaw, double half_length,
                                      double half_width, double z_min, double z_max) {
  if (z_max < z_min) return std::nullopt;
  Rect body;
  body.c = Vec2(x, y);
  body.u = Vec2(std::cos(yaw), std::sin(yaw));
  body.hx = std::max(0.0, half_length);
  body.hy = std::max(0.0, half_width);
  if (scene.octree())
    if (auto c = octree_collision(*scene.octree(), body, z_min, z_max)) return c;
  return solids_collision(scene, body, z_min, z_max);
}

}  // namespace vsearch::sim
