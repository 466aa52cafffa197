// Tests of build/bin/vsearch_model: --help, build + info on a synthetic face (a PGM written here,
// so the test needs no shared data) and on the real box photograph when the shared data is there,
// and the bad-input exits (code 2, the message naming the argument or the file).
#include "vsearch/recognition/object_model.hpp"

#include "tool_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>


namespace fs = std::filesystem;
namespace vr = vsearch::recognition;

namespace {

using vsearch::tool_test::Result;

Result run(const std::string& args) { return vsearch::tool_test::run(std::string(VSEARCH_BIN_DIR) + "/vsearch_model", args); }

fs::path temp_dir() { return vsearch::tool_test::temp_dir("vsearch_model_tool_test"); }

// A 320 x 200 binary PGM of random rectangles: a face with plenty of SIFT features.
fs::path write_face(const fs::path& dir) {
  const int w = 320, h = 200;
  std::vector<unsigned char> px(static_cast<std::size_t>(w * h), 128);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> grey(0, 255), x(0, w - 1), y(0, h - 1), len(4, 40);
  for (int k = 0; k < 150; ++k) {
    const int g = grey(rng), x0 = x(rng), y0 = y(rng), a = len(rng), b = len(rng);
    for (int yy = y0; yy < std::min(h, y0 + b); ++yy)
      for (int xx = x0; xx < std::min(w, x0 + a); ++xx) px[static_cast<std::size_t>(yy * w + xx)] = static_cast<unsigned char>(g);
  }
  const fs::path p = dir / "face.pgm";
  std::ofstream out(p, std::ios::binary);
  out << "P5\n" << w << " " << h << "\n255\n";
  out.write(reinterpret_cast<const char*>(px.data()), static_cast<std::streamsize>(px.size()));
  return p;
}

void expect_bad(const std::string& args, const std::string& named) {
  const Result r = run(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
  EXPECT_NE(r.out.find(named), std::string::npos) << "'" << args << "' does not name '" << named << "':\n" << r.out;
}

}  // namespace

TEST(ModelTool, Help) {
  for (const char* args : {"--help", "build --help", "info --help"}) {
    const Result r = run(args);
    EXPECT_EQ(r.code, 0) << args << "\n" << r.out;
    EXPECT_NE(r.out.find("usage"), std::string::npos) << r.out;
  }
  EXPECT_NE(run("build --help").out.find("--width"), std::string::npos);
}

TEST(ModelTool, BuildAndInfoOnSyntheticFace) {
  const fs::path dir = temp_dir();
  const fs::path face = write_face(dir);
  const fs::path out = dir / "crate.vsobj";
  const Result b = run("build --image " + face.string() + " --width 0.32 --depth 0.1 --name crate --out " + out.string());
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("features"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("Rmin"), std::string::npos) << b.out;
  const vr::ObjectModel m = vr::load_model(out.string());
  EXPECT_EQ(m.name, "crate");
  EXPECT_FLOAT_EQ(m.size.x(), 0.32f);
  EXPECT_FLOAT_EQ(m.size.y(), 0.20f);
  EXPECT_FLOAT_EQ(m.size.z(), 0.1f);
  EXPECT_NEAR(m.focal_px, 320.0 / std::tan(16.5 * M_PI / 180.0), 1e-3);  // the default camera
  EXPECT_NEAR(m.rmin, m.focal_px * 0.32 / 480, 1e-6);  // size is stored as float
  EXPECT_GT(m.features.size(), 20u);
  const Result i = run("info " + out.string());
  ASSERT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("crate"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find(std::to_string(m.features.size())), std::string::npos) << i.out;

  // Defaults: the name from the file, the output NAME.vsobj in the current folder.
  const Result d = run("build --image " + face.string() + " --width 0.32 --focal 500 --image-px 240 --out " +
                       (dir / "d.vsobj").string());
  ASSERT_EQ(d.code, 0) << d.out;
  const vr::ObjectModel md = vr::load_model((dir / "d.vsobj").string());
  EXPECT_EQ(md.name, "face");
  EXPECT_DOUBLE_EQ(md.focal_px, 500.0);
  EXPECT_NEAR(md.rmin, 500.0 * 0.32 / 240, 1e-6);
  fs::remove_all(dir);
}

TEST(ModelTool, BuildFromRealBox) {
  const std::string box = std::string(VSEARCH_DATA_DIR) + "/images/box.png";
  if (!fs::exists(box)) GTEST_SKIP() << "real data missing: " << box;
  const fs::path dir = temp_dir();
  const fs::path out = dir / "box.vsobj";
  const Result b = run("build --image " + box + " --width 0.20 --depth 0.07 --out " + out.string());
  ASSERT_EQ(b.code, 0) << b.out;
  const vr::ObjectModel m = vr::load_model(out.string());
  EXPECT_EQ(m.name, "box");
  EXPECT_EQ(m.model_width_px, 324);
  EXPECT_LT(m.rmin, m.rmax);
  std::cout << b.out;
  fs::remove_all(dir);
}

TEST(ModelTool, BadInputExitsWithTwoNamingTheProblem) {
  const fs::path dir = temp_dir();
  const fs::path face = write_face(dir);
  const std::string img = " --image " + face.string();
  expect_bad("", "command");
  expect_bad("frobnicate", "frobnicate");
  expect_bad("build --width 0.2", "--image");
  expect_bad("build" + img, "--width");
  expect_bad("build" + img + " --width -1", "--width");
  expect_bad("build" + img + " --width abc", "--width");
  expect_bad("build" + img + " --width 0.2 --depth -0.1", "--depth");
  expect_bad("build" + img + " --width 0.2 --focal 0", "--focal");
  expect_bad("build" + img + " --width 0.2 --image-px 0", "--image-px");
  expect_bad("build" + img + " --width 0.2 --bogus 1", "--bogus");
  expect_bad("build --image /nonexistent/vsearch/face.png --width 0.2", "/nonexistent/vsearch/face.png");
  expect_bad("build" + img + " --width 0.2 --out /nonexistent/vsearch/x.vsobj", "/nonexistent/vsearch/x.vsobj");
  {  // an image without any SIFT feature (uniform grey)
    const fs::path flat = dir / "flat.pgm";
    std::ofstream out(flat, std::ios::binary);
    out << "P5\n64 64\n255\n" << std::string(64 * 64, '\x80');
    out.close();
    expect_bad("build --image " + flat.string() + " --width 0.2", "no SIFT feature");
  }
  expect_bad("info", "FILE");
  expect_bad("info /nonexistent/vsearch/m.vsobj", "/nonexistent/vsearch/m.vsobj");
  expect_bad("info " + face.string(), "bad magic");  // not a model file
  fs::remove_all(dir);
}
