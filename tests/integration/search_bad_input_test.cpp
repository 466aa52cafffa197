// Component: the search's services refuse bad input with the reason, count it, and keep serving:
// the recognizer (domain 53) images of the wrong size or encoding, a depth of the wrong size,
// non-finite intrinsics; a corrupt model file at start (it exits naming the file) and on a "load"
// request (refused, the current model kept); the map server with the target probability
// (domain 54) a detection with a NaN pose or a likelihood out of [0, 1]. A good sample after
// the bad ones is processed.
#include "harness.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/recognition/object_model.hpp"

#include <vsearch/msg/recognitionPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;

// A model of random blobs: SIFT finds features in it, no real data needed.
std::string write_model(const std::filesystem::path& dir) {
  recognition::Image face{256, 192, "mono8", std::vector<std::uint8_t>(256 * 192, 128)};
  std::mt19937 rng(7);
  for (int k = 0; k < 60; ++k) {
    const int cx = static_cast<int>(rng() % 256), cy = static_cast<int>(rng() % 192), r = 3 + static_cast<int>(rng() % 12);
    const std::uint8_t g = static_cast<std::uint8_t>(rng() % 256);
    for (int y = std::max(0, cy - r); y < std::min(192, cy + r); ++y)
      for (int x = std::max(0, cx - r); x < std::min(256, cx + r); ++x) face.data[static_cast<std::size_t>(y) * 256 + x] = g;
  }
  const auto m = recognition::build_planar_model(face, 0.2, "blobs", 1080, 480);
  const std::string path = (dir / "blobs.vsmodel").string();
  recognition::save_model(m, path);
  return path;
}

msg::CameraImage image(std::uint64_t view, std::uint32_t w = 64, std::uint32_t h = 48) {
  msg::CameraImage m;
  m.view_id(view);
  m.sensor_pose(bus::to_msg(Eigen::Isometry3d(Eigen::Translation3d(1, 1, 1.4))));
  msg::CameraIntrinsics k;
  k.fx(100);
  k.fy(100);
  k.cx(w / 2.0);
  k.cy(h / 2.0);
  m.intrinsics(k);
  m.width(w);
  m.height(h);
  m.encoding("mono8");
  std::vector<std::uint8_t> grey(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < grey.size(); ++i) grey[i] = static_cast<std::uint8_t>((i * 37) % 251);
  m.left(grey);
  m.depth(std::vector<float>(static_cast<std::size_t>(w) * h, 2.0f));
  return m;
}

TEST(SearchBadInput, RecognizerRefusesBadImagesAndCorruptModels) {
  TempDir tmp("recognizer_bad");
  const std::string model = write_model(tmp.path);
  // A corrupt model at start: the recognizer cannot work; it exits naming the file.
  std::ofstream(tmp.path / "corrupt.vsmodel", std::ios::binary) << "VSOBJMDL\x01\x00\x00\x00garbage";
  const auto run = process::run_command({std::string(VSEARCH_BIN_DIR) + "/recognizer", "--object",
                                          (tmp.path / "corrupt.vsmodel").string(), "--domain", "53"},
                                         30s);
  EXPECT_EQ(run.status.code, 1) << run.output;
  EXPECT_NE(run.output.find("corrupt.vsmodel"), std::string::npos) << run.output;

  ServiceHarness h(53, tmp.path / "logs");
  h.start("recognizer", {"--object", model});
  std::mutex mutex;
  std::vector<msg::Detections> got;
  auto in = h.participant.reader<msg::DetectionsPubSubType>(bus::kDetections, [&](const msg::Detections& d) {
    std::lock_guard<std::mutex> lock(mutex);
    got.push_back(d);
  });
  auto out = h.participant.writer<msg::CameraImagePubSubType>(bus::kSensorImage);
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  ASSERT_TRUE(in->wait_for_matched(1, 10s));
  wait_matched(h, "recognizer", bus::kSensorImage.name);

  auto m = image(1);
  m.left().pop_back();  // 1 byte short
  out->write(m);
  m = image(2);
  m.encoding("yuv422");
  out->write(m);
  m = image(3);
  m.depth().resize(10);
  out->write(m);
  m = image(4);
  m.intrinsics().fx(std::numeric_limits<double>::quiet_NaN());
  out->write(m);
  m = image(5, 0, 48);
  out->write(m);
  out->write(image(6));  // good: a miss, with its frustum

  auto count = [&](const char* c) { return h.monitor.counter("recognizer", c); };
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return count("processed") == 1; }, 20s));
  EXPECT_EQ(count("rejected.bad_image_size"), 2u);
  EXPECT_EQ(count("rejected.bad_encoding"), 1u);
  EXPECT_EQ(count("rejected.bad_depth_size"), 1u);
  EXPECT_EQ(count("rejected.bad_intrinsics"), 1u);
  const std::string log = h.supervisor.read_log("recognizer");
  EXPECT_NE(log.find("view 1 rejected: left image has 3071 bytes"), std::string::npos) << log;
  EXPECT_NE(log.find("view 2 rejected: encoding 'yuv422'"), std::string::npos) << log;
  ASSERT_TRUE(process::Supervisor::wait_until([&] { std::lock_guard<std::mutex> l(mutex); return got.size() == 1; }, 10s));
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(got[0].view_id(), 6u);
    EXPECT_TRUE(got[0].poses().empty());
    EXPECT_GT(got[0].seen().max_range(), got[0].seen().min_range());
  }
  // A corrupt model on request: refused with the file's name, the current model kept.
  auto r = h.requester.call("recognizer", "load", nlohmann::json{{"path", (tmp.path / "corrupt.vsmodel").string()}}.dump(), 10s);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->error_code, 2);
  EXPECT_NE(r->message.find("corrupt.vsmodel"), std::string::npos) << r->message;
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return count("rejected.bad_model") == 1; }, 5s));
  out->write(image(7));
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return count("processed") == 2; }, 20s));
  EXPECT_TRUE(h.supervisor.running("recognizer"));
}

