// Ground-truth scenes: JSON primitives expanded into solids, or an OctoMap .bt (see scene.hpp
// and deploy/scenes/README.md for the file format).
#include "vsearch/sim/scene.hpp"

#include "vsearch/core/config.hpp"
#include "vsearch/world_model/ground.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace vsearch::sim {
namespace {

using core::ConfigError;
using core::ConfigReader;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kParallelEps = 1e-12;

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw ConfigError(field + ": " + why);
}

bool finite_number(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

// A required or optional field: returns nullptr when absent and not required.
const json* field(ConfigReader& r, const std::string& key, const std::string& path, bool required) {
  const json* v = r.child(key);
  if (!v && required) fail(path + "." + key, "missing");
  return v;
}

enum class Sign { kAny, kPositive, kNonNegative };

bool sign_ok(double x, Sign s) {
  switch (s) {
    case Sign::kPositive: return x > 0.0;
    case Sign::kNonNegative: return x >= 0.0;
    case Sign::kAny: return true;
  }
  return true;
}

const char* sign_word(Sign s) {
  switch (s) {
    case Sign::kPositive: return "positive ";
    case Sign::kNonNegative: return "non-negative ";
    case Sign::kAny: return "";
  }
  return "";
}

std::vector<double> numbers(const json& v, std::size_t n, Sign s, const std::string& name) {
  std::ostringstream why;
  why << "expected " << n << " " << sign_word(s) << "numbers";
  if (!v.is_array() || v.size() != n) fail(name, why.str());
  std::vector<double> out;
  for (const auto& e : v) {
    if (!finite_number(e) || !sign_ok(e.get<double>(), s)) fail(name, why.str());
    out.push_back(e.get<double>());
  }
  return out;
}

double number(const json& v, Sign s, const std::string& name) {
  if (!finite_number(v) || !sign_ok(v.get<double>(), s)) {
    fail(name, std::string("expected a ") + sign_word(s) + "number");
  }
  return v.get<double>();
}

// Reads `key` of r into out (n numbers); keeps out when optional and absent.
void read_numbers(ConfigReader& r, const std::string& key, const std::string& path, std::size_t n,
                  Sign s, bool required, std::vector<double>& out) {
  if (const json* v = field(r, key, path, required)) out = numbers(*v, n, s, path + "." + key);
}

void read_number(ConfigReader& r, const std::string& key, const std::string& path, Sign s,
                 bool required, double& out) {
  if (const json* v = field(r, key, path, required)) out = number(*v, s, path + "." + key);
}

Solid make_box(const std::string& name, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
               double yaw) {
  Solid b;
  b.kind = Solid::Kind::kBox;
  b.center = center;
  b.half_size = 0.5 * size;
  b.yaw = yaw;
  b.name = name;
  return b;
}

// A point of an object's local frame (x, y about its centre, yaw about z) in the world.
Eigen::Vector3d place(double cx, double cy, double yaw, double lx, double ly, double z) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {cx + c * lx - s * ly, cy + s * lx + c * ly, z};
}

struct Room {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double wall = 0.1;
};

Room read_room(const json& j, std::vector<Solid>& solids) {
  ConfigReader r(j, "room");
  Room room;
  std::vector<double> size, origin{0.0, 0.0, 0.0};
  read_numbers(r, "size", "room", 3, Sign::kPositive, true, size);
  read_numbers(r, "origin", "room", 3, Sign::kAny, false, origin);
  read_number(r, "wall_thickness", "room", Sign::kPositive, false, room.wall);
  r.finish();
  room.origin = Eigen::Vector3d(origin[0], origin[1], origin[2]);
  room.size = Eigen::Vector3d(size[0], size[1], size[2]);

  const Eigen::Vector3d& o = room.origin;
  const Eigen::Vector3d& s = room.size;
  const double t = room.wall;
  const Eigen::Vector3d mid = o + 0.5 * s;
  // Floor and ceiling cover the walls' footprint; walls run between them, x walls cover corners.
  solids.push_back(make_box("room/floor", {mid.x(), mid.y(), o.z() - 0.5 * t},
                            {s.x() + 2 * t, s.y() + 2 * t, t}, 0.0));
  solids.push_back(make_box("room/ceiling", {mid.x(), mid.y(), o.z() + s.z() + 0.5 * t},
                            {s.x() + 2 * t, s.y() + 2 * t, t}, 0.0));
  solids.push_back(make_box("room/wall_xmin", {o.x() - 0.5 * t, mid.y(), mid.z()},
                            {t, s.y() + 2 * t, s.z()}, 0.0));
  solids.push_back(make_box("room/wall_xmax", {o.x() + s.x() + 0.5 * t, mid.y(), mid.z()},
                            {t, s.y() + 2 * t, s.z()}, 0.0));
  solids.push_back(make_box("room/wall_ymin", {mid.x(), o.y() - 0.5 * t, mid.z()},
                            {s.x(), t, s.z()}, 0.0));
  solids.push_back(make_box("room/wall_ymax", {mid.x(), o.y() + s.y() + 0.5 * t, mid.z()},
                            {s.x(), t, s.z()}, 0.0));
  return room;
}

