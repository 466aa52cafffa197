// The simulated left camera image (image_camera.hpp): one ray per pixel against the scene, culled
// per image tile as the depth camera does, shaded from the hit's normal (light at the camera),
// textured with procedural clutter (rectangles from a hash of solid, face and cell at three
// scales, box-filtered over the pixel's footprint on the surface) or, on the target's vertical
// faces, with the object's texture (mip pyramid, anisotropic trilinear lookups along the
// footprint's major axis); then grey and depth noise from a per-view generator, in pixel order.
#include "vsearch/sim/image_camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace vsearch::sim {
namespace {

constexpr int kTile = 16;
constexpr std::uint64_t kViewMix = 0x9E3779B97F4A7C15ULL;  // as the depth camera: distinct views, seeds
constexpr double kVoidGrey = 40.0;                         // nothing within max_range
constexpr double kAmbient = 0.3, kDiffuse = 0.7;
constexpr int kMaxAniso = 8;  // texture samples along the footprint

// Procedural clutter: cell sizes on the surface (metres), the grey amplitude of their rectangles,
// the share of cells that hold one.
constexpr std::array<double, 3> kCell = {0.30, 0.10, 0.03};
constexpr std::array<double, 3> kInvCell = {1.0 / 0.30, 1.0 / 0.10, 1.0 / 0.03};
constexpr std::array<double, 3> kAmp = {55.0, 45.0, 35.0};
constexpr double kFill = 0.7;

void check(const ImageCameraParams& p) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("ImageCameraParams: " + what); };
  if (p.width <= 0 || p.height <= 0) bad("width and height must be positive");
  if (static_cast<long long>(p.width) * p.height > (1LL << 28)) bad("image too large");
  if (!(p.h_fov_deg > 0.0 && p.h_fov_deg < 180.0)) bad("h_fov_deg must be in (0, 180)");
  if (!(p.v_fov_deg == 0.0 || (p.v_fov_deg > 0.0 && p.v_fov_deg < 180.0)))
    bad("v_fov_deg must be 0 or in (0, 180)");
  if (!(p.min_range >= 0.0) || !(p.max_range > p.min_range) || !std::isfinite(p.max_range)) {
    bad("need 0 <= min_range < max_range < inf");
  }
  if (!(p.noise_grey >= 0.0) || !std::isfinite(p.noise_grey)) bad("noise_grey must be finite and >= 0");
  if (!(p.depth_noise_k >= 0.0) || !std::isfinite(p.depth_noise_k))
    bad("depth_noise_k must be finite and >= 0");
}

