// The target presence probability grid and its Bayesian updates (contracts in
// target_probability.hpp).
#include "vsearch/probability/target_probability.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vsearch::probability {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void bad(const std::string& what, double value) {
  std::ostringstream s;
  s << what << ", got " << value;
  throw std::invalid_argument(s.str());
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void check_geometry(const Eigen::Vector3d& origin, double resolution, int nx, int ny, int nz, const char* fn) {
  const std::string f(fn);
  if (!finite(origin)) throw std::invalid_argument(f + ": origin must be finite");
  if (!std::isfinite(resolution) || resolution <= 0.0) bad(f + ": resolution must be finite and > 0", resolution);
  if (nx < 1) bad(f + ": nx must be >= 1", nx);
  if (ny < 1) bad(f + ": ny must be >= 1", ny);
  if (nz < 1) bad(f + ": nz must be >= 1", nz);
}

void check_grid(const ProbabilityGrid& g, const char* fn) {
  check_geometry(g.origin, g.resolution, g.nx, g.ny, g.nz, fn);
  if (g.p.size() != g.size())
    bad(std::string(fn) + ": p.size() must be nx * ny * nz = " + std::to_string(g.size()),
        static_cast<double>(g.p.size()));
  for (double v : g.p)
    if (!std::isfinite(v) || v < 0.0) bad(std::string(fn) + ": every p must be finite and >= 0", v);
}

void check_model(const DetectorModel& m) {
  if (!std::isfinite(m.rmin) || m.rmin <= 0.0) bad("DetectorModel: rmin must be finite and > 0", m.rmin);
  if (!std::isfinite(m.rmax) || m.rmax <= m.rmin) bad("DetectorModel: rmax must be finite and > rmin", m.rmax);
  if (!std::isfinite(m.rho_range) || m.rho_range < 0) bad("DetectorModel: rho_range must be finite and >= 0", m.rho_range);
  if (!std::isfinite(m.hfov) || m.hfov <= 0.0 || m.hfov >= kPi) bad("DetectorModel: hfov must be in (0, pi)", m.hfov);
  if (!std::isfinite(m.vfov) || m.vfov <= 0.0 || m.vfov >= kPi) bad("DetectorModel: vfov must be in (0, pi)", m.vfov);
  if (!(m.p_max >= 0.0 && m.p_max <= 1.0)) bad("DetectorModel: p_max must be in [0, 1]", m.p_max);
  if (!std::isfinite(m.z_head)) bad("DetectorModel: z_head must be finite", m.z_head);
  if (!(m.elevation_full >= 0.0 && m.elevation_full <= kPi / 2 + 1e-12))
    bad("DetectorModel: elevation_full must be in [0, pi/2]", m.elevation_full);
  if (!(m.elevation_zero >= m.elevation_full && m.elevation_zero <= kPi / 2 + 1e-12))
    bad("DetectorModel: elevation_zero must be in [elevation_full, pi/2]", m.elevation_zero);
}

void check_config(const core::SensorConfiguration& c) {
  if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.pan) || !std::isfinite(c.tilt))
    throw std::invalid_argument("sensor configuration (x, y, pan, tilt) must be finite");
}

// The camera, precomputed once per view: world-from-optical rotation and position.
struct Camera {
  Eigen::Matrix3d r_t;  // optical-from-world rotation
  Eigen::Vector3d t;
  double tan_h, tan_v;
};

Camera make_camera(const DetectorModel& m, const core::SensorConfiguration& c) {
  const Eigen::Isometry3d pose = core::sensor_pose(c, m.z_head);
  return {pose.linear().transpose(), pose.translation(), std::tan(m.hfov / 2.0), std::tan(m.vfov / 2.0)};
}

double detect(const DetectorModel& m, const Camera& cam, const Eigen::Vector3d& v) {
  const Eigen::Vector3d q = cam.r_t * (v - cam.t);
  const double d2 = q.squaredNorm();
  const double d = std::sqrt(d2);
  if (!(d >= m.rmin && d <= m.rmax)) return 0.0;
  if (!(q.z() > 0.0) || std::abs(q.x()) > q.z() * cam.tan_h || std::abs(q.y()) > q.z() * cam.tan_v) return 0.0;
  const double r0 = m.rho_range > 0 ? m.rho_range : m.rmin;
  const double rho = (r0 * r0 * q.z()) / (d2 * d);  // (r0 / d)^2 cos(theta)
  double eta = 1.0;
  if (m.elevation_full < kPi / 2 - 1e-12) {
    const Eigen::Vector3d w = cam.t - v;
    const double phi = std::atan2(std::abs(w.z()), std::hypot(w.x(), w.y()));
    if (phi >= m.elevation_zero) return 0.0;
    if (phi > m.elevation_full) eta = (m.elevation_zero - phi) / (m.elevation_zero - m.elevation_full);
  }
  return m.p_max * (rho < 1.0 ? rho : 1.0) * eta;
}

}  // namespace