void read_object(const json& j, std::size_t index, const Room& room, std::vector<Solid>& solids,
                 std::set<std::string>& names) {
  const std::string path = "objects[" + std::to_string(index) + "]";
  ConfigReader r(j, path);
  const json* type_j = field(r, "type", path, true);
  if (!type_j->is_string()) fail(path + ".type", "expected a string");
  const std::string type = type_j->get<std::string>();

  std::string name = type + std::to_string(index);
  if (const json* n = field(r, "name", path, false)) {
    if (!n->is_string() || n->get<std::string>().empty()) fail(path + ".name", "expected a non-empty string");
    name = n->get<std::string>();
  }
  if (!names.insert(name).second) fail(path + ".name", "duplicate object name '" + name + "'");

  double yaw = 0.0;
  const double floor = room.origin.z();

  if (type == "box") {
    std::vector<double> c, s;
    read_numbers(r, "center", path, 3, Sign::kAny, true, c);
    read_numbers(r, "size", path, 3, Sign::kPositive, true, s);
    read_number(r, "yaw", path, Sign::kAny, false, yaw);
    r.finish();
    solids.push_back(make_box(name, {c[0], c[1], c[2]}, {s[0], s[1], s[2]}, yaw));
  } else if (type == "cylinder") {
    std::vector<double> c;
    double radius = 0.0, height = 0.0;
    read_numbers(r, "center", path, 3, Sign::kAny, true, c);
    read_number(r, "radius", path, Sign::kPositive, true, radius);
    read_number(r, "height", path, Sign::kPositive, true, height);
    r.finish();
    Solid cyl;
    cyl.kind = Solid::Kind::kCylinder;
    cyl.center = Eigen::Vector3d(c[0], c[1], c[2]);
    cyl.half_size = Eigen::Vector3d(radius, radius, 0.5 * height);
    cyl.name = name;
    solids.push_back(cyl);
  } else if (type == "table") {
    std::vector<double> c, s;
    double height = 0.0, top = 0.04, leg = 0.05;
    read_numbers(r, "center", path, 2, Sign::kAny, true, c);
    read_numbers(r, "size", path, 2, Sign::kPositive, true, s);
    read_number(r, "height", path, Sign::kPositive, true, height);
    read_number(r, "top_thickness", path, Sign::kPositive, false, top);
    read_number(r, "leg_size", path, Sign::kPositive, false, leg);
    read_number(r, "yaw", path, Sign::kAny, false, yaw);
    r.finish();
    if (top >= height) fail(path + ".top_thickness", "must be less than height");
    if (2.0 * leg > std::min(s[0], s[1])) fail(path + ".leg_size", "legs wider than half the top");
    solids.push_back(make_box(name + "/top", place(c[0], c[1], yaw, 0, 0, floor + height - 0.5 * top),
                              {s[0], s[1], top}, yaw));
    const double lx = 0.5 * (s[0] - leg), ly = 0.5 * (s[1] - leg), lh = height - top;
    const double corners[4][2] = {{-lx, -ly}, {lx, -ly}, {lx, ly}, {-lx, ly}};
    for (int k = 0; k < 4; ++k) {
      solids.push_back(make_box(name + "/leg" + std::to_string(k + 1),
                                place(c[0], c[1], yaw, corners[k][0], corners[k][1], floor + 0.5 * lh),
                                {leg, leg, lh}, yaw));
    }
  } else if (type == "shelf") {
    std::vector<double> c, s;
    double shelves = 3, t = 0.02;
    read_numbers(r, "center", path, 2, Sign::kAny, true, c);
    read_numbers(r, "size", path, 3, Sign::kPositive, true, s);
    read_number(r, "shelves", path, Sign::kNonNegative, false, shelves);
    read_number(r, "thickness", path, Sign::kPositive, false, t);
    read_number(r, "yaw", path, Sign::kAny, false, yaw);
    r.finish();
    if (shelves != std::floor(shelves) || shelves > 100) {
      fail(path + ".shelves", "expected a whole number of boards (0..100)");
    }
    if (2.0 * t >= s[0] || t >= s[1] || t >= s[2]) fail(path + ".thickness", "too thick for size");
    const double w = s[0], d = s[1], h = s[2];
    // Local frame: width along x, depth along y, back panel on +y, open towards -y.
    solids.push_back(make_box(name + "/left", place(c[0], c[1], yaw, -0.5 * (w - t), 0, floor + 0.5 * h),
                              {t, d, h}, yaw));
    solids.push_back(make_box(name + "/right", place(c[0], c[1], yaw, 0.5 * (w - t), 0, floor + 0.5 * h),
                              {t, d, h}, yaw));
    solids.push_back(make_box(name + "/back", place(c[0], c[1], yaw, 0, 0.5 * (d - t), floor + 0.5 * h),
                              {w - 2 * t, t, h}, yaw));
    const int n = static_cast<int>(shelves);
    for (int k = 0; k < n; ++k) {
      const double z = n == 1 ? floor + 0.5 * t : floor + 0.5 * t + k * (h - t) / (n - 1);
      solids.push_back(make_box(name + "/board" + std::to_string(k + 1),
                                place(c[0], c[1], yaw, 0, -0.5 * t, z), {w - 2 * t, d - t, t}, yaw));
    }
  } else {
    fail(path + ".type", "unknown type '" + type + "' (box, cylinder, table, shelf)");
  }
}

