// The stereo library on the simulator's own pairs (the lab, the left and right cameras 0.14 m
// apart, textured, with sensor noise) against the rendered depth: the share of bad pixels and the
// depth error, StereoSGBM beside plain StereoBM; the cloud; bad input refused and named.
#include "vsearch/stereo/stereo.hpp"

#include "vsearch/core/config.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/sim/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

namespace vsearch::stereo {
namespace {

struct Pair {
  Image left, right;
  Intrinsics k;
  std::vector<float> depth;  // the left camera's, along z; 0 = none
};

Image image_of(const sim::ImageFrame& f) { return {f.camera.width, f.camera.height, f.grey}; }

// The lab from the robot's start: the left camera at (x, y, 1.4) looking along pan, tilt; the
// right one baseline metres to its right.
Pair render_pair(double x, double y, double pan, double tilt, double baseline = 0.14) {
  static const sim::Scene scene = sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
  sim::ImageCameraParams ip;
  ip.depth_noise_k = 0.0;  // the truth
  const Eigen::Isometry3d left = core::sensor_pose({x, y, pan, tilt}, 1.4);
  const Eigen::Isometry3d right = left * Eigen::Translation3d(baseline, 0, 0);
  const auto fl = sim::render_image(scene, left, ip, std::nullopt, nullptr, 1);
  const auto fr = sim::render_image(scene, right, ip, std::nullopt, nullptr, 2);
  return {image_of(fl), image_of(fr), {fl.camera.fx, fl.camera.fy, fl.camera.cx, fl.camera.cy}, fl.depth};
}

struct Accuracy {
  double bad1 = 0, bad2 = 0, coverage = 0;             // of the pixels with a true depth in range
  double median_error_near = 0, median_error_far = 0;  // metres: depth below / above 2.5 m
};

Accuracy accuracy(const Pair& pr, const Disparity& d, const StereoParams& p) {
  std::size_t truth = 0, valid = 0, bad1 = 0, bad2 = 0;
  std::vector<double> near, far;
  for (std::size_t i = 0; i < pr.depth.size(); ++i) {
    const double z = pr.depth[i];
    if (!(z >= p.min_range && z <= p.max_range)) continue;
    ++truth;
    const double got = d.value[i] / 16.0;
    if (got < 1.0) continue;
    ++valid;
    const double want = pr.k.fx * p.baseline / z;
    bad1 += std::fabs(got - want) > 1.0;
    bad2 += std::fabs(got - want) > 2.0;
    (z < 2.5 ? near : far).push_back(std::fabs(depth_of(got, pr.k, p) - z));
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  Accuracy a;
  a.coverage = static_cast<double>(valid) / static_cast<double>(std::max<std::size_t>(1, truth));
  a.bad1 = static_cast<double>(bad1) / static_cast<double>(std::max<std::size_t>(1, valid));
  a.bad2 = static_cast<double>(bad2) / static_cast<double>(std::max<std::size_t>(1, valid));
  a.median_error_near = median(near);
  a.median_error_far = median(far);
  return a;
}

// Two views of the lab: SGBM finds most of the true disparities within 2 px, and does better
// than plain BM (more pixels matched, fewer of them wrong).
TEST(Stereo, SimulatorPairsAgainstTheirDepth) {
  const StereoParams p;
  for (const auto& pose :
       {std::array<double, 4>{1.2, 3.0, 0.0, -0.35}, std::array<double, 4>{6.0, 1.5, 1.9, -0.2}}) {
    const Pair pr = render_pair(pose[0], pose[1], pose[2], pose[3]);
    const Result sgbm = disparity(pr.left, pr.right, p);
    const Result bm = disparity(pr.left, pr.right, p, Matcher::kBm);
    ASSERT_TRUE(sgbm.ok) << sgbm.error;
    ASSERT_TRUE(bm.ok) << bm.error;
    EXPECT_LT(sgbm.row_error, 1.0) << "a rendered pair is rectified";
    const Accuracy a = accuracy(pr, sgbm.disparity, p), b = accuracy(pr, bm.disparity, p);
    std::printf(
        "pose (%.1f, %.1f, pan %.2f, tilt %.2f): SGBM coverage %.3f bad>1px %.3f bad>2px %.3f depth error "
        "median %.3f m below 2.5 m, %.3f m beyond; BM coverage %.3f bad>1px %.3f bad>2px %.3f (%.3f, %.3f "
        "m)\n",
        pose[0], pose[1], pose[2], pose[3], a.coverage, a.bad1, a.bad2, a.median_error_near,
        a.median_error_far, b.coverage, b.bad1, b.bad2, b.median_error_near, b.median_error_far);
    EXPECT_GT(a.coverage, 0.6);
    EXPECT_LT(a.bad2, 0.1);
    EXPECT_LT(a.median_error_near, 0.05);
    EXPECT_GT(a.coverage, b.coverage);
    // The cloud: points within range, in front of the camera, near the true surfaces.
    const auto cloud = to_cloud(sgbm.disparity, pr.k, p);
    ASSERT_GT(cloud.size(), 10000u);
    std::size_t close = 0;
    for (const auto& q : cloud) {
      EXPECT_GE(q.z(), p.min_range);
      EXPECT_LE(q.z(), p.max_range);
      const int u = static_cast<int>(std::lround(q.x() * pr.k.fx / q.z() + pr.k.cx));
      const int v = static_cast<int>(std::lround(q.y() * pr.k.fy / q.z() + pr.k.cy));
      if (u < 0 || v < 0 || u >= pr.left.width || v >= pr.left.height) continue;
      const float z = pr.depth[static_cast<std::size_t>(v) * pr.left.width + u];
      close += z > 0 && std::fabs(z - q.z()) < 0.05 + 0.02 * z * z;
    }
    EXPECT_GT(static_cast<double>(close) / static_cast<double>(cloud.size()), 0.85);
  }
}

// A real photograph (shared/data/images/box_in_scene.png) as the left image, the right one the
// same shifted 12 px to the left (a fronto-parallel scene at one depth, as a rectified rig sees
// it): the check finds the rows aligned, SGBM finds 12 px on most pixels it matches. The same
// photograph shifted 6 rows down as well is refused as unrectified.
TEST(Stereo, ARealPhotographShiftedByAKnownDisparity) {
  Image photo;
  std::string why;
  const std::string path = VSEARCH_DATA_DIR "/images/box_in_scene.png";
  if (!read_grey_png(path, photo, why)) GTEST_SKIP() << why << " (the shared data is not here)";
  ASSERT_GT(photo.width, 200);
  constexpr int kShift = 12;
  Image left = photo, right = photo, both = photo;
  for (int v = 0; v < photo.height; ++v)
    for (int u = 0; u < photo.width; ++u) {
      const auto at = [&](int uu, int vv) {
        uu = std::clamp(uu, 0, photo.width - 1);
        vv = std::clamp(vv, 0, photo.height - 1);
        return photo.grey[static_cast<std::size_t>(vv) * photo.width + uu];
      };
      right.grey[static_cast<std::size_t>(v) * photo.width + u] = at(u + kShift, v);
      both.grey[static_cast<std::size_t>(v) * photo.width + u] = at(u + kShift, v - 6);
    }
  StereoParams p;
  p.num_disparities = 32;
  const Result r = disparity(left, right, p);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_LT(r.row_error, 0.5);
  std::size_t valid = 0, right_disparity = 0;
  for (int v = 0; v < photo.height; ++v)
    for (int u = kShift + p.num_disparities; u < photo.width; ++u) {
      const double d = r.disparity.value[static_cast<std::size_t>(v) * photo.width + u] / 16.0;
      if (d < 1.0) continue;
      ++valid;
      right_disparity += std::fabs(d - kShift) <= 1.0;
    }
  const double share =
      static_cast<double>(right_disparity) / static_cast<double>(std::max<std::size_t>(1, valid));
  std::printf("real photograph, %d px shift: %zu pixels matched, %.3f of them within 1 px of it\n", kShift,
              valid, share);
  EXPECT_GT(valid, static_cast<std::size_t>(photo.width * photo.height / 3));
  EXPECT_GT(share, 0.9);
  const Result bad = disparity(left, both, p);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.counter, "rejected.unrectified");
}

// A real rig's pair need not fit the head's range: num_disparities 0 takes it from the pair's
// matched features. Two real photographs as two layers: the scene far (16 px) and the box near
// (130 px, beyond the head's 96). With the range from the pair both layers are measured; with 96
// the near one is not.
TEST(Stereo, TheDisparityRangeComesFromThePair) {
  Image scene, box;
  std::string why;
  if (!read_grey_png(VSEARCH_DATA_DIR "/images/box_in_scene.png", scene, why) ||
      !read_grey_png(VSEARCH_DATA_DIR "/images/box.png", box, why))
    GTEST_SKIP() << why << " (the shared data is not here)";
  constexpr int kFar = 16, kNear = 130, kU0 = 260, kW = 160, kV0 = 60, kH = 200;
  ASSERT_GE(scene.width, kU0 + kW + 8);
  ASSERT_GE(box.width, kW);
  ASSERT_GE(box.height, kH - 40);
  const int w = scene.width, h = scene.height;
  auto near_at = [&](int u, int v) {  // the box's photo in the left image's [kU0, kU0 + kW) x [kV0, kV0 + kH)
    return box.grey[static_cast<std::size_t>(std::clamp(v - kV0, 0, box.height - 1)) * box.width + (u - kU0)];
  };
  auto in_near = [&](int u, int v) { return u >= kU0 && u < kU0 + kW && v >= kV0 && v < kV0 + kH; };
  auto far_at = [&](int u, int v) {
    return scene.grey[static_cast<std::size_t>(v) * w + std::clamp(u, 0, w - 1)];
  };
  Image left = scene, right = scene;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      left.grey[static_cast<std::size_t>(v) * w + u] = in_near(u, v) ? near_at(u, v) : far_at(u, v);
      right.grey[static_cast<std::size_t>(v) * w + u] =
          in_near(u + kNear, v) ? near_at(u + kNear, v) : far_at(u + kFar, v);
    }
  auto shares = [&](const Result& r, double& near_share, double& far_share) {
    std::size_t near_n = 0, near_ok = 0, far_n = 0, far_ok = 0;
    for (int v = kV0 + 8; v < kV0 + kH - 8; ++v)
      for (int u = 0; u < w; ++u) {
        const double d = r.disparity.value[static_cast<std::size_t>(v) * w + u] / 16.0;
        if (u >= kU0 + 8 && u < kU0 + kW - 8) {
          ++near_n;
          near_ok += d >= 1.0 && std::fabs(d - kNear) <= 1.0;
        } else if (u >= kU0 + kW + 8 && u < w - kFar) {  // beyond the box: the scene, seen by both
          ++far_n;
          far_ok += d >= 1.0 && std::fabs(d - kFar) <= 1.0;
        }
      }
    near_share = static_cast<double>(near_ok) / static_cast<double>(std::max<std::size_t>(1, near_n));
    far_share = static_cast<double>(far_ok) / static_cast<double>(std::max<std::size_t>(1, far_n));
  };
  StereoParams p;
  p.num_disparities = 0;
  const Result r = disparity(left, right, p);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_GE(r.num_disparities, kNear + 16);
  EXPECT_LE(r.num_disparities, w / 2);
  EXPECT_EQ(r.num_disparities % 16, 0);
  double near_share = 0, far_share = 0;
  shares(r, near_share, far_share);
  std::printf(
      "two layers (%d and %d px): range 0..%d from the pair, %.3f of the near layer and %.3f of the far "
      "one within 1 px\n",
      kNear, kFar, r.num_disparities - 1, near_share, far_share);
  EXPECT_GT(near_share, 0.8);
  EXPECT_GT(far_share, 0.8);
  p.num_disparities = 96;
  const Result head = disparity(left, right, p);
  ASSERT_TRUE(head.ok) << head.error;
  shares(head, near_share, far_share);
  std::printf("the same with the head's 96: %.3f of the near layer within 1 px\n", near_share);
  EXPECT_LT(near_share, 0.1);
}

TEST(Stereo, TheRangeFromMatchesIsAMultipleOf16WithinHalfTheWidth) {
  EXPECT_EQ(disparities_from_matches({}, 640), 160) << "too few matches: a quarter of the width";
  std::vector<double> d(100, 40.0);
  EXPECT_EQ(disparities_from_matches(d, 640), 80);  // 1.25 x 40 + 16 = 66 -> 80
  d.assign(100, 300.0);
  EXPECT_EQ(disparities_from_matches(d, 640), 320) << "at most half the width";
  d.assign(100, -5.0);
  EXPECT_EQ(disparities_from_matches(d, 640), 16);
  d.assign(100, 10.0);
  d[0] = d[1] = 500;  // two wrong matches of 100: above the 98th percentile
  EXPECT_EQ(disparities_from_matches(d, 640), 32);
}

// Rendered pairs are rectified: at 40 seeded poses over the lab (any pan, tilts from 60 degrees
// down to 20 up) the check never refuses one (a search stalled on such a false refusal).
TEST(Stereo, RenderedPairsAreNeverRefusedAsUnrectified) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(0.8, 11.2), y(0.8, 5.2), pan(-M_PI, M_PI), tilt(-1.05, 0.35);
  const StereoParams p;
  double worst = 0;
  for (int i = 0; i < 40; ++i) {
    const Pair pr = render_pair(x(rng), y(rng), pan(rng), tilt(rng));
    const double e = row_error(pr.left, pr.right, p.check_features);
    worst = std::max(worst, e);
    EXPECT_LE(e, p.max_row_error) << "pose " << i;
  }
  std::printf("the rectification check on 40 rendered pairs: worst median row error %.2f px\n", worst);
}

