// Writes the fuzz targets' seed corpora (tests/fuzz/corpus/<target>/): for fuzz_idl one valid
// sample of each type it decodes (its first byte the type's number), for fuzz_map_file a small
// map as .bt and .ot, for fuzz_mcap small recordings (plain, zstd, and one cut mid-chunk), for
// fuzz_json the robot description, a scene and a config. Run once when a target's input format
// changes: build/tests/fuzz_make_seeds tests/fuzz/corpus DEPLOY_DIR
#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/convert_target.hpp"
#include "vsearch/record/mcap.hpp"
#include "vsearch/record/raw_type.hpp"
#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include <vsearch/msg/commonPubSubTypes.h>
#include <vsearch/msg/missionPubSubTypes.h>
#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/recognitionPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

namespace fs = std::filesystem;
using namespace vsearch;
using Bytes = std::vector<std::uint8_t>;

namespace {

void write(const fs::path& p, std::uint8_t first, const Bytes& rest) {
  std::ofstream out(p, std::ios::binary);
  out.put(static_cast<char>(first));
  out.write(reinterpret_cast<const char*>(rest.data()), static_cast<std::streamsize>(rest.size()));
}
Bytes read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
template <typename PubSubT>
void sample(const fs::path& dir, std::uint8_t which, const typename PubSubT::type& m) {
  std::string name = PubSubT().getName();  // vsearch::msg::RobotState -> RobotState
  name = name.substr(name.rfind(':') + 1);
  write(dir / (std::to_string(which) + "_" + name), which, record::encode<PubSubT>(m));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: fuzz_make_seeds CORPUS_DIR DEPLOY_DIR\n";
    return 2;
  }
  const fs::path corpus = argv[1], deploy = argv[2];
  for (const char* t : {"fuzz_idl", "fuzz_map_file", "fuzz_mcap", "fuzz_json"}) fs::create_directories(corpus / t);

  // A small map: a wall seen from the origin.
  world::OccupancyMap map;
  std::vector<Eigen::Vector3f> wall;
  for (float y = -0.5f; y <= 0.5f; y += 0.05f)
    for (float z = 0.f; z <= 0.5f; z += 0.05f) wall.emplace_back(1.5f, y, z);
  const world::MapDelta delta = map.insert_cloud({0, 0, 0.3}, wall, 3.0);
  const fs::path tmp = fs::temp_directory_path();
  map.save_bt((tmp / "seed.bt").string());
  map.save_ot((tmp / "seed.ot").string());
  write(corpus / "fuzz_map_file" / "map_bt", 0, read(tmp / "seed.bt"));
  write(corpus / "fuzz_map_file" / "map_ot", 1, read(tmp / "seed.ot"));

