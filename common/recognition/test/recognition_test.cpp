// Tests of vsearch_recognition on real data (OpenCV's sample box photographs, in
// VSEARCH_DATA_DIR/images): the planar model and its range [Rmin, Rmax], the model file's round
// trip and its rejection of corrupt files, detection of the box in a cluttered scene, and no
// detection where the box is not (a part of the scene without it, synthetic clutter).
#include "vsearch/recognition/detect.hpp"
#include "vsearch/recognition/object_model.hpp"

#include "real_data.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace vr = vsearch::recognition;
namespace fs = std::filesystem;

namespace {

// Camera the range is derived for: 320 x 240 pixels, 60 degrees horizontal field of view, so
// focal = 160 / tan(30 deg) = 277.1 px; the image's smaller dimension is 240 px.
constexpr double kFocalPx = 277.0;
constexpr int kImagePx = 240;
constexpr double kBoxWidthM = 0.20;  // the box's photographed face, 324 px wide in box.png

using vsearch::recognition::testing::data_path;

const vr::ObjectModel& box_model() {
  static const vr::ObjectModel m =
      vr::build_planar_model(vr::load_image(data_path("box.png")), kBoxWidthM, "box", kFocalPx, kImagePx);
  return m;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("vsearch_recognition_test_" + std::to_string(::getpid()) + "_" + name);
}

std::vector<char> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<char>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

// load_model(p) throws std::runtime_error whose message contains the file's path and one of words.
void expect_load_fails(const fs::path& p, const std::vector<std::string>& words) {
  try {
    vr::load_model(p.string());
    ADD_FAILURE() << "load_model accepted " << p;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    const bool named = std::any_of(words.begin(), words.end(), [&](const std::string& w) {
      return msg.find(w) != std::string::npos;
    });
    EXPECT_TRUE(named) << "message does not name the problem: " << msg;
  }
}

vr::Image crop(const vr::Image& img, int x0, int y0, int w, int h) {
  vr::Image out;
  out.width = w;
  out.height = h;
  out.encoding = "mono8";
  out.data.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      out.data[static_cast<std::size_t>(y * w + x)] = img.data[static_cast<std::size_t>((y0 + y) * img.width + x0 + x)];
    }
  }
  return out;
}

// 512 x 384 mono8: random rectangles and discs of random grey levels over a random background.
vr::Image synthetic_clutter(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255), px(0, 511), py(0, 383), len(5, 80);
  vr::Image img;
  img.width = 512;
  img.height = 384;
  img.encoding = "mono8";
  img.data.assign(512 * 384, static_cast<std::uint8_t>(grey(rng)));
  const auto set = [&](int x, int y, int g) {
    if (x >= 0 && y >= 0 && x < 512 && y < 384) img.data[static_cast<std::size_t>(y * 512 + x)] = static_cast<std::uint8_t>(g);
  };
  for (int k = 0; k < 300; ++k) {
    const int g = grey(rng), cx = px(rng), cy = py(rng), a = len(rng), b = len(rng);
    if (k % 2 == 0) {
      for (int y = cy; y < cy + b; ++y)
        for (int x = cx; x < cx + a; ++x) set(x, y, g);
    } else {
      const int r = a / 2;
      for (int y = cy - r; y <= cy + r; ++y)
        for (int x = cx - r; x <= cx + r; ++x)
          if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) set(x, y, g);
    }
  }
  return img;
}

}  // namespace

// A model of synthetic clutter: the file-format tests need a model with features, not the real
// box, so they run without the shared data too.
const vr::ObjectModel& clutter_model() {
  static const vr::ObjectModel m = vr::build_planar_model(synthetic_clutter(7), 0.30, "clutter", kFocalPx, kImagePx);
  return m;
}

