// The target belief: p(v, t) updated view by view with occlusion by the map (see target_belief.hpp).
#include "vsearch/probability/target_belief.hpp"

#include "vsearch/world_model/dense_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace vsearch::probability {

TargetBelief::TargetBelief(const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max,
                           const TargetBeliefParams& params)
    : params_(params) {
  if (!(params.resolution > 0) || !std::isfinite(params.resolution))
    throw std::invalid_argument("target belief: resolution must be finite > 0");
  if (!(params.z_max > 0) || !std::isfinite(params.z_max)) throw std::invalid_argument("target belief: z_max must be finite > 0");
  if (!(params.kernel_sigma > 0) || !(params.confidence_radius > 0))
    throw std::invalid_argument("target belief: kernel_sigma and confidence_radius must be > 0");
  if (!(params.object_size >= 0) || !std::isfinite(params.object_size) || !(params.thing_evidence >= 1) ||
      !std::isfinite(params.thing_evidence))
    throw std::invalid_argument(
        "target belief: object_size must be finite >= 0 and thing_evidence finite >= 1");
  if (!box_min.allFinite() || !box_max.allFinite() || !(box_max.array() > box_min.array()).all())
    throw std::invalid_argument("target belief: the environment's box is empty or not finite");
  Eigen::Vector3d hi = box_max;
  hi.z() = std::min(box_max.z(), box_min.z() + params.z_max);
  const Eigen::Vector3d extent = hi - box_min;
  const int nx = std::max(1, static_cast<int>(std::ceil(extent.x() / params.resolution - 1e-9)));
  const int ny = std::max(1, static_cast<int>(std::ceil(extent.y() / params.resolution - 1e-9)));
  const int nz = std::max(1, static_cast<int>(std::ceil(extent.z() / params.resolution - 1e-9)));
  // Checks the detector's parameters once, with a harmless query.
  (void)detection_probability(params.detector, core::SensorConfiguration{}, Eigen::Vector3d(1, 0, 1.4));
  grid_ = uniform(box_min, params.resolution, nx, ny, nz, [](std::size_t) { return true; });
  summarise();
}

bool TargetBelief::visible(const world::OccupancyMap& map, const Eigen::Vector3d& origin,
                           const Eigen::Vector3d& q, double hidden_within) {
  const double step = map.resolution();
  const Eigen::Vector3d d = q - origin;
  const double len = d.norm();
  if (!(len > 0)) return true;
  const Eigen::Vector3d u = d / len;
  // Up to 1.5 map voxels short of q (or hidden_within): the voxels around q may be the target's
  // own surface.
  const double near = std::max(1.5 * step, hidden_within);
  for (double t = step; t < len - near; t += step)
    if (map.state_at(origin + t * u) != world::VoxelState::kFree) return false;
  return true;
}

