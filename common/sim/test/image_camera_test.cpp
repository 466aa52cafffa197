// The simulated camera image: the target's texture upright and unmirrored on each vertical face,
// shading, depth, the void, texture filtering, clutter, determinism, culling, validation, timing.
#include "vsearch/sim/image_camera.hpp"

#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/target.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

namespace vsearch::sim {
namespace {

using nlohmann::json;

json open_scene(const json& objects = json::array()) {
  return json{{"room", {{"size", {100, 100, 100}}, {"origin", {-50, -50, -50}}}},
              {"robot_start", {{"x", -40.0}, {"y", -40.0}}},
              {"objects", objects}};
}

GreyTexture texture(int w, int h, const std::function<int(int, int)>& value) {
  GreyTexture t{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h)};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      t.grey[static_cast<std::size_t>(y) * w + x] = static_cast<std::uint8_t>(value(x, y));
  }
  return t;
}

// Quadrants: top-left 40, top-right 160, bottom-left 100, bottom-right 220.
GreyTexture quadrants() {
  return texture(64, 44, [](int x, int y) { return 40 + (x >= 32 ? 120 : 0) + (y >= 22 ? 60 : 0); });
}

ImageCameraParams exact(int w = 161, int h = 121) {
  ImageCameraParams p;
  p.width = w;
  p.height = h;
  p.noise_grey = 0.0;
  p.depth_noise_k = 0.0;
  return p;
}

// A scene holding only the target: a box at the origin with these half sizes and yaw.
struct TargetScene {
  Scene scene;
  std::uint32_t target;
  TargetPlacement placement;
};
TargetScene target_scene(const Eigen::Vector3d& half, double yaw) {
  TargetScene s{Scene::from_json(open_scene()), 0, {}};
  s.placement.center = Eigen::Vector3d::Zero();
  s.placement.half_size = half;
  s.placement.yaw = yaw;
  s.placement.support = "none";
  s.target = add_target(s.scene, s.placement);
  return s;
}

// Outward unit normal of vertical face k (0: +x, 1: -x, 2: +y, 3: -y) of a box turned by yaw,
// and the face's half width.
Eigen::Vector3d face_normal(int k, double yaw) {
  const Eigen::Vector3d ex(std::cos(yaw), std::sin(yaw), 0), ey(-std::sin(yaw), std::cos(yaw), 0);
  const Eigen::Vector3d n[4] = {ex, -ex, ey, -ey};
  return n[k];
}

// A camera `dist` out of face k's centre, looking at it square on.
Eigen::Isometry3d facing(const TargetPlacement& t, int k, double dist) {
  const Eigen::Vector3d n = face_normal(k, t.yaw);
  const double out = k < 2 ? t.half_size.x() : t.half_size.y();
  const Eigen::Vector3d c = t.center + (out + dist) * n;
  return core::sensor_pose({c.x(), c.y(), std::atan2(-n.y(), -n.x()), 0.0}, c.z());
}

int at(const ImageFrame& f, int u, int v) { return f.grey[static_cast<std::size_t>(v) * f.camera.width + u]; }

TEST(ImageCamera, TargetFaceCentreShowsTheTexture) {
  const TargetScene s = target_scene({0.1, 0.1, 0.069}, 0.3);
  // Uniform 100 with a 200 block in the middle.
  const GreyTexture tex =
      texture(64, 44, [](int x, int y) { return x >= 24 && x < 40 && y >= 16 && y < 28 ? 200 : 100; });
  for (int k = 0; k < 4; ++k) {
    const ImageFrame f = render_image(s.scene, facing(s.placement, k, 1.0), exact(), s.target, &tex);
    const int cu = 80, cv = 60;  // the optical axis: the face's centre
    EXPECT_NEAR(at(f, cu, cv), 200, 1.5) << "face " << k;
    EXPECT_NEAR(f.depth[cv * 161 + cu], 1.0, 1e-6) << "face " << k;
    // Outside the block but on the face: the texture's 100 (cos ~ 1 near the axis).
    EXPECT_NEAR(at(f, cu + 20, cv), 100, 2.0) << "face " << k;
  }
}