TEST(Recognition, PlanarModelFromRealImage) {
  VSEARCH_REQUIRE_BOX_DATA();
  const vr::ObjectModel& m = box_model();
  EXPECT_EQ(m.model_width_px, 324);
  EXPECT_EQ(m.model_height_px, 223);
  EXPECT_GT(m.features.size(), 100u);
  EXPECT_TRUE(std::isfinite(m.rmin) && std::isfinite(m.rmax));
  EXPECT_GT(m.rmin, 0.0);
  EXPECT_GT(m.rmax, 0.0);
  EXPECT_LT(m.rmin, m.rmax);
  EXPECT_NEAR(m.rmin, kFocalPx * kBoxWidthM / kImagePx, 1e-6);  // width is the largest side
  EXPECT_NEAR(m.size.y(), kBoxWidthM * 223 / 324, 1e-6);
  for (const auto& f : m.features) {
    EXPECT_GE(f.position.x(), 0.f);
    EXPECT_LE(f.position.x(), m.size.x());
    EXPECT_GE(f.position.y(), 0.f);
    EXPECT_LE(f.position.y(), m.size.y());
    EXPECT_EQ(f.position.z(), 0.f);
  }
  // Rmax recomputed from the header's rule: 10th percentile (lower nearest rank) of the metric
  // sizes of the features imaged at >= 3 px at rmin.
  const double s = kBoxWidthM / 324;
  std::vector<double> all, usable;
  for (const auto& f : m.features) {
    all.push_back(f.scale * s);
    if (f.scale * s * kFocalPx / m.rmin >= 3.0) usable.push_back(f.scale * s);
  }
  std::sort(all.begin(), all.end());
  std::sort(usable.begin(), usable.end());
  ASSERT_GT(usable.size(), 20u);
  const auto p10 = [](const std::vector<double>& v) {
    return v[static_cast<std::size_t>(std::floor(0.1 * static_cast<double>(v.size() - 1)))];
  };
  EXPECT_NEAR(m.rmax, kFocalPx * p10(usable) / 3.0, 1e-9);
  std::cout << "box model: " << m.features.size() << " features (" << usable.size() << " usable), rmin "
            << m.rmin << " m, rmax " << m.rmax << " m (over all features the 10th percentile, "
            << p10(all) / s << " px, would give " << kFocalPx * p10(all) / 3.0 << " m)\n";
  ::testing::Test::RecordProperty("features", static_cast<int>(m.features.size()));
}

TEST(Recognition, SaveLoadRoundTrip) {
  const vr::ObjectModel& m = clutter_model();
  const fs::path p = temp_file("roundtrip.vsobj");
  vr::save_model(m, p.string());
  const vr::ObjectModel l = vr::load_model(p.string());
  fs::remove(p);
  EXPECT_EQ(l.name, m.name);
  EXPECT_EQ(l.size, m.size);
  EXPECT_EQ(l.rmin, m.rmin);
  EXPECT_EQ(l.rmax, m.rmax);
  EXPECT_EQ(l.focal_px, m.focal_px);
  EXPECT_EQ(l.model_width_px, m.model_width_px);
  EXPECT_EQ(l.model_height_px, m.model_height_px);
  ASSERT_EQ(l.features.size(), m.features.size());
  for (std::size_t i = 0; i < m.features.size(); ++i) {
    EXPECT_EQ(l.features[i].position, m.features[i].position);
    EXPECT_EQ(l.features[i].scale, m.features[i].scale);
    EXPECT_EQ(l.features[i].descriptor, m.features[i].descriptor);
  }
}