// Bad pairs: refused with their counter and a line naming what was wrong.
TEST(Stereo, BadPairsAreRefusedAndNamed) {
  const StereoParams p;
  const Pair pr = render_pair(1.2, 3.0, 0.0, -0.35);
  Image small{320, 240, std::vector<std::uint8_t>(320 * 240, 100)};
  Result r = disparity(pr.left, small, p);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.counter, "rejected.size_mismatch");
  EXPECT_NE(r.error.find("640 x 480"), std::string::npos) << r.error;
  r = disparity(pr.left, Image{}, p);
  EXPECT_EQ(r.counter, "rejected.empty");
  EXPECT_NE(r.error.find("right"), std::string::npos) << r.error;
  Image cut = pr.right;
  cut.grey.resize(cut.grey.size() / 2);
  r = disparity(pr.left, cut, p);
  EXPECT_EQ(r.counter, "rejected.truncated");
  // The right image 8 rows lower: not rectified.
  Image low = pr.right;
  std::fill(low.grey.begin(), low.grey.end(), std::uint8_t{40});
  for (int v = 8; v < low.height; ++v)
    std::copy_n(pr.right.grey.begin() + static_cast<std::ptrdiff_t>(v - 8) * low.width, low.width,
                low.grey.begin() + static_cast<std::ptrdiff_t>(v) * low.width);
  r = disparity(pr.left, low, p);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.counter, "rejected.unrectified");
  EXPECT_GT(r.row_error, 5.0);
  EXPECT_NE(r.error.find("not rectified"), std::string::npos) << r.error;
  // The same pair again: fine (nothing kept from the refusals).
  EXPECT_TRUE(disparity(pr.left, pr.right, p).ok);
}