TEST(ImageCamera, TextureUprightAndUnmirroredOnEveryFace) {
  // Faces of different widths (0.16 m on +-x, 0.24 m on +-y): the texture is stretched over each.
  const TargetScene s = target_scene({0.12, 0.08, 0.069}, 0.5);
  const GreyTexture tex = quadrants();
  for (int k = 0; k < 4; ++k) {
    const ImageFrame f = render_image(s.scene, facing(s.placement, k, 1.0), exact(), s.target, &tex);
    const double width = 2.0 * (k < 2 ? s.placement.half_size.y() : s.placement.half_size.x());
    const int du = static_cast<int>(std::lround(0.25 * width * f.camera.fx));
    const int dv = static_cast<int>(std::lround(0.25 * 0.138 * f.camera.fy));
    const int cu = 80, cv = 60;
    EXPECT_NEAR(at(f, cu - du, cv - dv), 40, 3) << "top-left, face " << k;
    EXPECT_NEAR(at(f, cu + du, cv - dv), 160, 3) << "top-right, face " << k;
    EXPECT_NEAR(at(f, cu - du, cv + dv), 100, 3) << "bottom-left, face " << k;
    EXPECT_NEAR(at(f, cu + du, cv + dv), 220, 3) << "bottom-right, face " << k;
    // The face's edges sit where its width says: just inside bright, just outside the void.
    const int edge = static_cast<int>(std::floor(0.5 * width * f.camera.fx));
    EXPECT_GT(at(f, cu + edge - 2, cv + dv), 200) << "face " << k;
    EXPECT_EQ(at(f, cu + edge + 2, cv + dv), 40) << "face " << k;
    EXPECT_EQ(f.depth[(cv + dv) * 161 + cu + edge + 2], 0.0f);
  }
}

TEST(ImageCamera, LambertShadingFromTheCamera) {
  const TargetScene s = target_scene({0.1, 0.1, 0.069}, 0.0);
  const GreyTexture tex = texture(8, 8, [](int, int) { return 200; });
  // The +x face's centre seen 60 degrees off its normal.
  const double a = M_PI / 3;
  const Eigen::Vector3d c = Eigen::Vector3d(0.1, 0, 0) + Eigen::Vector3d(std::cos(a), std::sin(a), 0);
  const Eigen::Isometry3d pose =
      core::sensor_pose({c.x(), c.y(), std::atan2(-std::sin(a), -std::cos(a)), 0.0}, 0.0);
  const ImageFrame f = render_image(s.scene, pose, exact(), s.target, &tex);
  EXPECT_NEAR(at(f, 80, 60), 200 * (0.3 + 0.7 * 0.5), 1.5);
  EXPECT_NEAR(f.depth[60 * 161 + 80], 1.0, 1e-6);
}

TEST(ImageCamera, VoidIsDimAndHasNoDepth) {
  const TargetScene s = target_scene({0.1, 0.1, 0.069}, 0.0);
  const GreyTexture tex = quadrants();
  const ImageFrame f = render_image(s.scene, facing(s.placement, 0, 1.0), exact(), s.target, &tex);
  EXPECT_EQ(at(f, 0, 0), 40);
  EXPECT_EQ(f.depth[0], 0.0f);
  EXPECT_EQ(at(f, 160, 120), 40);
  EXPECT_EQ(f.depth.back(), 0.0f);
  // Nearer than min_range: colour but no depth.
  ImageCameraParams p = exact();
  p.min_range = 1.5;
  const ImageFrame g = render_image(s.scene, facing(s.placement, 0, 1.0), p, s.target, &tex);
  EXPECT_EQ(g.depth[60 * 161 + 80], 0.0f);
  EXPECT_EQ(g.grey, f.grey);
}