TEST(Recognition, CorruptModelFilesThrow) {
  const fs::path good = temp_file("good.vsobj");
  vr::save_model(clutter_model(), good.string());
  const std::vector<char> bytes = read_bytes(good);
  fs::remove(good);
  ASSERT_GT(bytes.size(), 200u);
  const fs::path p = temp_file("bad.vsobj");

  // Truncated: inside the magic, the version, the header fields, the features, one byte short.
  for (std::size_t n : {std::size_t{0}, std::size_t{5}, std::size_t{10}, std::size_t{20}, std::size_t{40},
                        std::size_t{70}, bytes.size() / 2, bytes.size() - 1}) {
    SCOPED_TRACE("truncated to " + std::to_string(n) + " bytes");
    write_bytes(p, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n)));
    expect_load_fails(p, {"truncated", "beyond the file size"});
  }
  {  // trailing garbage
    std::vector<char> b = bytes;
    b.push_back('x');
    write_bytes(p, b);
    expect_load_fails(p, {"unexpected bytes"});
  }
  {  // bad magic
    std::vector<char> b = bytes;
    b[0] = 'X';
    write_bytes(p, b);
    expect_load_fails(p, {"magic"});
  }
  {  // wrong version
    std::vector<char> b = bytes;
    const std::uint32_t v = 2;
    std::memcpy(b.data() + 8, &v, 4);
    write_bytes(p, b);
    expect_load_fails(p, {"version"});
  }
  const std::size_t name_at = 12;
  const std::size_t after_name = name_at + 4 + clutter_model().name.size();
  const std::size_t count_at = after_name + 3 * 4 + 3 * 8 + 2 * 4;
  {  // huge name length
    std::vector<char> b = bytes;
    const std::uint32_t huge = 0xFFFFFFF0u;
    std::memcpy(b.data() + name_at, &huge, 4);
    write_bytes(p, b);
    expect_load_fails(p, {"name length"});
  }
  {  // huge feature count
    std::vector<char> b = bytes;
    std::uint32_t count = 0;
    std::memcpy(&count, b.data() + count_at, 4);
    ASSERT_EQ(count, clutter_model().features.size());  // the offset is right
    const std::uint32_t huge = 0x7FFFFFFFu;
    std::memcpy(b.data() + count_at, &huge, 4);
    write_bytes(p, b);
    expect_load_fails(p, {"feature count"});
  }
  {  // NaN rmin
    std::vector<char> b = bytes;
    const double nan = std::nan("");
    std::memcpy(b.data() + after_name + 3 * 4, &nan, 8);
    write_bytes(p, b);
    expect_load_fails(p, {"non-finite value in rmin"});
  }
  {  // NaN in a descriptor of the first feature
    std::vector<char> b = bytes;
    const float nan = std::nanf("");
    std::memcpy(b.data() + count_at + 4 + 4 * 4 + 10 * 4, &nan, 4);
    write_bytes(p, b);
    expect_load_fails(p, {"non-finite value in feature descriptor"});
  }
  fs::remove(p);
  expect_load_fails(p, {"cannot open"});
}

TEST(Recognition, DetectsBoxInClutteredScene) {
  VSEARCH_REQUIRE_BOX_DATA();
  const vr::Image scene = vr::load_image(data_path("box_in_scene.png"));
  ASSERT_EQ(scene.width, 512);
  ASSERT_EQ(scene.height, 384);
  const vr::PlanarDetection d = vr::detect_planar(box_model(), scene);
  std::cout << "box_in_scene: matches " << d.matches << ", inliers " << d.inliers << ", likelihood "
            << d.likelihood << ", corners";
  for (const auto& c : d.corners) std::cout << " (" << c.x() << ", " << c.y() << ")";
  std::cout << "\n";
  ::testing::Test::RecordProperty("matches", d.matches);
  ::testing::Test::RecordProperty("inliers", d.inliers);
  ASSERT_TRUE(d.found);
  EXPECT_GE(d.inliers, 20);
  EXPECT_GE(d.matches, d.inliers);
  EXPECT_GT(d.likelihood, 0.0);
  EXPECT_LE(d.likelihood, 1.0);
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const auto& a = d.corners[static_cast<std::size_t>(i)];
    EXPECT_GE(a.x(), 0.0);
    EXPECT_LE(a.x(), scene.width);
    EXPECT_GE(a.y(), 0.0);
    EXPECT_LE(a.y(), scene.height);
    const Eigen::Vector2d e1 = d.corners[static_cast<std::size_t>((i + 1) % 4)] - a;
    const Eigen::Vector2d e2 = d.corners[static_cast<std::size_t>((i + 2) % 4)] - d.corners[static_cast<std::size_t>((i + 1) % 4)];
    const double cross = e1.x() * e2.y() - e1.y() * e2.x();
    const int s = cross > 0 ? 1 : -1;
    if (i > 0) {
      EXPECT_EQ(s, sign) << "not convex at corner " << i;
    }
    sign = s;
  }
}