  const fs::path idl = corpus / "fuzz_idl";
  msg::RobotState s;
  s.head_height(1.4);
  s.body().x(1);
  sample<msg::RobotStatePubSubType>(idl, 0, s);
  msg::RobotCommand c;
  c.command_id(3);
  msg::Pose2D p;
  p.x(1);
  c.body_path({p, p});
  sample<msg::RobotCommandPubSubType>(idl, 1, c);
  msg::CommandResult r;
  r.reached(true);
  r.reason("ok");
  sample<msg::CommandResultPubSubType>(idl, 2, r);
  msg::DepthCloud cloud;
  cloud.sensor_pose(bus::to_msg(Eigen::Isometry3d::Identity()));
  cloud.xyz({1, 2, 3, 4, 5, 6});
  cloud.max_range(5);
  sample<msg::DepthCloudPubSubType>(idl, 3, cloud);
  msg::CameraImage im;
  im.width(2);
  im.height(2);
  im.left({1, 2, 3, 4});
  im.depth({1, 1, 1, 1});
  im.encoding("mono8");
  sample<msg::CameraImagePubSubType>(idl, 4, im);
  sample<msg::MapDeltaPubSubType>(idl, 5, bus::to_msg(delta));
  sample<msg::MapSnapshotPubSubType>(idl, 6, bus::to_snapshot(map));
  sample<msg::Grid2DPubSubType>(idl, 7, bus::to_msg(world::project_obstacles(world::DenseView::of_known(map), 0.05, 1.5), msg::GRID_OBSTACLES));
  msg::MapInfo info;
  info.view_id(1);
  sample<msg::MapInfoPubSubType>(idl, 8, info);
  probability::ProbabilityGrid g;
  g.nx = g.ny = g.nz = 2;
  g.resolution = 0.1;
  g.p.assign(8, 0.125);
  sample<msg::TargetProbabilityPubSubType>(idl, 9, bus::to_msg(g));
  msg::TargetBelief b;
  b.confidence(0.5);
  sample<msg::TargetBeliefPubSubType>(idl, 10, b);
  msg::CandidateSet cs;
  cs.candidates({msg::Candidate()});
  sample<msg::CandidateSetPubSubType>(idl, 11, cs);
  msg::RatingJob job;
  job.candidates({msg::SensorConfiguration(), msg::SensorConfiguration()});
  sample<msg::RatingJobPubSubType>(idl, 12, job);
  msg::RatingResult rr;
  rr.ratings({msg::CandidateRating()});
  sample<msg::RatingResultPubSubType>(idl, 13, rr);
  msg::WorkerHeartbeat hb;
  hb.worker_id("w1");
  sample<msg::WorkerHeartbeatPubSubType>(idl, 14, hb);
  msg::NextView nv;
  nv.path({p});
  sample<msg::NextViewPubSubType>(idl, 15, nv);
  msg::ViewReached vr;
  vr.reached(true);
  sample<msg::ViewReachedPubSubType>(idl, 16, vr);
  msg::Detections d;
  d.poses({msg::ObjectPose()});
  sample<msg::DetectionsPubSubType>(idl, 17, d);
  msg::ServiceRequest req;
  req.service("map_server");
  req.operation("stats");
  req.body_json("{}");
  sample<msg::ServiceRequestPubSubType>(idl, 18, req);
  msg::ServiceStatus st;
  st.service("planner");
  msg::Counter counter;
  counter.name("processed");
  st.counters({counter});
  sample<msg::ServiceStatusPubSubType>(idl, 19, st);

  for (const std::string compression : {"", "zstd"}) {
    const fs::path f = tmp / ("seed" + compression + ".mcap");
    {
      record::McapWriter::Options o;
      o.chunk_size = 200;
      o.compression = compression;
      record::McapWriter w(f.string(), o);
      const auto sc = w.add_schema("vsearch::msg::MapInfo", "omgidl", "struct MapInfo { long x; };");
      const auto ch = w.add_channel(sc, "map/info", "cdr", {{"qos_profile", "stream"}});
      for (std::uint32_t i = 0; i < 12; ++i) w.write({ch, i, 1000 + i, 1000 + i, record::encode<msg::MapInfoPubSubType>(info)});
      w.add_metadata({"vsearch.mission", {{"file", "mission.json"}}});
    }
    const Bytes bytes = read(f);
    std::ofstream(corpus / "fuzz_mcap" / ("whole" + compression + ".mcap"), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    std::ofstream(corpus / "fuzz_mcap" / ("cut" + compression + ".mcap"), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size() * 2 / 3));
  }

  write(corpus / "fuzz_json" / "robot_hrp2", 0, read(deploy / "robots" / "hrp2.json"));
  write(corpus / "fuzz_json" / "scene_small_room", 1, read(deploy / "scenes" / "small_room.json"));
  const std::string config = R"({"a": 1.5, "b": 3, "c": 18446744073709551615, "d": true, "e": "x", "f": [1, 2]})";
  write(corpus / "fuzz_json" / "config", 2, Bytes(config.begin(), config.end()));
  std::cout << "seeds written to " << corpus.string() << std::endl;
  return 0;
}