namespace {

using world::VoxelState;

// The support rule and exposure on a dense copy of the map (one byte a voxel: the update walks
// every voxel of the grid).
bool supported_in(const world::DenseView& m, const Eigen::Vector3d& q, double support_depth) {
  const Eigen::Vector3i v = m.voxel_of(q);
  // The target would make q's own map voxel occupied (q lies inside the box wherever in the
  // voxel its centre is): known free there, the target is not there.
  if (m.at(v.x(), v.y(), v.z()) == VoxelState::kFree) return false;
  const int n = static_cast<int>(std::floor(support_depth / m.resolution() + 1e-9));
  // Inside solid matter (a wall, a cabinet's side): occupied from one voxel above q up to
  // support_depth above it leaves no room for the object's top.
  bool solid = true;
  for (int s = 1; s <= n && solid; ++s) solid = m.at(v.x(), v.y(), v.z() + s) == VoxelState::kOccupied;
  if (solid) return false;
  for (int s = 1; s <= n; ++s)
    if (m.at(v.x(), v.y(), v.z() - s) != VoxelState::kFree) return true;
  return false;
}

bool exposed_in(const world::DenseView& m, const Eigen::Vector3d& q, double reach) {
  const Eigen::Vector3i v = m.voxel_of(q);
  const VoxelState own = m.at(v.x(), v.y(), v.z());
  if (own == VoxelState::kFree) return true;
  const int steps = std::max(1, static_cast<int>(std::lround(reach / m.resolution())));
  static constexpr int kDirs[5][3] = {{0, 0, 1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  for (const auto& d : kDirs) {
    // An occupied q is seen through occupied voxels upwards only (the target's own body, a
    // support's thickness): sideways that would run along a floor or a box's bottom to the free
    // space beyond.
    const int n = own == VoxelState::kOccupied && d[2] == 0 ? 1 : steps;
    for (int s = 1; s <= n; ++s) {
      const VoxelState st = m.at(v.x() + s * d[0], v.y() + s * d[1], v.z() + s * d[2]);
      if (st == VoxelState::kFree) return true;
      if (st != own) break;  // another surface (or the unknown behind a surface) hides q this way
    }
  }
  return false;
}

// Whether the occupied voxel (x, y) of layer z is in a piece of that layer (its 8-connected
// occupied voxels) that fits in a square of `longest` voxels: a wall, a table top or a cabinet's
// side runs on beyond it, a table leg's top joins the table. Voxels occupied in layer `above` too
// (the layer over the thing's top) are a surface going on above it, a shelf's back panel or a
// wall the thing stands against, and are left out; then they must be on one side of the piece
// (on two opposite sides it is a gap in the surface) and the piece must hold a voxel not next to
// any of them (a thing stands out from the panel; depth noise on a panel's face does not).
bool small_in_layer(const world::DenseView& m, int x, int y, int z, int longest, int above) {
  auto occupied = [&](int a, int b, int c) { return m.at(a, b, c) == VoxelState::kOccupied; };
  std::vector<Eigen::Vector2i> piece{{x, y}}, panel;
  int x0 = x, x1 = x, y0 = y, y1 = y;
  for (std::size_t k = 0; k < piece.size(); ++k) {
    const Eigen::Vector2i c = piece[k];
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const Eigen::Vector2i n(c.x() + dx, c.y() + dy);
        if (!occupied(n.x(), n.y(), z) || std::find(piece.begin(), piece.end(), n) != piece.end()) continue;
        if (occupied(n.x(), n.y(), above)) {
          if (std::find(panel.begin(), panel.end(), n) == panel.end()) panel.push_back(n);
          continue;
        }
        piece.push_back(n);
        x0 = std::min(x0, n.x()), x1 = std::max(x1, n.x()), y0 = std::min(y0, n.y()),
        y1 = std::max(y1, n.y());
        if (x1 - x0 + 1 > longest || y1 - y0 + 1 > longest) return false;
      }
  }
  if (panel.empty()) return true;
  // A gap in a surface has it on two opposite sides (right beyond the piece's box, not at its corners).
  auto beyond = [&](auto side) { return std::any_of(panel.begin(), panel.end(), side); };
  auto in_x = [&](const Eigen::Vector2i& w) { return w.x() >= x0 && w.x() <= x1; };
  auto in_y = [&](const Eigen::Vector2i& w) { return w.y() >= y0 && w.y() <= y1; };
  if ((beyond([&](const auto& w) { return w.x() < x0 && in_y(w); }) &&
       beyond([&](const auto& w) { return w.x() > x1 && in_y(w); })) ||
      (beyond([&](const auto& w) { return w.y() < y0 && in_x(w); }) &&
       beyond([&](const auto& w) { return w.y() > y1 && in_x(w); })))
    return false;
  return std::any_of(piece.begin(), piece.end(), [&](const Eigen::Vector2i& c) {
    return std::none_of(panel.begin(), panel.end(), [&](const Eigen::Vector2i& w) {
      return std::abs(w.x() - c.x()) <= 1 && std::abs(w.y() - c.y()) <= 1;
    });
  });
}

bool thing_sized_in(const world::DenseView& m, const Eigen::Vector3d& q, double size, double depth) {
  const Eigen::Vector3i v = m.voxel_of(q);
  auto occupied = [&](int z) { return m.at(v.x(), v.y(), z) == VoxelState::kOccupied; };
  if (!occupied(v.z())) return false;
  // Its top: up through occupied voxels to a free one within depth, with no occupied voxel in the
  // two above it (a hole in a leg is no top).
  const int up = std::max(1, static_cast<int>(std::lround(depth / m.resolution())));
  int top = v.z();
  while (top - v.z() < up && occupied(top + 1)) ++top;
  if (m.at(v.x(), v.y(), top + 1) != VoxelState::kFree || occupied(top + 2) || occupied(top + 3))
    return false;
  // q's layer and the top's in small pieces: a span of size metres touches up to
  // floor(size / resolution) + 2 voxels, and depth noise makes a thing look a voxel larger on
  // each side.
  const int longest = static_cast<int>(std::floor(size / m.resolution() + 1e-9)) + 4;
  return small_in_layer(m, v.x(), v.y(), v.z(), longest, top + 1) &&
         (top == v.z() || small_in_layer(m, v.x(), v.y(), top, longest, top + 1));
}

// The map around q, far enough for any rule (a thing's piece of layer may reach size and four
// voxels from q).
world::DenseView around(const world::OccupancyMap& map, const Eigen::Vector3d& q, double r) {
  const Eigen::Vector3d d = Eigen::Vector3d::Constant(r + 5 * map.resolution());
  return world::DenseView::of(map, {q - d, q + d});
}

}  // namespace

bool TargetBelief::supported(const world::OccupancyMap& map, const Eigen::Vector3d& q, double support_depth) {
  return supported_in(around(map, q, support_depth), q, support_depth);
}

bool TargetBelief::exposed(const world::OccupancyMap& map, const Eigen::Vector3d& q, double reach) {
  return exposed_in(around(map, q, reach), q, reach);
}

bool TargetBelief::thing_sized(const world::OccupancyMap& map, const Eigen::Vector3d& q, double size,
                               double depth) {
  return thing_sized_in(around(map, q, std::max(size, depth)), q, size, depth);
}

double TargetBelief::mass_near(const Eigen::Vector3d& x, double radius) const {
  const double r2 = radius * radius;
  const double res = grid_.resolution;
  const auto lo = ((x.array() - radius - grid_.origin.array()) / res).floor().cast<int>();
  const auto hi = ((x.array() + radius - grid_.origin.array()) / res).floor().cast<int>();
  double m = 0;
  for (int iz = std::max(0, lo.z()); iz <= std::min(grid_.nz - 1, hi.z()); ++iz)
    for (int iy = std::max(0, lo.y()); iy <= std::min(grid_.ny - 1, hi.y()); ++iy)
      for (int ix = std::max(0, lo.x()); ix <= std::min(grid_.nx - 1, hi.x()); ++ix) {
        const std::size_t i = grid_.index(ix, iy, iz);
        if ((grid_.centre(i) - x).squaredNorm() <= r2) m += grid_.p[i];
      }
  return m;
}

std::vector<MassPlace> TargetBelief::places() const {
  if (exposed_.size() != grid_.p.size()) return mass_places(grid_, params_.confidence_radius);
  ProbabilityGrid e = grid_;
  for (std::size_t i = 0; i < e.p.size(); ++i)
    if (!exposed_[i]) e.p[i] = 0;
  const PlaceRule rule;
  return mass_places(e, params_.confidence_radius, rule.k, rule.spacing, rule.min_share, &grid_);
}

void TargetBelief::summarise() {
  BeliefSummary& s = summary_;
  s.detections = static_cast<std::uint32_t>(detections_.size());
  s.max_voxel_p = 0;
  std::size_t arg = 0;
  for (std::size_t i = 0; i < grid_.p.size(); ++i)
    if (grid_.p[i] > s.max_voxel_p) {
      s.max_voxel_p = grid_.p[i];
      arg = i;
    }
  s.has_position = !detections_.empty();
  if (s.has_position) {
    double best = -1;
    for (const auto& x : detections_) {
      const double m = mass_near(x, params_.confidence_radius);
      if (m > best) {
        best = m;
        s.best = x;
      }
    }
    s.confidence = best;
  } else {
    s.best = grid_.centre(arg);
    s.confidence = mass_near(s.best, params_.confidence_radius);
  }
  s.places = places();
}

BeliefSummary TargetBelief::update(const ViewDetections& v, const world::OccupancyMap& map) {
  const auto& c = v.camera;
  if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.pan) || !std::isfinite(c.tilt))
    throw std::invalid_argument("view " + std::to_string(v.view_id) + ": the camera configuration is not finite");
  for (const auto& p : v.poses) {
    if (!p.position.allFinite())
      throw std::invalid_argument("view " + std::to_string(v.view_id) + ": a detected position is not finite");
    if (!(p.likelihood >= 0 && p.likelihood <= 1))
      throw std::invalid_argument("view " + std::to_string(v.view_id) + ": a likelihood is not in [0, 1] (" +
                                  std::to_string(p.likelihood) + ")");
  }
  summary_.view_id = v.view_id;
  summary_.detected = !v.poses.empty();
  summary_.likelihood = 0;
  summary_.inliers = 0;
  summary_.detection_prior = 0;
  if (v.poses.empty()) {
    DetectorModel detector = params_.detector;  // at the camera's own height, where the view says it
    if (std::isfinite(v.camera_z)) detector.z_head = v.camera_z;
    const Eigen::Vector3d origin = core::sensor_pose(c, detector.z_head).translation();
    try {
      // A thing of the object's size is seen when its near side is: were the target that thing,
      // its face would be there, whichever voxel of it holds its centre.
      const bool marked = marks_.size() == grid_.p.size();
      summary_.detection_prior = update_miss(grid_, detector, c, [&](std::size_t i) {
        return visible(map, origin, grid_.centre(i),
                       marked && (marks_[i] & kThing) ? params_.object_size : 0.0);
      });
    } catch (const std::domain_error&) {
      ++resets_;  // keeps p: a certain miss is the detector's model failing, not evidence
    }
  } else {
    for (const auto& p : v.poses) {
      update_detection(grid_, p.position, p.likelihood, params_.kernel_sigma);
      detections_.push_back(p.position);
      detection_likelihood_.push_back(p.likelihood);
      if (p.likelihood > summary_.likelihood) {
        summary_.likelihood = p.likelihood;
        summary_.inliers = p.inliers;
      }
    }
  }
  // The map over the grid, one byte a voxel, with room for either rule's walk beyond it.
  const double reach = params_.support_depth > 0 ? params_.support_depth : 2 * grid_.resolution;
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(
      std::max({reach, params_.support_depth, params_.object_size}) + 5 * map.resolution());
  const Eigen::Vector3d extent(grid_.nx * grid_.resolution, grid_.ny * grid_.resolution,
                               grid_.nz * grid_.resolution);
  const world::DenseView view =
      world::DenseView::of(map, {grid_.origin - margin, grid_.origin + extent + margin});
  if (marks_.size() != grid_.p.size()) marks_.assign(grid_.p.size(), 0);
  if (params_.support_depth > 0) {
    // Voxels found without support keep kUnsupportedShare of their p, once (a detection there
    // can still raise it: the map may be wrong), and lose the thing evidence; the things the map
    // shows now hold it, the others no longer; then renormalised.
    const double ev = params_.object_size > 0 ? params_.thing_evidence : 1.0;
    std::size_t dropped = 0, changed = 0;
    for (std::size_t i = 0; i < grid_.p.size(); ++i) {
      std::uint8_t& mark = marks_[i];
      if ((mark & kPruned) || grid_.p[i] <= 0) continue;
      const Eigen::Vector3d q = grid_.centre(i);
      if (!supported_in(view, q, params_.support_depth)) {
        grid_.p[i] *= kUnsupportedShare / ((mark & kThing) ? ev : 1.0);
        mark = kPruned;
        ++dropped;
        continue;
      }
      if (ev == 1.0) continue;
      const bool thing = thing_sized_in(view, q, params_.object_size, params_.support_depth);
      if (thing == ((mark & kThing) != 0)) continue;
      grid_.p[i] *= thing ? ev : 1.0 / ev;
      mark = static_cast<std::uint8_t>(thing ? (mark | kThing) : (mark & ~kThing));
      ++changed;
    }
    if (dropped || changed) {
      const double total = grid_.sum();
      if (total > 0)
        for (double& x : grid_.p) x /= total;
      unsupported_ += dropped;
    }
  }
  // The exposed mass for the places (voxels without support hold next to nothing: not walked).
  exposed_.assign(grid_.p.size(), 0);
  for (std::size_t i = 0; i < grid_.p.size(); ++i)
    if (grid_.p[i] > 0 && !(marks_[i] & kPruned)) exposed_[i] = exposed_in(view, grid_.centre(i), reach);
  ++summary_.version;
  summarise();
  return summary_;
}

