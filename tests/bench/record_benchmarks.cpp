// Recording benchmarks, zstd chunks beside plain ones in the same run (the recorder's default is
// zstd): what a mission's bytes cost to write and to read back checked.
//   BM_McapWrite/plain|zstd|zstd_level1  McapWriter (zstd: level 3, the recorder's): 8 views of the lab, each a 320x240 depth cloud and a
//                            640x480 camera image with depth, as CDR (what sensor/cloud and
//                            sensor/image carry); bytes/s of payload, file size per view
//   BM_McapRead/plain|zstd   read_mcap of that file: every record, CRC and index checked
#include "vsearch/bus/convert.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/record/mcap.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/image_camera.hpp"
#include "vsearch/sim/scene.hpp"

#include <vsearch/msg/sensingPubSubTypes.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace {

struct Payloads {
  std::vector<std::vector<std::uint8_t>> clouds, images;
  std::size_t bytes = 0;
};

const Payloads& payloads() {
  static const Payloads p = [] {
    Payloads out;
    const auto scene = vsearch::sim::Scene::load(VSEARCH_DEPLOY_DIR "/scenes/lab.json");
    const auto start = scene.robot_start();
    vsearch::sim::DepthCameraParams depth_cam;
    vsearch::sim::ImageCameraParams image_cam;
    for (int k = 0; k < 8; ++k) {
      const double pan = (k * 45.0) * M_PI / 180.0;
      const auto pose = vsearch::core::sensor_pose({start.x, start.y, start.yaw + pan, -0.25}, 1.4);
      const auto f = vsearch::sim::render_depth(scene, pose, depth_cam, static_cast<std::uint64_t>(k));
      vsearch::msg::DepthCloud c;
      c.view_id(static_cast<std::uint64_t>(k));
      c.sensor_pose(vsearch::bus::to_msg(pose));
      std::vector<float> xyz;
      for (const auto& q : f.points) xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
      c.xyz(xyz);
      out.clouds.push_back(vsearch::record::encode<vsearch::msg::DepthCloudPubSubType>(c));
      const auto im = vsearch::sim::render_image(scene, pose, image_cam, std::nullopt, nullptr, static_cast<std::uint64_t>(k));
      vsearch::msg::CameraImage m;
      m.view_id(static_cast<std::uint64_t>(k));
      m.width(im.camera.width);
      m.height(im.camera.height);
      m.encoding("mono8");
      m.left(im.grey);
      m.depth(im.depth);
      out.images.push_back(vsearch::record::encode<vsearch::msg::CameraImagePubSubType>(m));
      out.bytes += out.clouds.back().size() + out.images.back().size();
    }
    return out;
  }();
  return p;
}

std::string write_file(const std::string& compression) {
  const Payloads& p = payloads();
  const std::string path = (std::filesystem::temp_directory_path() / ("vsearch_bench_" + compression + ".mcap")).string();
  vsearch::record::McapWriter::Options o;
  o.compression = compression == "plain" ? "" : "zstd";
  if (compression == "zstd1") o.compression_level = 1;
  vsearch::record::McapWriter w(path, o);
  const auto s = w.add_schema("vsearch::msg::DepthCloud", "omgidl", "struct DepthCloud {};");
  const auto si = w.add_schema("vsearch::msg::CameraImage", "omgidl", "struct CameraImage {};");
  const auto cc = w.add_channel(s, "sensor/cloud", "cdr", {});
  const auto ci = w.add_channel(si, "sensor/image", "cdr", {});
  std::uint32_t seq = 0;
  for (std::size_t k = 0; k < p.clouds.size(); ++k) {
    const std::uint64_t t = 1700000000000000000ull + k * 1000000000ull;
    w.write({cc, ++seq, t, t, p.clouds[k]});
    w.write({ci, ++seq, t + 1, t + 1, p.images[k]});
  }
  w.close();
  return path;
}

void BM_McapWrite(benchmark::State& state, const std::string& compression) {
  const Payloads& p = payloads();
  std::string path;
  for (auto _ : state) path = write_file(compression);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * p.bytes));
  state.counters["file_MB_per_view"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6 / 8.0;
  state.counters["payload_MB_per_view"] = static_cast<double>(p.bytes) / 1e6 / 8.0;
  std::filesystem::remove(path);
}

void BM_McapRead(benchmark::State& state, const std::string& compression) {
  const Payloads& p = payloads();
  const std::string path = write_file(compression);
  for (auto _ : state) benchmark::DoNotOptimize(vsearch::record::read_mcap(path).messages.size());
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * p.bytes));
  std::filesystem::remove(path);
}

}  // namespace

BENCHMARK_CAPTURE(BM_McapWrite, plain, std::string("plain"))->Name("BM_McapWrite/plain")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McapWrite, zstd, std::string("zstd"))->Name("BM_McapWrite/zstd")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McapWrite, zstd1, std::string("zstd1"))->Name("BM_McapWrite/zstd_level1")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McapRead, plain, std::string("plain"))->Name("BM_McapRead/plain")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_McapRead, zstd, std::string("zstd"))->Name("BM_McapRead/zstd")->Unit(benchmark::kMillisecond);