// Slab test of the ray p + t q against the box |x_i| <= h_i; returns the entry t (0 if inside).
// With kAxis, axis is the axis whose slab the ray entered last (the face it came in through),
// -1 when p is inside the box.
template <bool kAxis>
inline bool slab_impl(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& h,
                      double& t_hit, int& axis) {
  double tn = -kInf, tf = kInf;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(q[i]) < kParallelEps) {
      if (std::abs(p[i]) > h[i]) return false;
      continue;
    }
    const double inv = 1.0 / q[i];
    double t0 = (-h[i] - p[i]) * inv, t1 = (h[i] - p[i]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if constexpr (kAxis) {
      if (t0 > tn) {
        tn = t0;
        axis = i;
      }
    } else {
      tn = std::max(tn, t0);
    }
    tf = std::min(tf, t1);
    if (tn > tf) return false;
  }
  if (tf < 0.0) return false;
  if constexpr (kAxis) {
    if (tn < 0.0) axis = -1;
  }
  t_hit = std::max(tn, 0.0);
  return true;
}

// Ray against one solid, in world coordinates; t_hit is the entry distance (0 from inside).
// With kFace, face is the RayHit::Face entered (box: in its own frame), -1 from inside.
template <bool kFace>
inline bool intersect_impl(const detail::SolidGeom& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                           double& t_hit, int& face) {
  const Eigen::Vector3d rel = o - g.center;
  if (!g.cylinder) {
    int axis = -1;
    bool hit;
    Eigen::Vector3d q = d;
    if (!g.rotated) {
      hit = slab_impl<kFace>(rel, d, g.half, t_hit, axis);
    } else {
      // Into the box frame: rotate by -yaw about z.
      const Eigen::Vector3d p(g.cos_yaw * rel.x() + g.sin_yaw * rel.y(),
                              -g.sin_yaw * rel.x() + g.cos_yaw * rel.y(), rel.z());
      q = Eigen::Vector3d(g.cos_yaw * d.x() + g.sin_yaw * d.y(), -g.sin_yaw * d.x() + g.cos_yaw * d.y(),
                          d.z());
      hit = slab_impl<kFace>(p, q, g.half, t_hit, axis);
    }
    if constexpr (kFace) {
      // Entering the slab of axis i moving along +i is coming in through its -i face.
      if (hit) face = axis < 0 ? -1 : 2 * axis + (q[axis] > 0.0 ? 1 : 0);
    }
    return hit;
  }
  // Vertical cylinder: the side's interval meets the caps' slab.
  const double r = g.half.x(), hz = g.half.z();
  double tn = -kInf, tf = kInf;
  int entered = RayHit::kSide;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double c = rel.x() * rel.x() + rel.y() * rel.y() - r * r;
  if (a < kParallelEps) {
    if (c > 0.0) return false;
  } else {
    const double b = rel.x() * d.x() + rel.y() * d.y();
    const double disc = b * b - a * c;
    if (disc < 0.0) return false;
    const double sq = std::sqrt(disc);
    tn = (-b - sq) / a;
    tf = (-b + sq) / a;
  }
  if (std::abs(d.z()) < kParallelEps) {
    if (std::abs(rel.z()) > hz) return false;
  } else {
    double t0 = (-hz - rel.z()) / d.z(), t1 = (hz - rel.z()) / d.z();
    if (t0 > t1) std::swap(t0, t1);
    if constexpr (kFace) {
      if (t0 > tn) entered = d.z() > 0.0 ? RayHit::kNegZ : RayHit::kPosZ;
    }
    tn = std::max(tn, t0);
    tf = std::min(tf, t1);
  }
  if (tn > tf || tf < 0.0) return false;
  if constexpr (kFace) face = tn < 0.0 ? -1 : entered;
  t_hit = std::max(tn, 0.0);
  return true;
}