std::size_t ProbabilityGrid::size() const {
  if (nx <= 0 || ny <= 0 || nz <= 0) return 0;
  return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
}

Eigen::Vector3d ProbabilityGrid::centre(std::size_t i) const {
  if (i >= size()) throw std::out_of_range("ProbabilityGrid::centre: voxel index out of range");
  const auto sx = static_cast<std::size_t>(nx), sy = static_cast<std::size_t>(ny);
  const std::size_t ix = i % sx, iy = (i / sx) % sy, iz = i / (sx * sy);
  return origin + resolution * Eigen::Vector3d(static_cast<double>(ix) + 0.5, static_cast<double>(iy) + 0.5,
                                               static_cast<double>(iz) + 0.5);
}

std::optional<std::size_t> ProbabilityGrid::voxel_at(const Eigen::Vector3d& x) const {
  const Eigen::Vector3d f = ((x - origin) / resolution).array().floor();
  if (!f.allFinite() || f.x() < 0 || f.y() < 0 || f.z() < 0 || f.x() >= nx || f.y() >= ny || f.z() >= nz) return std::nullopt;
  return index(static_cast<int>(f.x()), static_cast<int>(f.y()), static_cast<int>(f.z()));
}

void ProbabilityGrid::validate(const std::string& who) const { check_grid(*this, who.c_str()); }

double ProbabilityGrid::sum() const {
  double s = 0.0;
  for (double v : p) s += v;
  return s;
}

ProbabilityGrid uniform(Eigen::Vector3d origin, double resolution, int nx, int ny, int nz,
                        const std::function<bool(std::size_t)>& can_hold) {
  check_geometry(origin, resolution, nx, ny, nz, "uniform");
  ProbabilityGrid g;
  g.origin = origin;
  g.resolution = resolution;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.p.assign(g.size(), 0.0);
  std::size_t count = 0;
  for (std::size_t i = 0; i < g.p.size(); ++i)
    if (can_hold(i)) {
      g.p[i] = 1.0;
      ++count;
    }
  if (count == 0) throw std::invalid_argument("uniform: no voxel can hold the target");
  const double each = 1.0 / static_cast<double>(count);
  for (double& v : g.p)
    if (v != 0.0) v = each;
  return g;
}

double detection_probability(const DetectorModel& m, const core::SensorConfiguration& c,
                             const Eigen::Vector3d& voxel_centre) {
  check_model(m);
  check_config(c);
  if (!finite(voxel_centre)) throw std::invalid_argument("detection_probability: voxel_centre must be finite");
  return detect(m, make_camera(m, c), voxel_centre);
}

double update_miss_with(ProbabilityGrid& g, const std::vector<double>& b) {
  check_grid(g, "update_miss_with");
  if (b.size() != g.p.size())
    bad("update_miss_with: b.size() must be the grid's size " + std::to_string(g.p.size()),
        static_cast<double>(b.size()));
  double detect_sum = 0.0, keep_sum = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!(b[i] >= 0.0 && b[i] <= 1.0)) bad("update_miss_with: b[" + std::to_string(i) + "] must be in [0, 1]", b[i]);
    detect_sum += g.p[i] * b[i];
    keep_sum += g.p[i] * (1.0 - b[i]);
  }
  if (!(detect_sum < 1.0 - 1e-12) || !(keep_sum > 0.0)) {
    std::ostringstream s;
    s << "update_miss: the view was certain to detect the target (P = " << detect_sum
      << "), a miss is impossible";
    throw std::domain_error(s.str());
  }
  for (std::size_t i = 0; i < b.size(); ++i) g.p[i] = g.p[i] * (1.0 - b[i]) / keep_sum;
  return detect_sum;
}

double update_miss(ProbabilityGrid& g, const DetectorModel& m, const core::SensorConfiguration& c,
                   const std::function<bool(std::size_t)>& visible) {
  check_grid(g, "update_miss");
  check_model(m);
  check_config(c);
  const Camera cam = make_camera(m, c);
  std::vector<double> b(g.p.size(), 0.0);
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!(g.p[i] > 0.0)) continue;
    const double bi = detect(m, cam, g.centre(i));
    if (bi > 0.0 && visible(i)) b[i] = bi;
  }
  return update_miss_with(g, b);
}