TEST(ImageCamera, MinifiedTextureIsFiltered) {
  // A one-texel checkerboard seen 8x minified averages to its mean, not to aliased 0 / 255.
  const TargetScene s = target_scene({0.1, 0.1, 0.069}, 0.0);
  const GreyTexture tex = texture(512, 352, [](int x, int y) { return (x + y) % 2 ? 255 : 0; });
  const ImageFrame f = render_image(s.scene, facing(s.placement, 0, 1.0), exact(), s.target, &tex);
  const double fx = f.camera.fx;
  ASSERT_GT(512.0 / (0.2 * fx), 7.0);  // texels per pixel
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int v = 50; v <= 70; ++v) {
    for (int u = 65; u <= 95; ++u) {
      sum += at(f, u, v);
      sum2 += at(f, u, v) * at(f, u, v);
      ++n;
    }
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 127.5, 6.0);
  EXPECT_LT(sd, 6.0);
  // And seen obliquely (70 degrees off the normal), anisotropically minified.
  const double a = 70.0 * M_PI / 180;
  const Eigen::Vector3d c = Eigen::Vector3d(0.1, 0, 0) + 0.6 * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
  const Eigen::Isometry3d pose =
      core::sensor_pose({c.x(), c.y(), std::atan2(-std::sin(a), -std::cos(a)), 0.0}, 0.0);
  const ImageFrame g = render_image(s.scene, pose, exact(), s.target, &tex);
  const double shade = 0.3 + 0.7 * std::cos(a);
  for (int v = 55; v <= 65; ++v) {
    for (int u = 78; u <= 82; ++u) EXPECT_NEAR(at(g, u, v), 127.5 * shade, 12.0) << u << "," << v;
  }
}

TEST(ImageCamera, TopAndBottomGetClutterNotTheTexture) {
  const TargetScene s = target_scene({0.1, 0.1, 0.069}, 0.0);
  const GreyTexture tex = texture(8, 8, [](int, int) { return 2; });
  const Eigen::Isometry3d down = core::sensor_pose({0.0, 0.0, 0.0, -M_PI / 2}, 1.0);
  const ImageFrame f = render_image(s.scene, down, exact(), s.target, &tex);
  EXPECT_GE(at(f, 80, 60), 8);
  EXPECT_NEAR(f.depth[60 * 161 + 80], 1.0 - 0.069, 1e-6);
  // Side on, the texture's 2 shows.
  const ImageFrame g = render_image(s.scene, facing(s.placement, 2, 1.0), exact(), s.target, &tex);
  EXPECT_LE(at(g, 80, 60), 3);
}

TEST(ImageCamera, ClutterIsTexturedAndDeterministic) {
  // A large wall 2 m ahead, no target.
  const Scene s = Scene::from_json(open_scene(
      json::array({{{"type", "box"}, {"name", "wall"}, {"center", {2.05, 0, 0}}, {"size", {0.1, 20, 20}}}})));
  const Eigen::Isometry3d pose = core::sensor_pose({0, 0, 0, 0}, 0.0);
  const ImageFrame f = render_image(s, pose, exact(320, 240), std::nullopt, nullptr);
  // Local variance: most 16 x 16 blocks are not flat.
  int textured = 0, blocks = 0;
  for (int v0 = 0; v0 + 16 <= 240; v0 += 16) {
    for (int u0 = 0; u0 + 16 <= 320; u0 += 16) {
      double sum = 0, sum2 = 0;
      for (int v = v0; v < v0 + 16; ++v) {
        for (int u = u0; u < u0 + 16; ++u) {
          const double g = f.grey[static_cast<std::size_t>(v) * 320 + u];
          sum += g;
          sum2 += g * g;
        }
      }
      const double mean = sum / 256, sd = std::sqrt(std::max(0.0, sum2 / 256 - mean * mean));
      ++blocks;
      textured += sd > 4.0;
    }
  }
  EXPECT_GT(textured, blocks / 2) << textured << " of " << blocks;
  // Without noise the view id changes nothing; the same pose renders the same image.
  EXPECT_EQ(render_image(s, pose, exact(320, 240), std::nullopt, nullptr, 9).grey, f.grey);
  // Moving the camera sideways shifts the pattern instead of redrawing it: the clutter is fixed
  // on the wall (compared as albedo, the shading divided out).
  const Pinhole& c = f.camera;
  const int shift = 81;  // pixels; world +y is image left
  const double dy = shift * 2.0 / c.fx;
  const ImageFrame g =
      render_image(s, core::sensor_pose({0, dy, 0, 0}, 0.0), exact(320, 240), std::nullopt, nullptr);
  auto albedo = [&](const ImageFrame& im, int u, int v) {
    const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
    return at(im, u, v) / (0.3 + 0.7 / ray.norm());
  };
  int same = 0, n = 0;
  for (int v = 20; v < 220; v += 3) {
    for (int u = 20; u + shift < 300; u += 3) {
      same += std::abs(albedo(g, u + shift, v) - albedo(f, u, v)) <= 2.0;
      ++n;
    }
  }
  EXPECT_GT(same, 0.9 * n) << same << " of " << n;
}