namespace {
constexpr char kBeliefMagic[8] = {'V', 'S', 'T', 'B', 'E', 'L', '0', '1'};

struct Out {
  std::ofstream& f;
  template <typename T>
  void put(const T& v) { f.write(reinterpret_cast<const char*>(&v), sizeof v); }
  template <typename T>
  void put_all(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
};
struct In {
  std::ifstream& f;
  const std::string& path;
  std::uint64_t left;  // bytes
  void need(std::uint64_t n, const char* what) {
    if (n > left) throw std::runtime_error("'" + path + "' is truncated (in " + what + ")");
    left -= n;
  }
  template <typename T>
  T get(const char* what) {
    T v;
    need(sizeof v, what);
    f.read(reinterpret_cast<char*>(&v), sizeof v);
    return v;
  }
  template <typename T>
  std::vector<T> get_all(const char* what) {
    const auto n = get<std::uint64_t>(what);
    if (n > left / sizeof(T)) throw std::runtime_error("'" + path + "' is truncated (in " + what + ")");
    need(n * sizeof(T), what);
    std::vector<T> v(n);
    f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    return v;
  }
};
}  // namespace

void TargetBelief::save(const std::string& path) const {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  Out o{f};
  f.write(kBeliefMagic, sizeof kBeliefMagic);
  o.put(grid_.nx), o.put(grid_.ny), o.put(grid_.nz), o.put(grid_.resolution);
  o.put(grid_.origin.x()), o.put(grid_.origin.y()), o.put(grid_.origin.z());
  o.put_all(grid_.p);
  o.put_all(marks_);
  std::vector<double> det;
  for (const auto& d : detections_) det.insert(det.end(), {d.x(), d.y(), d.z()});
  o.put_all(det);
  o.put_all(detection_likelihood_);
  o.put(resets_), o.put(unsupported_);
  const auto& s = summary_;
  o.put(s.version), o.put(s.view_id), o.put(static_cast<std::uint8_t>(s.detected)), o.put(s.detections);
  o.put(static_cast<std::uint8_t>(s.has_position)), o.put(s.best.x()), o.put(s.best.y()), o.put(s.best.z());
  o.put(s.confidence), o.put(s.max_voxel_p), o.put(s.detection_prior), o.put(s.likelihood), o.put(s.inliers);
  if (!f.flush()) throw std::runtime_error("cannot write '" + path + "'");
}

void TargetBelief::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  const auto size = static_cast<std::uint64_t>(f.tellg());
  f.seekg(0);
  In in{f, path, size};
  char magic[sizeof kBeliefMagic];
  in.need(sizeof magic, "the header");
  f.read(magic, sizeof magic);
  if (std::memcmp(magic, kBeliefMagic, sizeof magic) != 0) throw std::runtime_error("'" + path + "' is not a target belief file");
  const int nx = in.get<int>("the grid"), ny = in.get<int>("the grid"), nz = in.get<int>("the grid");
  const double res = in.get<double>("the grid");
  const Eigen::Vector3d origin(in.get<double>("the grid"), in.get<double>("the grid"), in.get<double>("the grid"));
  if (nx != grid_.nx || ny != grid_.ny || nz != grid_.nz || std::abs(res - grid_.resolution) > 1e-12 ||
      (origin - grid_.origin).norm() > 1e-9)
    throw std::runtime_error("'" + path + "' holds a " + std::to_string(nx) + " x " + std::to_string(ny) + " x " +
                             std::to_string(nz) + " grid of " + std::to_string(res) + " m, this belief's is " +
                             std::to_string(grid_.nx) + " x " + std::to_string(grid_.ny) + " x " +
                             std::to_string(grid_.nz) + " of " + std::to_string(grid_.resolution) + " m");
  auto p = in.get_all<double>("p");
  auto marks = in.get_all<std::uint8_t>("the voxels' marks");
  if (p.size() != grid_.p.size() || (!marks.empty() && marks.size() != grid_.p.size()))
    throw std::runtime_error("'" + path + "' holds " + std::to_string(p.size()) + " voxels, the grid has " +
                             std::to_string(grid_.p.size()));
  for (double v : p)
    if (!std::isfinite(v) || v < 0 || v > 1) throw std::runtime_error("'" + path + "' holds a p outside [0, 1]");
  const auto det = in.get_all<double>("the detections");
  auto lik = in.get_all<double>("the detections' likelihoods");
  if (det.size() % 3 != 0 || det.size() / 3 != lik.size())
    throw std::runtime_error("'" + path + "': the detections and their likelihoods do not match");
  BeliefSummary s;
  const auto resets = in.get<std::uint64_t>("the counts"), unsupported = in.get<std::uint64_t>("the counts");
  s.version = in.get<std::uint64_t>("the summary");
  s.view_id = in.get<std::uint64_t>("the summary");
  s.detected = in.get<std::uint8_t>("the summary") != 0;
  s.detections = in.get<std::uint32_t>("the summary");
  s.has_position = in.get<std::uint8_t>("the summary") != 0;
  s.best = {in.get<double>("the summary"), in.get<double>("the summary"), in.get<double>("the summary")};
  s.confidence = in.get<double>("the summary");
  s.max_voxel_p = in.get<double>("the summary");
  s.detection_prior = in.get<double>("the summary");
  s.likelihood = in.get<double>("the summary");
  s.inliers = in.get<std::uint32_t>("the summary");
  if (!f) throw std::runtime_error("cannot read '" + path + "'");
  grid_.p = std::move(p);
  marks_ = std::move(marks);
  detections_.clear();
  for (std::size_t i = 0; i < det.size(); i += 3) detections_.emplace_back(det[i], det[i + 1], det[i + 2]);
  detection_likelihood_ = std::move(lik);
  resets_ = resets;
  unsupported_ = unsupported;
  summary_ = s;
  summary_.places = places();  // derived from p
}

}  // namespace vsearch::probability