TEST(Recognition, NoDetectionInSceneRegionWithoutBox) {
  VSEARCH_REQUIRE_BOX_DATA();
  const vr::Image scene = vr::load_image(data_path("box_in_scene.png"));
  const vr::PlanarDetection d = vr::detect_planar(box_model(), scene);
  ASSERT_TRUE(d.found);
  double minx = 1e9, maxx = -1e9, miny = 1e9, maxy = -1e9;
  for (const auto& c : d.corners) {
    minx = std::min(minx, c.x());
    maxx = std::max(maxx, c.x());
    miny = std::min(miny, c.y());
    maxy = std::max(maxy, c.y());
  }
  // The largest strip of the scene beside the projected box's bounding box (5 px margin).
  struct Strip { int x0, y0, w, h; };
  const int lx = std::max(0, static_cast<int>(std::floor(minx)) - 5);
  const int rx = std::min(scene.width, static_cast<int>(std::ceil(maxx)) + 5);
  const int ty = std::max(0, static_cast<int>(std::floor(miny)) - 5);
  const int by = std::min(scene.height, static_cast<int>(std::ceil(maxy)) + 5);
  const Strip strips[] = {{0, 0, lx, scene.height},
                          {rx, 0, scene.width - rx, scene.height},
                          {0, 0, scene.width, ty},
                          {0, by, scene.width, scene.height - by}};
  const Strip* best = &strips[0];
  for (const Strip& s : strips) {
    if (static_cast<long>(s.w) * s.h > static_cast<long>(best->w) * best->h) best = &s;
  }
  ASSERT_GE(best->w, 100);
  ASSERT_GE(best->h, 100);
  const vr::Image region = crop(scene, best->x0, best->y0, best->w, best->h);
  const vr::PlanarDetection none = vr::detect_planar(box_model(), region);
  std::cout << "scene region " << best->x0 << "," << best->y0 << " " << best->w << "x" << best->h
            << " without the box: matches " << none.matches << ", inliers " << none.inliers << "\n";
  EXPECT_FALSE(none.found);
  EXPECT_EQ(none.likelihood, 0.0);
}

TEST(Recognition, NoDetectionInSyntheticClutter) {
  VSEARCH_REQUIRE_BOX_DATA();
  for (unsigned seed : {1u, 2u, 3u}) {
    const vr::PlanarDetection none = vr::detect_planar(box_model(), synthetic_clutter(seed));
    std::cout << "synthetic clutter seed " << seed << ": matches " << none.matches << ", inliers " << none.inliers
              << "\n";
    EXPECT_FALSE(none.found) << "seed " << seed;
    EXPECT_EQ(none.likelihood, 0.0);
  }
}

TEST(Recognition, BadImagesThrowNamingTheProblem) {
  const auto expect_invalid = [](const vr::Image& img, const std::string& word) {
    try {
      vr::check_image(img);
      ADD_FAILURE() << "accepted an image that should fail with '" << word << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  vr::Image ok{4, 3, "mono8", std::vector<std::uint8_t>(12, 7)};
  EXPECT_NO_THROW(vr::check_image(ok));
  vr::Image rgb{4, 3, "rgb8", std::vector<std::uint8_t>(36, 7)};
  EXPECT_NO_THROW(vr::check_image(rgb));

  vr::Image bad_enc = ok;
  bad_enc.encoding = "yuv422";
  expect_invalid(bad_enc, "encoding");
  vr::Image bad_size = ok;
  bad_size.data.resize(11);
  expect_invalid(bad_size, "data size");
  vr::Image bad_rgb = rgb;
  bad_rgb.data.resize(12);
  expect_invalid(bad_rgb, "data size");
  vr::Image zero = ok;
  zero.width = 0;
  zero.data.clear();
  expect_invalid(zero, "width/height");
  vr::Image huge = ok;
  huge.height = 9000;
  expect_invalid(huge, "width/height");

  // detect_planar and build_planar_model check first.
  vr::ObjectModel planar;
  planar.size = Eigen::Vector3f(0.2f, 0.1f, 0.f);
  planar.model_width_px = 10;
  planar.model_height_px = 5;
  EXPECT_THROW(vr::detect_planar(planar, bad_enc), std::invalid_argument);
  EXPECT_THROW(vr::detect_planar(vr::ObjectModel{}, ok), std::invalid_argument);  // not planar
  EXPECT_THROW(vr::build_planar_model(zero, 0.2, "x", kFocalPx, kImagePx), std::invalid_argument);
  EXPECT_THROW(vr::build_planar_model(ok, -1.0, "x", kFocalPx, kImagePx), std::invalid_argument);
  EXPECT_THROW(vr::load_image("/nonexistent/vsearch/none.png"), std::runtime_error);
  try {
    vr::load_image("/nonexistent/vsearch/none.png");
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/vsearch/none.png"), std::string::npos) << e.what();
  }
}