TEST(ImageCamera, NoiseIsSeededPerView) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json");
  ImageCameraParams p;
  p.width = 80;
  p.height = 60;
  const Eigen::Isometry3d pose = core::sensor_pose({1.0, 2.0, 0.0, -0.3}, 1.4);
  const ImageFrame a = render_image(s, pose, p, std::nullopt, nullptr, 3);
  const ImageFrame b = render_image(s, pose, p, std::nullopt, nullptr, 3);
  const ImageFrame c = render_image(s, pose, p, std::nullopt, nullptr, 4);
  EXPECT_EQ(a.grey, b.grey);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_NE(a.grey, c.grey);
  EXPECT_NE(a.depth, c.depth);
  p.seed = 2;
  EXPECT_NE(a.grey, render_image(s, pose, p, std::nullopt, nullptr, 3).grey);
}

TEST(ImageCamera, NoiseStatistics) {
  const TargetScene s = target_scene({0.1, 1.0, 1.0}, 0.0);  // a 2 x 2 m face
  const GreyTexture tex = texture(4, 4, [](int, int) { return 150; });
  ImageCameraParams p = exact(101, 81);
  p.h_fov_deg = 10.0;
  p.noise_grey = 4.0;
  p.depth_noise_k = 0.01;
  const ImageFrame f = render_image(s.scene, facing(s.placement, 0, 3.0), p, s.target, &tex, 1);
  double gs = 0, gs2 = 0, ds = 0, ds2 = 0;
  int n = 0;
  for (int v = 0; v < 81; ++v) {
    for (int u = 0; u < 101; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * 101 + u;
      ASSERT_GT(f.depth[i], 0.0f);
      const Eigen::Vector3d ray((u - f.camera.cx) / f.camera.fx, (v - f.camera.cy) / f.camera.fy, 1.0);
      const double want = 150.0 * (0.3 + 0.7 / ray.norm());
      gs += f.grey[i] - want;
      gs2 += (f.grey[i] - want) * (f.grey[i] - want);
      ds += f.depth[i] - 3.0;
      ds2 += (f.depth[i] - 3.0) * (f.depth[i] - 3.0);
      ++n;
    }
  }
  EXPECT_NEAR(gs / n, 0.0, 0.3);
  EXPECT_NEAR(std::sqrt(gs2 / n), 4.0, 0.4);  // rounding adds 1/12 of a level's variance
  EXPECT_NEAR(ds / n, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(ds2 / n), 0.01 * 9.0, 0.01);
}

TEST(ImageCamera, DepthMatchesBruteForceRaycastOnTheLab) {
  Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  const auto t = place_target(s, {0.2, 0.2, 0.138}, 0);
  ASSERT_TRUE(t);
  const std::uint32_t ti = add_target(s, *t);
  const GreyTexture tex = quadrants();
  const ImageCameraParams p = exact(160, 120);
  for (double pan : {0.0, 1.2, 2.5, -2.0, -0.7}) {
    const Eigen::Isometry3d pose = core::sensor_pose({3.2, 3.0, pan, -0.35}, 1.4);
    const ImageFrame f = render_image(s, pose, p, ti, &tex);
    const Pinhole& c = f.camera;
    for (int v = 0; v < c.height; v += 3) {
      for (int u = 0; u < c.width; u += 3) {
        const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
        const auto d = s.raycast(pose.translation(), pose.linear() * ray.normalized(), p.max_range);
        const float want = d && *d >= p.min_range ? static_cast<float>(*d / ray.norm()) : 0.0f;
        ASSERT_NEAR(f.depth[v * c.width + u], want, 1e-5) << "pan " << pan << " pixel " << u << "," << v;
      }
    }
  }
}