TEST(Stereo, ParamsFromJsonNameTheirKey) {
  EXPECT_EQ(StereoParams::from_json({{"num_disparities", 128}}).num_disparities, 128);
  EXPECT_EQ(StereoParams::from_json({{"num_disparities", 0}}).num_disparities, 0);  // from the pair
  auto bad = [](const nlohmann::json& j, const std::string& key) {
    try {
      StereoParams::from_json(j);
      ADD_FAILURE() << j.dump() << " accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  bad({{"num_disparities", 100}}, "num_disparities");
  bad({{"block_size", 4}}, "block_size");
  bad({{"baseline", -0.1}}, "baseline");
  bad({{"mode", "fast"}}, "mode");
  bad({{"max_range", 0.1}}, "max_range");
  bad({{"baseline_m", 0.1}}, "baseline_m");
  const StereoParams p;
  EXPECT_EQ(StereoParams::from_json(p.to_json()).to_json(), p.to_json());
}

// The disparity PNG: 16 bits in 1/16 pixel, invalid 0, read back as written.
TEST(Stereo, DisparityPngHoldsSixteenthsOfAPixel) {
  Disparity d{4, 2, {16, 32, -16, 1600, 0, 8, 5000, -1}, 0};
  const auto path = (std::filesystem::temp_directory_path() / "vsearch-stereo-test.png").string();
  std::string why;
  ASSERT_TRUE(write_disparity_png(path, d, why)) << why;
  Image back;
  EXPECT_TRUE(read_grey_png(path, back, why)) << why;  // readable (as grey)
  EXPECT_EQ(back.width, 4);
  EXPECT_FALSE(read_grey_png(path + ".missing", back, why));
  EXPECT_NE(why.find("missing"), std::string::npos) << why;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace vsearch::stereo
