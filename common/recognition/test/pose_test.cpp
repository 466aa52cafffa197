// Tests of estimate_pose (pose.hpp) on synthetic views with known ground truth (synthetic_view.hpp:
// the box face, box.png 0.20 m wide, placed at a known pose before a 640 x 480 camera with 33 deg
// fov, over clutter, with exact depth + noise): accuracy of both methods at the poses where they
// work, no detection without the object, NaN depths tolerated, bad input rejected with a message
// naming it, determinism, and pose_likelihood's shape. The measurements behind the default method
// and the likelihood constants are in build/bin/vsearch_pose_bench (tools/object_model/).
#include "vsearch/recognition/detect.hpp"
#include "vsearch/recognition/object_model.hpp"
#include "vsearch/recognition/pose.hpp"

#include "synthetic_view.hpp"

#include "real_data.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vr = vsearch::recognition;
namespace sy = vsearch::recognition::synth;
namespace fs = std::filesystem;

namespace {

constexpr double kBoxWidthM = 0.20;
constexpr double kDeg = M_PI / 180.0;
constexpr double kMaxTransErrM = 0.02;
constexpr double kMaxRotErrDeg = 3.0;

using vsearch::recognition::testing::data_path;

const sy::Camera kCam;

const vr::Image& box_face() {
  static const vr::Image f = vr::load_image(data_path("box.png"));
  return f;
}

// The box model for the test camera: focal 1080.3 px, 480 px image height.
const vr::ObjectModel& box() {
  static const vr::ObjectModel m = vr::build_planar_model(box_face(), kBoxWidthM, "box", kCam.f, kCam.height);
  return m;
}

sy::View view_at(double dist, double yaw_deg, unsigned seed, const sy::Noise& noise = {}) {
  return sy::render(box_face(), kBoxWidthM, sy::face_pose(box().size.x(), box().size.y(), dist, yaw_deg * kDeg), noise,
                    seed, kCam);
}

vr::ObjectPose estimate(const sy::View& v, vr::PoseMethod m) {
  vr::PoseParams p;
  p.method = m;
  return vr::estimate_pose(box(), v.image, v.depth, kCam.intrinsics(), p);
}

const char* name(vr::PoseMethod m) { return m == vr::PoseMethod::kRigid3D ? "rigid3d" : "pnp"; }

struct Case {
  double dist, yaw_deg;
  double max_rot_deg;  // kMaxRotErrDeg, or the measured limit where a method is known to be worse
};

void expect_pose(vr::PoseMethod m, const Case& c, unsigned seed) {
  SCOPED_TRACE(std::string(name(m)) + " at " + std::to_string(c.dist) + " m, yaw " + std::to_string(c.yaw_deg) + " deg");
  const sy::View v = view_at(c.dist, c.yaw_deg, seed);
  const vr::ObjectPose p = estimate(v, m);
  const double te = sy::translation_error_m(p.object_in_camera, v.truth);
  const double re = sy::rotation_error_deg(p.object_in_camera, v.truth);
  std::cout << name(m) << " " << c.dist << " m yaw " << c.yaw_deg << ": found " << p.found << " matches " << p.matches
            << " positioned " << p.positioned << " inliers " << p.inliers << " terr " << te * 100 << " cm rerr " << re
            << " deg rms " << p.rms_m * 1000 << " mm L " << p.likelihood << "\n";
  ASSERT_TRUE(p.found);
  EXPECT_GE(p.inliers, 12);
  EXPECT_LE(p.inliers, p.matches);
  EXPECT_LE(p.positioned, p.matches);
  EXPECT_LT(te, kMaxTransErrM);
  EXPECT_LT(re, c.max_rot_deg);
  EXPECT_GT(p.likelihood, 0.99);
  EXPECT_LT(p.likelihood, 1.0);
  EXPECT_LE(p.rms_m, 2 * vr::PoseParams{}.ransac_m);
}

// The scene photograph with the box's outline (from detect_planar, grown by 8 px) filled with the
// scene's mean grey, scaled to 640 x 480.
vr::Image scene_without_box() {
  const vr::Image scene = vr::load_image(data_path("box_in_scene.png"));
  const vr::PlanarDetection d = vr::detect_planar(box(), scene);
  EXPECT_TRUE(d.found);
  cv::Mat m = sy::as_mat(scene).clone();
  const Eigen::Vector2d centre = (d.corners[0] + d.corners[1] + d.corners[2] + d.corners[3]) / 4;
  std::vector<cv::Point> poly;
  for (const auto& c : d.corners) {
    const Eigen::Vector2d g = c + 8.0 * (c - centre).normalized();
    poly.emplace_back(static_cast<int>(std::lround(g.x())), static_cast<int>(std::lround(g.y())));
  }
  cv::fillConvexPoly(m, poly, cv::mean(m));
  cv::Mat big;
  cv::resize(m, big, cv::Size(kCam.width, kCam.height), 0, 0, cv::INTER_LINEAR);
  return sy::to_image(big);
}

}  // namespace