TEST(ImageCamera, OctreeScene) {
  octomap::OcTree tree(0.1);
  for (float y = -1.0f; y <= 1.0f; y += 0.1f) {
    for (float z = -1.0f; z <= 1.0f; z += 0.1f)
      tree.updateNode(octomap::point3d(3.05f, y + 0.05f, z + 0.05f), true);
  }
  const Scene s = Scene::from_octree(std::make_shared<const octomap::OcTree>(tree));
  const ImageFrame f =
      render_image(s, core::sensor_pose({0.05, 0.05, 0, 0}, 0.05), exact(41, 31), std::nullopt, nullptr);
  int lo = 255, hi = 0;
  for (std::size_t i = 0; i < f.depth.size(); ++i) {
    ASSERT_NEAR(f.depth[i], 2.95, 1e-4);
    lo = std::min<int>(lo, f.grey[i]);
    hi = std::max<int>(hi, f.grey[i]);
  }
  EXPECT_GT(hi - lo, 10);  // clutter from the world position
}

TEST(ImageCamera, BadArgumentsThrow) {
  const TargetScene s = target_scene({0.1, 0.1, 0.069}, 0.0);
  const GreyTexture tex = quadrants();
  const Eigen::Isometry3d pose = facing(s.placement, 0, 1.0);
  auto with = [](auto change) {
    ImageCameraParams p = exact();
    change(p);
    return p;
  };
  const ImageCameraParams bad[] = {
      with([](ImageCameraParams& p) { p.width = 0; }),
      with([](ImageCameraParams& p) { p.height = -3; }),
      with([](ImageCameraParams& p) { p.h_fov_deg = 0.0; }),
      with([](ImageCameraParams& p) { p.h_fov_deg = 180.0; }),
      with([](ImageCameraParams& p) { p.v_fov_deg = -1.0; }),
      with([](ImageCameraParams& p) { p.min_range = -0.1; }),
      with([](ImageCameraParams& p) { p.max_range = 0.2; }),
      with([](ImageCameraParams& p) { p.max_range = INFINITY; }),
      with([](ImageCameraParams& p) { p.noise_grey = -1.0; }),
      with([](ImageCameraParams& p) { p.noise_grey = NAN; }),
      with([](ImageCameraParams& p) { p.depth_noise_k = -0.001; }),
  };
  for (const ImageCameraParams& p : bad)
    EXPECT_THROW(render_image(s.scene, pose, p, s.target, &tex), std::invalid_argument);
  EXPECT_NO_THROW(render_image(s.scene, pose, exact(), s.target, &tex));
  EXPECT_THROW(render_image(s.scene, pose, exact(), s.target, nullptr), std::invalid_argument);
  EXPECT_THROW(render_image(s.scene, pose, exact(), 7u, &tex), std::invalid_argument);
  GreyTexture wrong = tex;
  wrong.grey.pop_back();
  EXPECT_THROW(render_image(s.scene, pose, exact(), s.target, &wrong), std::invalid_argument);
  GreyTexture empty;
  EXPECT_THROW(render_image(s.scene, pose, exact(), s.target, &empty), std::invalid_argument);
  // A cylinder cannot be the target.
  const Scene cyl = Scene::from_json(open_scene(
      json::array({{{"type", "cylinder"}, {"center", {2, 0, 0}}, {"radius", 0.2}, {"height", 1}}})));
  EXPECT_THROW(render_image(cyl, pose, exact(), 6u, &tex), std::invalid_argument);
}

TEST(ImageCamera, LabFrameTiming) {
  Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  const auto t = place_target(s, {0.2, 0.2, 0.138}, 0);
  ASSERT_TRUE(t);
  const std::uint32_t ti = add_target(s, *t);
  const GreyTexture tex = texture(324, 223, [](int x, int y) { return (x * 7 + y * 13) % 256; });
  for (const auto& wh : {std::pair<int, int>{640, 480}, {320, 240}}) {
    ImageCameraParams p;
    p.width = wh.first;
    p.height = wh.second;
    const Eigen::Isometry3d pose = core::sensor_pose({s.robot_start().x, s.robot_start().y, 0.0, -0.3}, 1.4);
    render_image(s, pose, p, ti, &tex);
    const int n = 5;
    std::size_t with_depth = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      const ImageFrame f = render_image(s, pose, p, ti, &tex, i);
      for (float d : f.depth) with_depth += d > 0.0f;
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / n;
    std::printf("[ timing ] lab.json image %dx%d: %.2f ms per frame, %zu pixels with depth\n", p.width,
                p.height, ms, with_depth / n);
    EXPECT_GT(with_depth, 0u);
  }
}

}  // namespace
}  // namespace vsearch::sim