inline bool intersect(const detail::SolidGeom& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                      double& t_hit) {
  int unused = 0;
  return intersect_impl<false>(g, o, d, t_hit, unused);
}

// Unit vector along local axis i (0..2) of g in the world frame, sign s.
Eigen::Vector3d world_axis(const detail::SolidGeom& g, int i, double s) {
  if (i == 0) return s * Eigen::Vector3d(g.cos_yaw, g.sin_yaw, 0.0);
  if (i == 1) return s * Eigen::Vector3d(-g.sin_yaw, g.cos_yaw, 0.0);
  return s * Eigen::Vector3d::UnitZ();
}

// Fills face, normal and local of hit for the ray o + t d known to meet g first at hit.distance.
void describe(const detail::SolidGeom& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayHit& hit) {
  double t = 0.0;
  int face = -1;
  intersect_impl<true>(g, o, d, t, face);
  const Eigen::Vector3d rel = o + hit.distance * d - g.center;
  if (g.cylinder) {
    hit.local = rel;
    if (face < 0) {  // from inside: the nearest of side and caps
      const double side = g.half.x() - std::hypot(rel.x(), rel.y()), cap = g.half.z() - std::abs(rel.z());
      face = side < cap ? RayHit::kSide : (rel.z() >= 0.0 ? RayHit::kPosZ : RayHit::kNegZ);
      hit.normal = -d;
    } else if (face == RayHit::kSide) {
      const double rr = std::hypot(rel.x(), rel.y());
      hit.normal = rr > 0.0 ? Eigen::Vector3d(rel.x() / rr, rel.y() / rr, 0.0) : Eigen::Vector3d(-d);
    } else {
      hit.normal = Eigen::Vector3d(0.0, 0.0, face == RayHit::kPosZ ? 1.0 : -1.0);
    }
    hit.face = face;
    return;
  }
  hit.local = Eigen::Vector3d(g.cos_yaw * rel.x() + g.sin_yaw * rel.y(),
                              -g.sin_yaw * rel.x() + g.cos_yaw * rel.y(), rel.z());
  if (face < 0) {  // from inside: the nearest face
    int best = 0;
    double gap = kInf;
    for (int i = 0; i < 3; ++i) {
      const double gi = g.half[i] - std::abs(hit.local[i]);
      if (gi < gap) {
        gap = gi;
        best = i;
      }
    }
    hit.face = 2 * best + (hit.local[best] < 0.0 ? 1 : 0);
    hit.normal = -d;
    return;
  }
  hit.face = face;
  hit.normal = world_axis(g, face / 2, face % 2 == 0 ? 1.0 : -1.0);
}