std::uint64_t mix(std::uint64_t x) {  // splitmix64's finaliser
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t hash_cell(std::uint32_t solid, int face, int scale, std::int64_t i, std::int64_t j) {
  std::uint64_t h = mix(0x5EEDC1A77E500000ULL ^ solid);
  h = mix(h ^ (static_cast<std::uint64_t>(face + 8) << 8 | static_cast<std::uint64_t>(scale)));
  h = mix(h ^ static_cast<std::uint64_t>(i));
  return mix(h ^ static_cast<std::uint64_t>(j) * 0xD6E8FEB86659FD93ULL);
}

// The k-th of six uniform [0, 1] numbers packed in h (10 bits each).
double unit(std::uint64_t h, int k) { return static_cast<double>((h >> (10 * k)) & 1023u) * (1.0 / 1023.0); }

// Share of the pixel footprint [x - w/2, x + w/2] inside [x0, x1], inv_w = 1 / w.
double cover(double x, double x0, double x1, double inv_w) {
  return std::clamp((x - x0) * inv_w + 0.5, 0.0, 1.0) - std::clamp((x - x1) * inv_w + 0.5, 0.0, 1.0);
}

// The clutter's albedo at surface coordinates (a, b) (metres) of (solid, face), footprint wa, wb.
double clutter(std::uint32_t solid, int face, double a, double b, double wa, double wb) {
  const std::uint64_t hb = hash_cell(solid, face, 7, 0, 0);
  double v = 85.0 + 90.0 * unit(hb, 0);
  const double inv_wa = 1.0 / std::max(wa, 1e-9), inv_wb = 1.0 / std::max(wb, 1e-9);
  for (int s = 0; s < static_cast<int>(kCell.size()); ++s) {
    const double c = kCell[static_cast<std::size_t>(s)];
    const double fi = std::floor(a * kInvCell[static_cast<std::size_t>(s)]);
    const double fj = std::floor(b * kInvCell[static_cast<std::size_t>(s)]);
    const std::uint64_t h =
        hash_cell(solid, face, s, static_cast<std::int64_t>(fi), static_cast<std::int64_t>(fj));
    if (unit(h, 0) >= kFill) continue;
    // A rectangle inside the cell, its corner in the cell's first 45 %, 20..55 % of it wide.
    const double x0 = c * (fi + 0.05 + 0.40 * unit(h, 1)), y0 = c * (fj + 0.05 + 0.40 * unit(h, 2));
    const double x1 = x0 + c * (0.20 + 0.35 * unit(h, 3)), y1 = y0 + c * (0.20 + 0.35 * unit(h, 4));
    const double g = 2.0 * unit(h, 5) - 1.0;
    v += kAmp[static_cast<std::size_t>(s)] * g * cover(a, x0, x1, inv_wa) * cover(b, y0, y1, inv_wb);
  }
  return std::clamp(v, 8.0, 247.0);
}

// The target texture's mip pyramid (level 0: the texture), float texels.
class Mip {
 public:
  explicit Mip(const GreyTexture& t) {
    levels_.push_back({t.width, t.height, std::vector<float>(t.grey.begin(), t.grey.end())});
    while (levels_.back().w > 1 || levels_.back().h > 1) {
      const Level& src = levels_.back();
      Level dst{std::max(1, src.w / 2), std::max(1, src.h / 2), {}};
      dst.px.resize(static_cast<std::size_t>(dst.w) * dst.h);
      const double sx = static_cast<double>(src.w) / dst.w, sy = static_cast<double>(src.h) / dst.h;
      // Four bilinear taps a quarter of the new texel from its centre: the 2 x 2 box for even sizes.
      for (int y = 0; y < dst.h; ++y) {
        for (int x = 0; x < dst.w; ++x) {
          const double cx = (x + 0.5) * sx - 0.5, cy = (y + 0.5) * sy - 0.5;
          const double ox = 0.25 * sx, oy = 0.25 * sy;
          dst.px[static_cast<std::size_t>(y) * dst.w + x] =
              static_cast<float>(0.25 * (bilinear(src, cx - ox, cy - oy) + bilinear(src, cx + ox, cy - oy) +
                                         bilinear(src, cx - ox, cy + oy) + bilinear(src, cx + ox, cy + oy)));
        }
      }
      levels_.push_back(std::move(dst));
    }
  }

  // At level-0 texel coordinates (x, y) (texel centres at integers), level of detail lod.
  double trilinear(double x, double y, double lod) const {
    lod = std::clamp(lod, 0.0, static_cast<double>(levels_.size() - 1));
    const int l = static_cast<int>(lod);
    const double f = lod - l;
    const double a = at_level(l, x, y);
    if (f <= 0.0 || l + 1 >= static_cast<int>(levels_.size())) return a;
    return (1.0 - f) * a + f * at_level(l + 1, x, y);
  }

  // Averaged over the pixel footprint whose level-0 texel derivatives per pixel step are
  // (dxu, dyu) and (dxv, dyv): samples along the footprint ellipse's major axis at the lod of
  // the remaining width.
  double filtered(double x, double y, double dxu, double dyu, double dxv, double dyv) const {
    const double a = dxu * dxu + dxv * dxv, b = dxu * dyu + dxv * dyv, c = dyu * dyu + dyv * dyv;
    const double mean = 0.5 * (a + c), dev = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
    const double l1 = mean + dev, l2 = std::max(0.0, mean - dev);
    const double major = std::sqrt(l1), minor = std::sqrt(l2);
    Eigen::Vector2d axis(b, l1 - a);
    const Eigen::Vector2d other(l1 - c, b);
    if (other.squaredNorm() > axis.squaredNorm()) axis = other;
    const double an = axis.norm();
    axis = an > 1e-12 ? Eigen::Vector2d(axis / an) : Eigen::Vector2d(1.0, 0.0);
    const int n = std::clamp(static_cast<int>(std::ceil(major / std::max(minor, 1e-9))), 1, kMaxAniso);
    const double width = std::max(major / n, minor);
    const double lod = width > 1.0 ? std::log2(width) : 0.0;
    if (n == 1) return trilinear(x, y, lod);
    double sum = 0.0;
    for (int k = 0; k < n; ++k) {
      const double o = ((k + 0.5) / n - 0.5) * major;
      sum += trilinear(x + o * axis.x(), y + o * axis.y(), lod);
    }
    return sum / n;
  }

 private:
  struct Level {
    int w, h;
    std::vector<float> px;
  };

  static double bilinear(const Level& lv, double x, double y) {
    x = std::clamp(x, 0.0, lv.w - 1.0);
    y = std::clamp(y, 0.0, lv.h - 1.0);
    const int x0 = std::min(static_cast<int>(x), lv.w - 1), y0 = std::min(static_cast<int>(y), lv.h - 1);
    const int x1 = std::min(x0 + 1, lv.w - 1), y1 = std::min(y0 + 1, lv.h - 1);
    const double fx = x - x0, fy = y - y0;
    const float* r0 = &lv.px[static_cast<std::size_t>(y0) * lv.w];
    const float* r1 = &lv.px[static_cast<std::size_t>(y1) * lv.w];
    return (1.0 - fy) * ((1.0 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1.0 - fx) * r1[x0] + fx * r1[x1]);
  }

  double at_level(int l, double x, double y) const {
    const Level& lv = levels_[static_cast<std::size_t>(l)];
    const Level& l0 = levels_.front();
    return bilinear(lv, (x + 0.5) * lv.w / l0.w - 0.5, (y + 0.5) * lv.h / l0.h - 0.5);
  }

  std::vector<Level> levels_;
};

// A world direction in the frame of a solid turned by yaw about z (its local axes).
struct Frame {
  Eigen::Vector3d ex, ey, ez;
  explicit Frame(double yaw)
      : ex(std::cos(yaw), std::sin(yaw), 0.0),
        ey(-std::sin(yaw), std::cos(yaw), 0.0),
        ez(Eigen::Vector3d::UnitZ()) {}
};

}  // namespace