TEST(SearchBadInput, MapServerRefusesNonFiniteDetections) {
  TempDir tmp("belief_bad");
  ServiceHarness h(54, tmp.path / "logs");
  h.start("map_server", {"--bounds", "0,0,0,4,3,2.5", "--target-search", "--detector-range", "0.6,2.5,2.5"});
  std::mutex mutex;
  std::vector<msg::TargetBelief> beliefs;
  auto in = h.participant.reader<msg::TargetBeliefPubSubType>(bus::kTargetBelief, [&](const msg::TargetBelief& b) {
    std::lock_guard<std::mutex> lock(mutex);
    beliefs.push_back(b);
  });
  auto out = h.participant.writer<msg::DetectionsPubSubType>(bus::kDetections);
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  ASSERT_TRUE(in->wait_for_matched(1, 10s));
  wait_matched(h, "map_server", bus::kDetections.name);

  auto detections = [](std::uint64_t view, double x, double likelihood) {
    msg::Detections d;
    d.view_id(0);  // no cloud is integrated here: view 0 is ready at once
    d.object_id("box");
    (void)view;
    msg::Frustum f;
    Eigen::Isometry3d cam = Eigen::Isometry3d::Identity();
    cam.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical z along world +x
    cam.translation() = Eigen::Vector3d(0.5, 1.5, 1.4);
    f.sensor_pose(bus::to_msg(cam));
    f.h_fov(0.5);
    f.v_fov(0.4);
    f.min_range(0.6);
    f.max_range(2.5);
    d.seen(f);
    if (!std::isnan(likelihood) || std::isnan(x)) {
      msg::ObjectPose p;
      Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
      at.translation() = Eigen::Vector3d(x, 1.5, 0.8);
      p.pose(bus::to_msg(at));
      p.likelihood(likelihood);
      p.inliers(30);
      d.poses().push_back(p);
    }
    return d;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out->write(detections(1, nan, 0.99));  // a NaN position
  out->write(detections(2, 2.0, 1.5));   // a likelihood out of [0, 1]
  auto bad_frustum = detections(3, 2.0, 0.99);
  msg::Pose3D q = bad_frustum.seen().sensor_pose();
  q.qw(nan);
  bad_frustum.seen().sensor_pose(q);
  out->write(bad_frustum);
  out->write(detections(4, 2.0, 0.99));  // good: a detection at (2, 1.5, 0.8)
  auto count = [&](const char* c) { return h.monitor.counter("map_server", c); };
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return count("target.detections") == 1; }, 15s));
  EXPECT_EQ(count("rejected.bad_detections"), 3u);
  const std::string log = h.supervisor.read_log("map_server");
  EXPECT_NE(log.find("a detected position is not finite"), std::string::npos) << log;
  EXPECT_NE(log.find("a likelihood is not in [0, 1]"), std::string::npos) << log;
  ASSERT_TRUE(process::Supervisor::wait_until(
      [&] {
        std::lock_guard<std::mutex> l(mutex);
        return !beliefs.empty() && beliefs.back().detections() == 1;
      },
      10s));
  std::lock_guard<std::mutex> lock(mutex);
  const auto& b = beliefs.back();
  EXPECT_TRUE(b.detected());
  EXPECT_TRUE(b.has_position());
  EXPECT_NEAR(b.best_x(), 2.0, 1e-9);
  EXPECT_NEAR(b.best_z(), 0.8, 1e-9);
  EXPECT_GT(b.confidence(), 0.0);
  EXPECT_LE(b.confidence(), 1.0 + 1e-9);
  EXPECT_TRUE(h.supervisor.running("map_server"));
}

}  // namespace
}  // namespace vsearch::testing