// castRay into the .bt truth; t as raycast() documents, axis the hit voxel's face (RayHit::Face
// along the world axes), normal its outward normal (-dir from inside).
bool octree_cast(const octomap::OcTree& tree, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                 double max_range, double& t, int& face, Eigen::Vector3d& normal) {
  // castRay returns the centre of the first occupied voxel; the distance is the ray's entry
  // into that voxel's cube (exact for the voxel, 0 when the origin is inside it).
  octomap::point3d end;
  const octomap::point3d o(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                           static_cast<float>(origin.z()));
  const octomap::point3d d(static_cast<float>(dir.x()), static_cast<float>(dir.y()),
                           static_cast<float>(dir.z()));
  if (!tree.castRay(o, d, end, /*ignoreUnknownCells=*/true, max_range)) return false;
  const double h = 0.5 * tree.getResolution();
  const Eigen::Vector3d c(end.x(), end.y(), end.z());
  int axis = -1;
  t = 0.0;
  if (!slab_impl<true>(origin - c, dir, Eigen::Vector3d::Constant(h * (1.0 + 1e-6)), t, axis)) {
    t = std::max(0.0, (c - origin).norm() - h);  // grazing numerical miss: approximate
    const Eigen::Vector3d p = origin + t * dir - c;
    p.cwiseAbs().maxCoeff(&axis);
    if (t == 0.0) axis = -1;
  }
  if (t > max_range) return false;
  if (axis < 0) {
    const Eigen::Vector3d p = origin - c;
    p.cwiseAbs().maxCoeff(&axis);
    face = 2 * axis + (p[axis] < 0.0 ? 1 : 0);
    normal = -dir;
  } else {
    const bool positive = dir[axis] < 0.0;  // moving along -axis: entered through the + face
    face = 2 * axis + (positive ? 0 : 1);
    normal = Eigen::Vector3d::Zero();
    normal[axis] = positive ? 1.0 : -1.0;
  }
  return true;
}

// Cheap rejection: the ray cannot meet g's bounding sphere closer than best.
inline bool sphere_rejects(const detail::SolidGeom& g, const Eigen::Vector3d& o,
                           const Eigen::Vector3d& d, double best) {
  const Eigen::Vector3d v = g.center - o;
  const double tca = v.dot(d);
  const double r = g.radius;
  if (tca + r < 0.0 || tca - r > best) return true;
  return v.squaredNorm() - tca * tca > r * r;
}

bool inside(const detail::SolidGeom& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3d rel = p - g.center;
  if (std::abs(rel.z()) > g.half.z()) return false;
  if (g.cylinder) return rel.x() * rel.x() + rel.y() * rel.y() <= g.half.x() * g.half.x();
  const double x = g.cos_yaw * rel.x() + g.sin_yaw * rel.y();
  const double y = -g.sin_yaw * rel.x() + g.cos_yaw * rel.y();
  return std::abs(x) <= g.half.x() && std::abs(y) <= g.half.y();
}

std::string extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return ext;
}

std::string stem(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = base.find_last_of('.');
  return dot == std::string::npos ? base : base.substr(0, dot);
}

}  // namespace

void Scene::prepare() {
  geom_.clear();
  geom_.reserve(solids_.size());
  for (const Solid& s : solids_) {
    detail::SolidGeom g;
    g.center = s.center;
    g.half = s.half_size;
    g.cylinder = s.kind == Solid::Kind::kCylinder;
    if (!g.cylinder) {
      g.cos_yaw = std::cos(s.yaw);
      g.sin_yaw = std::sin(s.yaw);
      g.rotated = s.yaw != 0.0;
      g.radius = s.half_size.norm();
    } else {
      g.radius = std::hypot(s.half_size.x(), s.half_size.z());
    }
    geom_.push_back(g);
  }
}

Scene Scene::from_json(const nlohmann::json& j) {
  Scene scene;
  ConfigReader r(j, "scene");
  scene.name_ = "scene";
  if (const json* n = r.child("name")) {
    if (!n->is_string()) fail("name", "expected a string");
    scene.name_ = n->get<std::string>();
  }
  const json* room_j = r.child("room");
  if (!room_j) fail("room", "missing");
  const Room room = read_room(*room_j, scene.solids_);
  scene.bounds_min_ = room.origin;
  scene.bounds_max_ = room.origin + room.size;

  if (const json* objs = r.child("objects")) {
    if (!objs->is_array()) fail("objects", "expected an array");
    std::set<std::string> names;
    for (std::size_t i = 0; i < objs->size(); ++i) read_object((*objs)[i], i, room, scene.solids_, names);
  }

  scene.robot_start_ = {room.origin.x() + 0.5 * room.size.x(), room.origin.y() + 0.5 * room.size.y(), 0.0};
  if (const json* rs = r.child("robot_start")) {
    ConfigReader sr(*rs, "robot_start");
    read_number(sr, "x", "robot_start", Sign::kAny, true, scene.robot_start_.x);
    read_number(sr, "y", "robot_start", Sign::kAny, true, scene.robot_start_.y);
    read_number(sr, "yaw", "robot_start", Sign::kAny, false, scene.robot_start_.yaw);
    sr.finish();
  }
  r.finish();

  scene.prepare();
  const RobotStart& st = scene.robot_start_;
  if (st.x <= scene.bounds_min_.x() || st.x >= scene.bounds_max_.x() || st.y <= scene.bounds_min_.y() ||
      st.y >= scene.bounds_max_.y()) {
    fail("robot_start", "outside the room");
  }
  // The robot's column (up to 1.6 m above the floor) must be free.
  for (double z = 0.05; z <= std::min(1.6, room.size.z()); z += 0.05) {
    const Eigen::Vector3d p(st.x, st.y, room.origin.z() + z);
    for (std::size_t i = 0; i < scene.geom_.size(); ++i) {
      if (inside(scene.geom_[i], p)) fail("robot_start", "inside '" + scene.solids_[i].name + "'");
    }
  }
  return scene;
}