ImageFrame render_image(const Scene& scene, const Eigen::Isometry3d& sensor_pose,
                        const ImageCameraParams& params, std::optional<std::uint32_t> target_solid,
                        const GreyTexture* target_texture, std::uint64_t view_id) {
  check(params);
  if (target_texture) {
    const GreyTexture& t = *target_texture;
    if (t.width <= 0 || t.height <= 0 || t.grey.size() != static_cast<std::size_t>(t.width) * t.height) {
      throw std::invalid_argument("render_image: the target texture's size does not match its data");
    }
  }
  if (target_solid) {
    if (*target_solid >= scene.solids().size())
      throw std::invalid_argument("render_image: target_solid out of range");
    if (scene.solids()[*target_solid].kind != Solid::Kind::kBox) {
      throw std::invalid_argument("render_image: the target must be a box solid");
    }
    if (!target_texture) throw std::invalid_argument("render_image: a target needs a texture");
  }

  DepthCameraParams dp;
  dp.width = params.width;
  dp.height = params.height;
  dp.h_fov_deg = params.h_fov_deg;
  dp.v_fov_deg = params.v_fov_deg;
  ImageFrame f;
  f.sensor_pose = sensor_pose;
  f.camera = pinhole(dp);
  const Pinhole& cam = f.camera;
  const int w = cam.width, h = cam.height;
  const std::size_t npx = static_cast<std::size_t>(w) * h;
  f.grey.assign(npx, 0);
  f.depth.assign(npx, 0.0f);

  const std::optional<Mip> mip =
      target_solid ? std::optional<Mip>(std::in_place, *target_texture) : std::nullopt;
  const Eigen::Matrix3d rot = sensor_pose.linear();
  const Eigen::Vector3d origin = sensor_pose.translation();
  const Eigen::Vector3d du = rot.col(0) / cam.fx, dv = rot.col(1) / cam.fy;  // optical ray per pixel step
  const std::vector<Solid>& solids = scene.solids();
  auto optical = [&](double u, double v) {
    return Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  };

  // Per solid: its frame (box yaw; cylinders and voxels use the world's axes).
  std::vector<Frame> frames;
  frames.reserve(solids.size() + 1);
  for (const Solid& sd : solids) frames.emplace_back(sd.kind == Solid::Kind::kBox ? sd.yaw : 0.0);
  const Frame world_frame(0.0);

  // Strips of kTile rows: pass 1 renders the strip's tiles (the noiseless shaded grey and the
  // distance along each pixel's unit ray, NaN: none), pass 2 adds the noise in pixel order, so
  // that the generator's draws follow the image's pixel order.
  std::mt19937_64 rng(params.seed ^ (view_id * kViewMix));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const std::size_t strip = static_cast<std::size_t>(kTile) * w;
  std::vector<float> shade(strip);
  std::vector<float> dist(strip);
  constexpr float kNone = std::numeric_limits<float>::quiet_NaN();
  std::vector<std::uint32_t> candidates;
  for (int v0 = 0; v0 < h; v0 += kTile) {
    const int v1 = std::min(h, v0 + kTile) - 1;
    std::fill(shade.begin(), shade.end(), static_cast<float>(kVoidGrey));
    std::fill(dist.begin(), dist.end(), kNone);
    for (int u0 = 0; u0 < w; u0 += kTile) {
      const int u1 = std::min(w, u0 + kTile) - 1;
      candidates.clear();
      tile_solids(scene, sensor_pose, cam, u0, v0, u1, v1, params.max_range, candidates);
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          const Eigen::Vector3d ray = rot * optical(u, v);  // not unit: one pixel step is du, dv
          const Eigen::Vector3d d = ray.normalized();
          const std::optional<RayHit> hit = scene.raycast_hit(origin, d, params.max_range, candidates);
          if (!hit) continue;
          const std::size_t i = static_cast<std::size_t>(v - v0) * w + u;
          dist[i] = static_cast<float>(hit->distance);
          const Eigen::Vector3d& n = hit->normal;
          const double cosang = std::abs(n.dot(d));

          // The pixel's footprint on the hit's tangent plane: P = o + k ray / (n . ray), k = n . (P - o).
          const double nr = n.dot(ray);
          const double k = hit->distance * n.dot(d);
          Eigen::Vector3d dpu = Eigen::Vector3d::Zero(), dpv = Eigen::Vector3d::Zero();
          if (std::abs(nr) > 1e-9) {
            dpu = k * (du * nr - ray * n.dot(du)) / (nr * nr);
            dpv = k * (dv * nr - ray * n.dot(dv)) / (nr * nr);
          }

          // Surface coordinates (a, b) and their world axes (A, B) on the face hit.
          const Eigen::Vector3d& l = hit->local;
          const bool voxel = hit->solid == RayHit::kNoSolid;
          const Solid* s = voxel ? nullptr : &solids[hit->solid];
          const Frame& fr = voxel ? world_frame : frames[hit->solid];
          double a, b;
          Eigen::Vector3d A, B;
          if (s && s->kind == Solid::Kind::kCylinder && hit->face == RayHit::kSide) {
            a = s->half_size.x() * std::atan2(l.y(), l.x());
            A = Eigen::Vector3d(-n.y(), n.x(), 0.0);
            b = l.z();
            B = fr.ez;
          } else {
            const int ax = std::clamp(hit->face, 0, 5) / 2;
            a = ax == 0 ? l.y() : l.x();
            A = ax == 0 ? fr.ey : fr.ex;
            b = ax == 2 ? l.y() : l.z();
            B = ax == 2 ? fr.ey : fr.ez;
          }

          double albedo;
          if (target_solid && hit->solid == *target_solid && hit->face >= 0 && hit->face < RayHit::kPosZ) {
            // Upright and unmirrored from outside: right = up x outward normal, in the box frame
            // (outward +x: right is +y; -x: -y; +y: -x; -y: +x).
            const int ax = hit->face / 2;
            const double sign = hit->face % 2 == 0 ? 1.0 : -1.0;
            const Eigen::Vector3d right_local =
                ax == 0 ? Eigen::Vector3d(0, sign, 0) : Eigen::Vector3d(-sign, 0, 0);
            const Eigen::Vector3d right = right_local.x() * fr.ex + right_local.y() * fr.ey;
            const double hr = ax == 0 ? s->half_size.y() : s->half_size.x(), hz = s->half_size.z();
            const double tw = target_texture->width, th = target_texture->height;
            const double sx = tw / (2.0 * hr), sy = th / (2.0 * hz);  // texels per metre
            const double x = (l.dot(right_local) + hr) * sx - 0.5, y = (hz - l.z()) * sy - 0.5;
            albedo =
                mip->filtered(x, y, dpu.dot(right) * sx, -dpu.z() * sy, dpv.dot(right) * sx, -dpv.z() * sy);
          } else {
            const double au = dpu.dot(A), av = dpv.dot(A), bu = dpu.dot(B), bv = dpv.dot(B);
            albedo = clutter(hit->solid, hit->face, a, b, std::sqrt(au * au + av * av),
                             std::sqrt(bu * bu + bv * bv));
          }
          shade[i] = static_cast<float>(albedo * (kAmbient + kDiffuse * cosang));
        }
      }
    }

    // Pass 2, in pixel order: grey noise for every pixel, depth noise for the pixels with depth.
    for (int v = v0; v <= v1; ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v - v0) * w + u;
        const std::size_t out = static_cast<std::size_t>(v) * w + u;
        double g = shade[i];
        if (params.noise_grey > 0.0) g += params.noise_grey * gauss(rng);
        f.grey[out] = static_cast<std::uint8_t>(std::clamp(g, 0.0, 255.0) + 0.5);
        const double t = dist[i];
        if (std::isnan(t) || t < params.min_range || t > params.max_range) continue;
        const double depth = t / optical(u, v).norm();
        double noisy = depth;
        if (params.depth_noise_k > 0.0) noisy += params.depth_noise_k * depth * depth * gauss(rng);
        if (noisy > 0.0) f.depth[out] = static_cast<float>(noisy);
      }
    }
  }
  return f;
}

}  // namespace vsearch::sim
