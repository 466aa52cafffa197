// libFuzzer target: the decoding and validation of every IDL type a service reads. The first
// byte picks the type, the rest is the serialized payload (CDR encapsulation header included),
// decoded as a Reader decodes it (bus::CheckedType, which refuses what fastcdr throws on), then,
// where it decodes, checked as the services check it: a robot state's fields
// (bus::check_state), a grid's geometry (update_obstacle_grid), a map delta and a snapshot's
// octree (from_msg / from_snapshot), a target probability grid, poses' finiteness. Refusals
// (false, an exception of the library's own) are fine; a crash, a sanitizer report or a hang is
// a bug. Seeds: tests/fuzz/corpus/fuzz_idl (every type, valid).
#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_map.hpp"
#include "vsearch/bus/convert_robot.hpp"
#include "vsearch/bus/convert_target.hpp"
#include "vsearch/bus/participant.hpp"

#include <vsearch/msg/commonPubSubTypes.h>
#include <vsearch/msg/missionPubSubTypes.h>
#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/recognitionPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/sensingPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <cstdint>
#include <cstring>
#include <optional>

namespace {

using namespace vsearch;

template <typename PubSubT>
bool decode(const std::uint8_t* data, std::size_t size, typename PubSubT::type& out) {
  static core::Counters counters;
  bus::CheckedType<PubSubT> type(&counters);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  return type.deserialize(&payload, &out);
}

template <typename PubSubT, typename Check>
void one(const std::uint8_t* data, std::size_t size, Check check) {
  typename PubSubT::type m;
  if (!decode<PubSubT>(data, size, m)) return;
  try {
    check(m);
  } catch (const std::exception&) {  // refused with a reason: what a service does with it
  }
}

const auto nothing = [](const auto&) {};

}  // namespace

// The types, in the order of tests/fuzz/make_seeds.cpp (the first byte of each seed).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t which = data[0] % 20;
  ++data;
  --size;
  switch (which) {
    case 0:
      one<msg::RobotStatePubSubType>(data, size, [](const msg::RobotState& s) {
        std::string why;
        bus::check_state(s, why);
      });
      break;
    case 1: one<msg::RobotCommandPubSubType>(data, size, nothing); break;
    case 2: one<msg::CommandResultPubSubType>(data, size, nothing); break;
    case 3:
      one<msg::DepthCloudPubSubType>(data, size, [](const msg::DepthCloud& c) {
        if (bus::valid_pose(c.sensor_pose())) (void)bus::from_msg(c.sensor_pose());
      });
      break;
    case 4:
      one<msg::CameraImagePubSubType>(data, size, [](const msg::CameraImage& c) { (void)bus::valid_pose(c.sensor_pose()); });
      break;
    case 5: one<msg::MapDeltaPubSubType>(data, size, [](const msg::MapDelta& d) { (void)bus::from_msg(d); }); break;
    case 6: one<msg::MapSnapshotPubSubType>(data, size, [](const msg::MapSnapshot& s) { (void)bus::from_snapshot(s); }); break;
    case 7:
      one<msg::Grid2DPubSubType>(data, size, [](const msg::Grid2D& g) {
        std::optional<world::Grid2D> grid;
        std::uint64_t version = 0;
        core::Counters counters;
        bus::update_obstacle_grid(g, grid, version, counters);
      });
      break;
    case 8: one<msg::MapInfoPubSubType>(data, size, nothing); break;
    case 9:
      one<msg::TargetProbabilityPubSubType>(data, size, [](const msg::TargetProbability& t) {
        const auto g = bus::from_msg(t);
        g.validate("fuzz");
      });
      break;
    case 10: one<msg::TargetBeliefPubSubType>(data, size, nothing); break;
    case 11: one<msg::CandidateSetPubSubType>(data, size, nothing); break;
    case 12: one<msg::RatingJobPubSubType>(data, size, nothing); break;
    case 13: one<msg::RatingResultPubSubType>(data, size, nothing); break;
    case 14: one<msg::WorkerHeartbeatPubSubType>(data, size, nothing); break;
    case 15: one<msg::NextViewPubSubType>(data, size, nothing); break;
    case 16: one<msg::ViewReachedPubSubType>(data, size, nothing); break;
    case 17: one<msg::DetectionsPubSubType>(data, size, nothing); break;
    case 18: one<msg::ServiceRequestPubSubType>(data, size, nothing); break;
    case 19: one<msg::ServiceStatusPubSubType>(data, size, nothing); break;
  }
  return 0;
}