Scene Scene::from_octree(std::shared_ptr<const octomap::OcTree> truth) {
  if (!truth) throw std::invalid_argument("Scene::from_octree: null tree");
  if (truth->size() == 0) throw std::runtime_error("Scene::from_octree: the tree has no nodes");
  Scene scene;
  scene.name_ = "octree";
  double x0, y0, z0, x1, y1, z1;
  truth->getMetricMin(x0, y0, z0);
  truth->getMetricMax(x1, y1, z1);
  scene.bounds_min_ = Eigen::Vector3d(x0, y0, z0);
  scene.bounds_max_ = Eigen::Vector3d(x1, y1, z1);
  scene.truth_ = std::move(truth);

  // robot_start: the bounds' centre until sim::choose_start (start.hpp) picks one where the body fits.
  scene.robot_start_ = {0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0};
  return scene;
}

std::size_t Scene::remove_isolated_voxels(octomap::OcTree& tree) {
  // Finest occupied leaves without an occupied 26-neighbour (a pruned block is never alone).
  std::vector<octomap::OcTreeKey> lone;
  const unsigned depth = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (it.getDepth() != depth || !tree.isNodeOccupied(*it)) continue;
    const octomap::OcTreeKey k = it.getKey();
    bool alone = true;
    for (int dx = -1; dx <= 1 && alone; ++dx)
      for (int dy = -1; dy <= 1 && alone; ++dy)
        for (int dz = -1; dz <= 1 && alone; ++dz) {
          if (!dx && !dy && !dz) continue;
          const octomap::OcTreeKey q(static_cast<octomap::key_type>(k[0] + dx), static_cast<octomap::key_type>(k[1] + dy),
                                     static_cast<octomap::key_type>(k[2] + dz));
          const octomap::OcTreeNode* n = tree.search(q);
          alone = !(n && tree.isNodeOccupied(n));
        }
    if (alone) lone.push_back(k);
  }
  // Set free (octomap asserts when deleting leaves of an unpruned tree this way).
  for (const auto& k : lone) tree.setNodeValue(k, tree.getClampingThresMinLog());
  return lone.size();
}

Scene Scene::load(const std::string& path) {
  const std::string ext = extension(path);
  if (ext == ".json") {
    const json j = core::read_json_file(path);
    try {
      Scene s = from_json(j);
      if (!j.contains("name")) s.name_ = stem(path);
      return s;
    } catch (const std::exception& e) {
      throw ConfigError("'" + path + "': " + e.what());
    }
  }
  if (ext == ".bt") {
    auto tree = std::make_shared<octomap::OcTree>(0.1);
    if (!tree->readBinary(path)) {
      throw std::runtime_error("'" + path + "': cannot read an OctoMap binary tree (.bt)");
    }
    if (tree->size() == 0) throw std::runtime_error("'" + path + "': the tree has no nodes");
    const std::size_t removed = remove_isolated_voxels(*tree);
    Scene s = from_octree(std::move(tree));
    s.isolated_removed_ = removed;
    s.name_ = stem(path);
    return s;
  }
  throw std::runtime_error("'" + path + "': unknown scene file extension (expected .json or .bt)");
}