TEST(Pose, RigidFindsTheBoxAtKnownPoses) {
  VSEARCH_REQUIRE_BOX_DATA();
  unsigned seed = 100;
  for (const Case& c : {Case{0.6, 0, kMaxRotErrDeg}, Case{1.0, 0, kMaxRotErrDeg}, Case{1.5, 0, kMaxRotErrDeg},
                        Case{1.0, 30, kMaxRotErrDeg}, Case{1.0, 45, kMaxRotErrDeg}}) {
    expect_pose(vr::PoseMethod::kRigid3D, c, ++seed);
  }
}

// PnP of a frontal planar face: the rotation about the in-plane axes is weakly observed once the
// face is small in the image (vsearch_pose_bench: 4 deg at 1.4 m, 4-6 deg at 1.65..2.4 m), so at
// 1.5 m frontal only 6 deg is asserted; turned faces and near ones meet the 3 deg.
TEST(Pose, PnPFindsTheBoxAtKnownPoses) {
  VSEARCH_REQUIRE_BOX_DATA();
  unsigned seed = 200;
  for (const Case& c : {Case{0.6, 0, kMaxRotErrDeg}, Case{1.0, 0, kMaxRotErrDeg}, Case{1.5, 0, 6.0},
                        Case{1.0, 30, kMaxRotErrDeg}, Case{1.0, 45, kMaxRotErrDeg}}) {
    expect_pose(vr::PoseMethod::kPnP, c, ++seed);
  }
}

TEST(Pose, NotFoundWithoutTheObject) {
  VSEARCH_REQUIRE_BOX_DATA();
  // Rendered backgrounds alone (depth 3 m; seed 33 gives 15 matches, more than min_inliers), and
  // the real scene with the box blanked out, on a frontal plane at 1 m.
  std::vector<std::pair<std::string, sy::View>> views;
  for (unsigned seed : {31u, 33u}) {
    views.emplace_back("background " + std::to_string(seed),
                       sy::render(box_face(), kBoxWidthM, sy::face_pose(0.2, 0.14, 1.0, 0), {}, seed, kCam, false));
  }
  sy::View blank;
  blank.image = scene_without_box();
  blank.depth.assign(static_cast<std::size_t>(kCam.width * kCam.height), 1.0f);
  views.emplace_back("blanked scene", blank);
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    for (const auto& [label, v] : views) {
      vr::PoseParams p;
      p.method = m;
      const vr::ObjectPose o = vr::estimate_pose(box(), v.image, v.depth, kCam.intrinsics(), p);
      std::cout << name(m) << " " << label << ": matches " << o.matches << " positioned " << o.positioned
                << " inliers " << o.inliers << "\n";
      EXPECT_FALSE(o.found) << name(m) << " " << label;
      EXPECT_EQ(o.likelihood, 0.0);
      EXPECT_LE(o.inliers, vr::kPoseFalseInliers) << "more false inliers than pose.cpp's measurement";
    }
  }
}

TEST(Pose, ToleratesNaNAndInvalidDepths) {
  VSEARCH_REQUIRE_BOX_DATA();
  sy::View v = view_at(1.0, 20, 301u);
  // A third of the pixels without a depth: NaN, +inf, 0 and negative values.
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), 0.f, -1.f};
  for (std::size_t i = 0; i < v.depth.size(); ++i) {
    if (i % 3 == 0) v.depth[i] = bad[(i / 3) % 4];
  }
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    const vr::ObjectPose p = estimate(v, m);
    std::cout << name(m) << " with invalid depths: matches " << p.matches << " positioned " << p.positioned
              << " inliers " << p.inliers << "\n";
    ASSERT_TRUE(p.found) << name(m);
    EXPECT_LT(p.positioned, p.matches);  // the features on invalid depths are dropped
    EXPECT_LT(sy::translation_error_m(p.object_in_camera, v.truth), kMaxTransErrM) << name(m);
    EXPECT_LT(sy::rotation_error_deg(p.object_in_camera, v.truth), kMaxRotErrDeg) << name(m);
  }
  // No depth at all: no pose (rigid has nothing to fit, PnP nothing to check), no exception.
  std::fill(v.depth.begin(), v.depth.end(), std::numeric_limits<float>::quiet_NaN());
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    const vr::ObjectPose p = estimate(v, m);
    EXPECT_FALSE(p.found) << name(m);
    EXPECT_EQ(p.positioned, 0);
    EXPECT_GT(p.matches, 12);
  }
}

