// The simulated stereo head against analytic distances: planes, the image corner, cylinders,
// rotated boxes, range limits, noise statistics, outliers, determinism, .bt truth.
#include "vsearch/sim/depth_camera.hpp"

#include "vsearch/core/geometry.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <unistd.h>

namespace vsearch::sim {
namespace {

using nlohmann::json;

json open_scene(const json& objects) {
  return json{{"room", {{"size", {100, 100, 100}}, {"origin", {-50, -50, -50}}}},
              {"robot_start", {{"x", -40.0}, {"y", -40.0}}},
              {"objects", objects}};
}

// A wall whose near face is the plane x = d.
Scene wall_at(double d) {
  return Scene::from_json(open_scene(json::array(
      {{{"type", "box"}, {"name", "wall"}, {"center", {d + 0.05, 0, 0}}, {"size", {0.1, 20, 20}}}})));
}

DepthCameraParams exact(int w = 64, int h = 48) {
  DepthCameraParams p;
  p.width = w;
  p.height = h;
  p.noise_k = 0.0;
  p.outlier_fraction = 0.0;
  p.speckle_min_neighbors = 0;
  return p;
}

// Looking along +x from the origin.
Eigen::Isometry3d facing_x(double z = 0.0) { return core::sensor_pose({0, 0, 0, 0}, z); }

TEST(DepthCamera, Pinhole) {
  DepthCameraParams p;
  const Pinhole c = pinhole(p);
  EXPECT_NEAR(c.fx, 160.0 / std::tan(16.5 * M_PI / 180), 1e-9);
  EXPECT_DOUBLE_EQ(c.fy, c.fx);
  EXPECT_DOUBLE_EQ(c.cx, 159.5);
  EXPECT_DOUBLE_EQ(c.cy, 119.5);
  p.v_fov_deg = 30.0;
  EXPECT_NEAR(pinhole(p).fy, 120.0 / std::tan(15.0 * M_PI / 180), 1e-9);
  p.max_range = 0.1;
  EXPECT_THROW(render_depth(wall_at(1), facing_x(), p), std::invalid_argument);
}

TEST(DepthCamera, WallDepthIsThePlaneDistance) {
  const double d = 2.0;
  const DepthFrame f = render_depth(wall_at(d), facing_x(), exact());
  ASSERT_EQ(f.depth.size(), 64u * 48u);
  for (float z : f.depth) ASSERT_NEAR(z, d, 1e-6);
  EXPECT_EQ(f.points.size(), f.depth.size());
  EXPECT_TRUE(f.free_ends.empty());
  for (const auto& p : f.points) ASSERT_NEAR(p.x(), d, 1e-5);
}

TEST(DepthCamera, CornerPixelSeesTheWallAtDOverCos) {
  const double d = 2.5;
  const Scene s = wall_at(d);
  const DepthCameraParams p = exact();
  const DepthFrame f = render_depth(s, facing_x(), p);
  const Pinhole& c = f.camera;
  const Eigen::Vector3d ray((0 - c.cx) / c.fx, (0 - c.cy) / c.fy, 1.0);  // pixel (0, 0)
  const double cos_angle = 1.0 / ray.norm();
  // points are in pixel order, all pixels have depth: the first is pixel (0, 0).
  const Eigen::Vector3f p0 = f.points.front();
  EXPECT_NEAR(p0.norm(), d / cos_angle, 1e-5);
  EXPECT_NEAR(f.depth.front(), d, 1e-6);
  // Top-left in the image is up (+z) and left (+y) in the world when looking along +x.
  EXPECT_GT(p0.y(), 0.0f);
  EXPECT_GT(p0.z(), 0.0f);
  const Eigen::Vector3d dir = facing_x().linear() * ray.normalized();
  EXPECT_NEAR(*s.raycast(Eigen::Vector3d::Zero(), dir, 10), d / cos_angle, 1e-12);
}

TEST(DepthCamera, CylinderSideAlongTheAxisRay) {
  const double dist = 3.0, r = 0.4;
  const Scene s = Scene::from_json(open_scene(json::array(
      {{{"type", "cylinder"}, {"center", {dist, 0, 0}}, {"radius", r}, {"height", 2}}})));
  const DepthFrame f = render_depth(s, facing_x(), exact(1, 1));  // the single ray is the axis
  ASSERT_EQ(f.points.size(), 1u);
  EXPECT_NEAR(f.depth[0], dist - r, 1e-6);
  // A wider frame: the centre column's rays meet the cylinder's front line x = dist - r.
  const DepthFrame g = render_depth(s, facing_x(), exact(65, 49));
  EXPECT_NEAR(g.depth[24 * 65 + 32], dist - r, 1e-6);
  EXPECT_NEAR(g.depth[0 * 65 + 32], dist - r, 1e-6);  // still within the 2 m height
  EXPECT_EQ(g.depth[24 * 65 + 0], 0.0f);              // the far left misses it
}

TEST(DepthCamera, RotatedBoxFace) {
  // A 45-degree box seen along its own axis: its face is a plane at 2.5 m.
  const double yaw = M_PI / 4;
  const Eigen::Vector3d c(5, 1, 0);
  const Scene s = Scene::from_json(open_scene(json::array(
      {{{"type", "box"}, {"center", {c.x(), c.y(), c.z()}}, {"size", {1, 4, 4}}, {"yaw", yaw}}})));
  const Eigen::Vector3d o = c - 3.0 * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
  const Eigen::Isometry3d pose = core::sensor_pose({o.x(), o.y(), yaw, 0}, o.z());
  const DepthFrame f = render_depth(s, pose, exact(33, 25));
  for (float z : f.depth) ASSERT_NEAR(z, 2.5, 1e-6);
}

TEST(DepthCamera, RangeLimits) {
  const Scene s = wall_at(2.0);
  DepthCameraParams p = exact();
  p.max_range = 1.5;
  DepthFrame f = render_depth(s, facing_x(), p);
  EXPECT_TRUE(f.points.empty());
  ASSERT_EQ(f.free_ends.size(), f.depth.size());
  for (float z : f.depth) EXPECT_EQ(z, 0.0f);
  for (const auto& e : f.free_ends) ASSERT_NEAR(e.norm(), 1.5, 1e-5);

  p = exact();
  p.min_range = 2.5;  // the wall is closer than that: no depth and no free ray
  f = render_depth(s, facing_x(), p);
  EXPECT_TRUE(f.points.empty());
  EXPECT_TRUE(f.free_ends.empty());

  // Half the image above the top of a low wall: the upper rows are free.
  const Scene low = Scene::from_json(open_scene(json::array(
      {{{"type", "box"}, {"center", {2.05, 0, -5}}, {"size", {0.1, 20, 10}}}})));
  f = render_depth(low, facing_x(), exact());
  EXPECT_EQ(f.free_ends.size(), f.depth.size() / 2);
  EXPECT_EQ(f.points.size(), f.depth.size() / 2);
}

TEST(DepthCamera, NoiseGrowsWithDepthSquared) {
  const double d = 3.0;
  DepthCameraParams p = exact(160, 120);
  p.noise_k = 0.01;
  const DepthFrame f = render_depth(wall_at(d), facing_x(), p, 7);
  double sum = 0, sum2 = 0;
  for (float z : f.depth) {
    sum += z - d;
    sum2 += (z - d) * (z - d);
  }
  const double n = static_cast<double>(f.depth.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(sd, p.noise_k * d * d, 0.2 * p.noise_k * d * d);
  EXPECT_NEAR(mean, 0.0, 0.01);
  // Noise is along the ray: points stay on their pixels' rays.
  const Eigen::Vector3f& q = f.points.front();
  const Pinhole& c = f.camera;
  const Eigen::Vector3d ray = facing_x().linear() * Eigen::Vector3d(-c.cx / c.fx, -c.cy / c.fy, 1).normalized();
  EXPECT_NEAR(q.cast<double>().normalized().dot(ray), 1.0, 1e-6);
}

TEST(DepthCamera, Outliers) {
  const double d = 4.0;
  DepthCameraParams p = exact(100, 100);
  p.outlier_fraction = 0.1;
  const DepthFrame f = render_depth(wall_at(d), facing_x(), p);
  int outliers = 0;
  for (float z : f.depth) {
    ASSERT_GE(z, p.min_range - 1e-6);
    ASSERT_LE(z, d + 1e-6);
    if (z < d - 1e-4) ++outliers;
  }
  EXPECT_GT(outliers, 700);
  EXPECT_LT(outliers, 1300);
  // The speckle filter takes the lone ones out and keeps the wall: of 0.1 % outliers almost none
  // stay (one stays only where two neighbours happen to agree with it), of the wall almost all.
  p.outlier_fraction = 0.001;
  p.speckle_min_neighbors = 2;
  const DepthFrame s = render_depth(wall_at(d), facing_x(), p);
  int kept = 0, left = 0;
  for (float z : s.depth) {
    kept += z > 0.0f;
    left += z > 0.0f && z < d - 1e-4;
  }
  EXPECT_EQ(left, 0);
  EXPECT_GT(kept, 9900);
  EXPECT_EQ(s.points.size(), static_cast<std::size_t>(kept));
}

TEST(DepthCamera, DeterministicPerView) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json");
  DepthCameraParams p;
  p.width = 80;
  p.height = 60;
  const Eigen::Isometry3d pose = core::sensor_pose({1.0, 2.0, 0.0, -0.3}, 1.4);
  const DepthFrame a = render_depth(s, pose, p, 3);
  const DepthFrame b = render_depth(s, pose, p, 3);
  const DepthFrame c = render_depth(s, pose, p, 4);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_NE(a.depth, c.depth);
  p.seed = 2;
  EXPECT_NE(a.depth, render_depth(s, pose, p, 3).depth);
}

TEST(DepthCamera, CullingMatchesBruteForce) {
  // Every pixel's tile-culled distance equals a plain raycast against all solids.
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  const DepthCameraParams p = exact(160, 120);
  for (double pan : {0.0, 1.2, 2.5, -2.0, -0.7}) {
    const Eigen::Isometry3d pose = core::sensor_pose({s.robot_start().x + 2.0, 3.0, pan, -0.35}, 1.4);
    const DepthFrame f = render_depth(s, pose, p);
    const Pinhole& c = f.camera;
    for (int v = 0; v < c.height; v += 3) {
      for (int u = 0; u < c.width; u += 3) {
        const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
        const auto t = s.raycast(pose.translation(), pose.linear() * ray.normalized(), p.max_range);
        const float want = t && *t >= p.min_range ? static_cast<float>(*t / ray.norm()) : 0.0f;
        ASSERT_NEAR(f.depth[v * c.width + u], want, 1e-5) << "pan " << pan << " pixel " << u << "," << v;
      }
    }
  }
}

TEST(DepthCamera, OctreeScene) {
  octomap::OcTree tree(0.1);
  for (float y = -1.0f; y <= 1.0f; y += 0.1f) {
    for (float z = -1.0f; z <= 1.0f; z += 0.1f) tree.updateNode(octomap::point3d(3.05f, y + 0.05f, z + 0.05f), true);
  }
  const Scene s = Scene::from_octree(std::make_shared<const octomap::OcTree>(tree));
  const DepthFrame f = render_depth(s, core::sensor_pose({0.05, 0.05, 0, 0}, 0.05), exact(9, 7));
  // The voxels' near faces at x = 3.0, the hit 2 % of a voxel inside (the depth along the axis
  // of a ray whose inset along it is 0.002 / cos): every point in the wall's voxels, none on a face.
  for (float z : f.depth) {
    ASSERT_GT(z, 3.0 - 0.05 + 1e-4);
    ASSERT_NEAR(z, 3.0 - 0.05 + 0.002, 2e-4);
  }
  for (const auto& p : f.points) ASSERT_GT(p.x(), 3.0f);
}

TEST(DepthCamera, LabFrameTiming) {
  const Scene s = Scene::load(std::string(VSEARCH_DEPLOY_DIR) + "/scenes/lab.json");
  const DepthCameraParams p;  // 320 x 240, default noise
  const Eigen::Isometry3d pose = core::sensor_pose({s.robot_start().x, s.robot_start().y, 0.0, -0.3}, 1.4);
  render_depth(s, pose, p);
  const int n = 5;
  std::size_t points = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) points += render_depth(s, pose, p, i).points.size();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / n;
  std::printf("[ timing ] lab.json 320x240, %zu solids: %.2f ms per frame, %zu points\n", s.solids().size(), ms,
              points / n);
  EXPECT_GT(points, 0u);
}

}  // namespace
}  // namespace vsearch::sim