void Scene::solids_in_cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double half_angle,
                           double max_range, std::vector<std::uint32_t>& out) const {
  for (std::size_t i = 0; i < geom_.size(); ++i) {
    const detail::SolidGeom& g = geom_[i];
    const Eigen::Vector3d v = g.center - apex;
    const double dist = v.norm();
    if (dist <= g.radius) {
      out.push_back(static_cast<std::uint32_t>(i));
      continue;
    }
    if (dist - g.radius > max_range) continue;
    const double phi = std::acos(std::clamp(v.dot(axis) / dist, -1.0, 1.0));
    const double alpha = std::asin(std::min(1.0, g.radius / dist));
    if (phi <= half_angle + alpha + 1e-9) out.push_back(static_cast<std::uint32_t>(i));
  }
}

namespace {
struct Nearest {
  double t;
  std::uint32_t index;
};

// The nearest hit among the solids for_each visits (for_each(visit) calls visit(index, geom) for
// each), within max_range.
template <typename ForEach>
std::optional<Nearest> nearest_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                   double max_range, ForEach for_each) {
  double best = max_range;
  std::uint32_t best_index = 0;
  bool hit = false;
  for_each([&](std::uint32_t index, const detail::SolidGeom& g) {
    if (sphere_rejects(g, origin, dir, best)) return;
    double t;
    if (intersect(g, origin, dir, t) && t <= best) {
      best = t;
      best_index = index;
      hit = true;
    }
  });
  if (!hit) return std::nullopt;
  return Nearest{best, best_index};
}
}  // namespace

std::optional<double> Scene::raycast_among(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                           double max_range,
                                           const std::vector<std::uint32_t>& candidates) const {
  if (!(max_range > 0.0)) return std::nullopt;
  double best = max_range;
  bool hit = false;
  if (truth_) {  // the tree, then the solids added to it (a search's target) nearer than its hit
    int face = 0;
    Eigen::Vector3d normal;
    double t = 0.0;
    if (octree_cast(*truth_, origin, dir, max_range, t, face, normal)) {
      // The hit a hair inside the voxel it met (2 % of a voxel deep), not on its face: a point
      // on a face is on the boundary of two voxels, and half the points of a floor seen so would
      // fall in the (free) voxel above it, which the map would then take as an obstacle.
      const double inset = 0.02 * truth_->getResolution() / std::max(std::abs(dir.dot(normal)), 0.05);
      best = std::min(t + inset, max_range);
      hit = true;
    }
  }
  const auto n = nearest_hit(origin, dir, best, [&](auto&& visit) {
    for (const std::uint32_t i : candidates) visit(i, geom_[i]);
  });
  if (n) return n->t;
  if (hit) return best;
  return std::nullopt;
}

std::optional<double> Scene::raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                     double max_range) const {
  std::vector<std::uint32_t> all(geom_.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  if (all.empty() || !truth_) {
    if (!(max_range > 0.0)) return std::nullopt;
    if (truth_) {
      double t = 0.0;
      int face = 0;
      Eigen::Vector3d normal;
      if (!octree_cast(*truth_, origin, dir, max_range, t, face, normal)) return std::nullopt;
      return t;
    }
  }
  return raycast_among(origin, dir, max_range, all);
}

std::optional<RayHit> Scene::raycast_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                         double max_range,
                                         const std::vector<std::uint32_t>& candidates) const {
  if (!(max_range > 0.0)) return std::nullopt;
  RayHit hit;
  double best = max_range;
  bool tree_hit = false;
  if (truth_ && octree_cast(*truth_, origin, dir, max_range, hit.distance, hit.face, hit.normal)) {
    hit.solid = RayHit::kNoSolid;
    hit.local = origin + hit.distance * dir;
    best = hit.distance;
    tree_hit = true;
  }
  const auto n = nearest_hit(origin, dir, best, [&](auto&& visit) {
    for (const std::uint32_t i : candidates) visit(i, geom_[i]);
  });
  if (!n) {
    if (tree_hit) return hit;
    return std::nullopt;
  }
  hit.distance = n->t;
  hit.solid = n->index;
  describe(geom_[n->index], origin, dir, hit);
  return hit;
}

std::optional<RayHit> Scene::raycast_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                         double max_range) const {
  std::vector<std::uint32_t> all(geom_.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  return raycast_hit(origin, dir, max_range, all);
}

std::uint32_t Scene::add_solid(const Solid& solid) {
  auto finite_positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!solid.center.allFinite() || !std::isfinite(solid.yaw)) {
    throw std::invalid_argument("Scene::add_solid: '" + solid.name + "': centre and yaw must be finite");
  }
  for (int i = 0; i < 3; ++i) {
    if (!finite_positive(solid.half_size[i])) {
      throw std::invalid_argument("Scene::add_solid: '" + solid.name +
                                  "': half sizes must be finite and > 0");
    }
  }
  if (solid.kind == Solid::Kind::kCylinder && solid.half_size.x() != solid.half_size.y()) {
    throw std::invalid_argument("Scene::add_solid: '" + solid.name +
                                "': a cylinder needs half_size.x == half_size.y");
  }
  if (solids_.size() >= RayHit::kNoSolid) throw std::length_error("Scene::add_solid: too many solids");
  solids_.push_back(solid);
  prepare();
  return static_cast<std::uint32_t>(solids_.size() - 1);
}