TEST(Pose, RobustToOutlierDepths) {
  VSEARCH_REQUIRE_BOX_DATA();
  sy::Noise n;
  n.outlier_fraction = 0.1;
  const sy::View v = view_at(1.0, -25, 401u, n);
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    const vr::ObjectPose p = estimate(v, m);
    ASSERT_TRUE(p.found) << name(m);
    EXPECT_LT(sy::translation_error_m(p.object_in_camera, v.truth), kMaxTransErrM) << name(m);
    EXPECT_LT(sy::rotation_error_deg(p.object_in_camera, v.truth), kMaxRotErrDeg) << name(m);
  }
}

TEST(Pose, RepeatsExactly) {
  VSEARCH_REQUIRE_BOX_DATA();
  const sy::View v = view_at(1.2, 15, 501u);
  for (vr::PoseMethod m : {vr::PoseMethod::kRigid3D, vr::PoseMethod::kPnP}) {
    const vr::ObjectPose a = estimate(v, m), b = estimate(v, m);
    ASSERT_TRUE(a.found);
    EXPECT_EQ(a.inliers, b.inliers);
    EXPECT_TRUE(a.object_in_camera.matrix() == b.object_in_camera.matrix()) << name(m);
  }
}

TEST(Pose, BadInputThrowsNamingIt) {
  // No shared data needed: the checks come before any matching.
  vr::ObjectModel planar;
  planar.name = "p";
  planar.size = Eigen::Vector3f(0.2f, 0.1f, 0.f);
  planar.model_width_px = 10;
  planar.model_height_px = 5;
  const vr::Image img{8, 6, "mono8", std::vector<std::uint8_t>(48, 100)};
  const std::vector<float> depth(48, 1.f);
  const vr::CameraIntrinsics k{500, 500, 4, 3};
  const auto expect_invalid = [&](const vr::ObjectModel& m, const vr::Image& i, const std::vector<float>& d,
                                  const vr::CameraIntrinsics& ki, const vr::PoseParams& p, const std::string& word) {
    try {
      vr::estimate_pose(m, i, d, ki, p);
      ADD_FAILURE() << "accepted input that should fail with '" << word << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("estimate_pose"), std::string::npos) << e.what();
    }
  };
  EXPECT_NO_THROW(vr::estimate_pose(planar, img, depth, k));  // valid: no features, not found

  expect_invalid(planar, img, std::vector<float>(47, 1.f), k, {}, "depth size");
  expect_invalid(planar, img, {}, k, {}, "depth size");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(planar, img, depth, {nan, 500, 4, 3}, {}, "intrinsics");
  expect_invalid(planar, img, depth, {500, 500, nan, 3}, {}, "intrinsics");
  expect_invalid(planar, img, depth, {0, 500, 4, 3}, {}, "fx");
  expect_invalid(planar, img, depth, {-500, 500, 4, 3}, {}, "fx");
  expect_invalid(planar, img, depth, {500, 0, 4, 3}, {}, "fy");
  vr::Image bad = img;
  bad.encoding = "yuv422";
  expect_invalid(planar, bad, depth, k, {}, "encoding");
  bad = img;
  bad.data.resize(47);
  expect_invalid(planar, bad, depth, k, {}, "data size");
  bad = img;
  bad.width = 0;
  expect_invalid(planar, bad, depth, k, {}, "width/height");
  expect_invalid(vr::ObjectModel{}, img, depth, k, {}, "not planar");
  vr::PoseParams p;
  p.match.ratio = 1.5;
  expect_invalid(planar, img, depth, k, p, "ratio");
  p = {};
  p.match.min_inliers = 3;
  expect_invalid(planar, img, depth, k, p, "min_inliers");
  p = {};
  p.ransac_m = 0;
  expect_invalid(planar, img, depth, k, p, "ransac_m");
  p = {};
  p.match.ransac_px = nan;
  expect_invalid(planar, img, depth, k, p, "ransac_px");
  p = {};
  p.max_iterations = 0;
  expect_invalid(planar, img, depth, k, p, "max_iterations");
  p = {};
  p.max_depth_step = -1;
  expect_invalid(planar, img, depth, k, p, "max_depth_step");
}

TEST(Pose, LikelihoodShape) {
  EXPECT_EQ(vr::pose_likelihood(0), 0.0);
  EXPECT_EQ(vr::pose_likelihood(11), 0.0);                 // below min_inliers
  EXPECT_NEAR(vr::pose_likelihood(12), 0.9, 0.03);         // at the default min_inliers
  EXPECT_GT(vr::pose_likelihood(30), 0.999);
  EXPECT_EQ(vr::pose_likelihood(15, 20), 0.0);
  EXPECT_EQ(vr::pose_likelihood(vr::kPoseFalseInliers, 4), 0.0);  // what a false detection reaches
  double prev = 0;
  for (int n = 0; n <= 5000; ++n) {
    const double l = vr::pose_likelihood(n);
    EXPECT_GE(l, prev) << n;
    EXPECT_GE(l, 0.0);
    EXPECT_LT(l, 1.0) << n;
    prev = l;
  }
  EXPECT_EQ(vr::PoseParams{}.method, vr::kDefaultPoseMethod);
}