void update_detection(ProbabilityGrid& g, const Eigen::Vector3d& x, double likelihood, double sigma) {
  check_grid(g, "update_detection");
  if (!finite(x)) throw std::invalid_argument("update_detection: detected position x must be finite");
  if (!(likelihood >= 0.0 && likelihood <= 1.0)) bad("update_detection: likelihood must be in [0, 1]", likelihood);
  if (!std::isfinite(sigma) || sigma <= 0.0) bad("update_detection: sigma must be finite and > 0", sigma);
  const double inv_two_s2 = 1.0 / (2.0 * sigma * sigma);
  std::vector<double> next(g.p.size(), 0.0);
  double n = 0.0;
  for (std::size_t i = 0; i < next.size(); ++i) {
    if (!(g.p[i] > 0.0)) continue;
    const double k = std::exp(-(g.centre(i) - x).squaredNorm() * inv_two_s2);
    next[i] = g.p[i] * (1.0 - likelihood + likelihood * k);
    n += next[i];
  }
  if (!(n > 0.0))
    throw std::domain_error("update_detection: the posterior is 0 everywhere (no voxel with p > 0 near x)");
  for (double& v : next) v /= n;
  g.p.swap(next);
}

std::vector<MassPlace> mass_places(const ProbabilityGrid& g, double radius, std::size_t k, double spacing,
                                   double min_share, const ProbabilityGrid* holding_grid) {
  std::vector<MassPlace> out;
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  if (nx <= 0 || ny <= 0 || nz <= 0 || k == 0) return out;
  const double res = g.resolution;
  // Per column: the mass and its first moments (x, y, z).
  const std::size_t cols = static_cast<std::size_t>(nx) * ny;
  std::vector<double> mass(cols, 0.0), mz(cols, 0.0);
  for (int iz = 0; iz < nz; ++iz) {
    const double z = g.origin.z() + (iz + 0.5) * res;
    for (std::size_t c = 0; c < cols; ++c) {
      const double v = g.p[c + cols * static_cast<std::size_t>(iz)];
      mass[c] += v;
      mz[c] += v * z;
    }
  }
  const int w = std::max(0, static_cast<int>(std::lround(radius / res)));
  double total = 0;
  for (std::size_t c = 0; c < cols; ++c) total += mass[c];
  std::size_t holding = 0;
  if (holding_grid && holding_grid->p.size() == g.p.size()) {
    std::vector<std::uint8_t> held(cols, 0);
    for (std::size_t i = 0; i < g.p.size(); ++i) held[i % cols] |= holding_grid->p[i] > 0;
    for (std::uint8_t h : held) holding += h;
  } else {
    for (std::size_t c = 0; c < cols; ++c) holding += mass[c] > 0;
  }
  const double window_cols = static_cast<double>((2 * w + 1) * (2 * w + 1));
  const int gap = std::max(1, static_cast<int>(std::ceil(spacing / res)));
  // The window sums from a summed-area table (stride nx + 1), built again after each place: the
  // columns within spacing of a place leave the sums (their mass set to 0).
  const std::size_t st = static_cast<std::size_t>(nx) + 1;
  std::vector<double> sat(st * (static_cast<std::size_t>(ny) + 1));
  double first = 0;
  while (out.size() < k) {
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix)
        sat[(iy + 1) * st + ix + 1] = mass[static_cast<std::size_t>(iy) * nx + ix] + sat[iy * st + ix + 1] +
                                      sat[(iy + 1) * st + ix] - sat[iy * st + ix];
    double best = 0;
    int bx = -1, by = -1;
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        const std::size_t x0 = std::max(0, ix - w), x1 = std::min(nx, ix + w + 1);
        const std::size_t y0 = std::max(0, iy - w), y1 = std::min(ny, iy + w + 1);
        const double m = sat[y1 * st + x1] - sat[y0 * st + x1] - sat[y1 * st + x0] + sat[y0 * st + x0];
        if (m > best) {
          best = m;
          bx = ix;
          by = iy;
        }
      }
    if (bx < 0 || !(best > 0) || (!out.empty() && best < min_share * first)) break;
    if (out.empty()) first = best;
    double sx = 0, sy = 0, sz = 0, sm = 0;
    for (int iy = std::max(0, by - w); iy <= std::min(ny - 1, by + w); ++iy)
      for (int ix = std::max(0, bx - w); ix <= std::min(nx - 1, bx + w); ++ix) {
        const std::size_t c = static_cast<std::size_t>(iy) * nx + ix;
        sx += mass[c] * (g.origin.x() + (ix + 0.5) * res);
        sy += mass[c] * (g.origin.y() + (iy + 0.5) * res);
        sz += mz[c];
        sm += mass[c];
      }
    MassPlace pl;
    pl.position = Eigen::Vector3d(sx / sm, sy / sm, sz / sm);
    pl.mass = best;
    pl.concentration = best / (total * std::min(1.0, window_cols / static_cast<double>(holding)));
    out.push_back(pl);
    for (int iy = std::max(0, by - gap); iy <= std::min(ny - 1, by + gap); ++iy)
      for (int ix = std::max(0, bx - gap); ix <= std::min(nx - 1, bx + gap); ++ix)
        if (std::hypot(ix - bx, iy - by) <= gap) {
          const std::size_t c = static_cast<std::size_t>(iy) * nx + ix;
          mass[c] = mz[c] = 0.0;
        }
  }
  return out;
}

}  // namespace vsearch::probability