void Scene::restrict_to(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  if (!lo.allFinite() || !hi.allFinite()) throw std::invalid_argument("the region's bounds must be finite");
  const Eigen::Vector3d a = bounds_min_.cwiseMax(lo), b = bounds_max_.cwiseMin(hi);
  if ((b.array() <= a.array()).any()) {
    std::ostringstream why;
    why << "the region [" << lo.transpose() << "] .. [" << hi.transpose() << "] does not meet the map's bounds ["
        << bounds_min_.transpose() << "] .. [" << bounds_max_.transpose() << "]";
    throw std::invalid_argument(why.str());
  }
  bounds_min_ = a;
  bounds_max_ = b;
  ground_ = std::make_shared<GroundOnce>();  // found again, in the region
  if (robot_start_.x < a.x() || robot_start_.x > b.x() || robot_start_.y < a.y() || robot_start_.y > b.y())
    robot_start_ = {0.5 * (a.x() + b.x()), 0.5 * (a.y() + b.y()), robot_start_.yaw};
}

const world::GroundModel* Scene::ground() const {
  if (!truth_) return nullptr;
  std::call_once(ground_->once, [this] {
    auto s = std::make_shared<world::Surfaces>(world::surfaces_of(
        *truth_, bounds_min_.x(), bounds_min_.y(), bounds_min_.z(), bounds_max_.x(), bounds_max_.y(), bounds_max_.z()));
    world::GroundParams p;
    p.step_max = step_max_;
    p.body_area = body_area_;
    auto g = std::make_shared<world::GroundModel>(world::GroundModel::largest(*s, p));
    ground_->surfaces = std::move(s);
    ground_->median = g->median_floor();
    ground_->model = std::move(g);
  });
  if (!ground_->model || ground_->model->empty() || !std::isfinite(ground_->median))
    throw std::runtime_error("'" + name_ + "': no floor in the map (no occupied voxel with free space above it)");
  return ground_->model.get();
}

const world::Surfaces* Scene::surfaces() const {
  if (!truth_) return nullptr;
  ground();
  return ground_->surfaces.get();
}

double Scene::floor_at(double x, double y) const {
  if (!truth_) return bounds_min_.z();
  const world::GroundModel* g = ground();
  if (const auto h = g->height_at(x, y)) return *h;
  return ground_->median;
}

double Scene::floor_under(double x, double y, double r) const {
  if (!truth_) return bounds_min_.z();
  const world::GroundModel* g = ground();
  double best = -std::numeric_limits<double>::infinity();
  // Every cell the square touches.
  const double res = g->resolution();
  const int x0 = static_cast<int>(std::floor((x - r - g->origin_x()) / res)), x1 = static_cast<int>(std::floor((x + r - g->origin_x()) / res));
  const int y0 = static_cast<int>(std::floor((y - r - g->origin_y()) / res)), y1 = static_cast<int>(std::floor((y + r - g->origin_y()) / res));
  for (int ix = std::max(0, x0); ix <= std::min(g->nx() - 1, x1); ++ix)
    for (int iy = std::max(0, y0); iy <= std::min(g->ny() - 1, y1); ++iy) {
      const auto k = g->kind(ix, iy);
      if (k == world::GroundModel::Kind::kFloor || k == world::GroundModel::Kind::kInferred)
        best = std::max(best, static_cast<double>(g->height(ix, iy)));
    }
  return std::isfinite(best) ? best : floor_at(x, y);
}

bool Scene::occupied(const Eigen::Vector3d& p) const {
  if (truth_) {
    const octomap::OcTreeNode* n = truth_->search(p.x(), p.y(), p.z());
    if (n && truth_->isNodeOccupied(n)) return true;
  }
  for (const detail::SolidGeom& g : geom_) {
    if (inside(g, p)) return true;
  }
  return false;
}

}  // namespace vsearch::sim
