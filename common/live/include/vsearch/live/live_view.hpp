// The live view of a mission: what a FoxgloveServer serves from a running vsearch system.
// - Every topic on the domain (record::TopicTap) as a channel of its CDR bytes with the IDL as
//   "omgidl" schema, as in mission.mcap: /robot/state, /map/grid2d, ...
// - Derived channels, JSON with Foxglove's own schemas, that Foxglove's panels draw without
//   configuration (kDerived below): the robot and camera poses, the path, a scene (the robot's
//   body, the frusta of the views taken and of the next view, the object where it was found), the
//   2D map as a grid and as an image, the visibility heat map and the target probability (max over
//   height) as grids and images, and the progress as plot-able numbers.
//
//   live::FoxgloveServer server(port, "vsearch");
//   live::LiveView view(bus::BusOptions::from(domain, "live"), server, robot);
//   while (!stop) { view.poll(); sleep(50 ms); }
#pragma once

#include "vsearch/bus/participant.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/live/foxglove_server.hpp"

#include <map>
#include <memory>
#include <string>

namespace vsearch::live {

// The derived channels' topics and schema names.
struct DerivedChannel {
  const char* topic;
  const char* schema_name;
};
inline constexpr DerivedChannel kDerived[] = {
    {"/vsearch/robot", "foxglove.PoseInFrame"},
    {"/vsearch/camera", "foxglove.PoseInFrame"},
    {"/vsearch/path", "foxglove.PosesInFrame"},
    {"/vsearch/scene", "foxglove.SceneUpdate"},
    {"/vsearch/map", "foxglove.Grid"},
    {"/vsearch/map_image", "foxglove.RawImage"},
    {"/vsearch/visibility", "foxglove.Grid"},
    {"/vsearch/visibility_image", "foxglove.RawImage"},
    {"/vsearch/target_probability", "foxglove.Grid"},
    {"/vsearch/target_probability_image", "foxglove.RawImage"},
    {"/vsearch/progress", "vsearch.Progress"},
};

class LiveView {
 public:
  // Its own participants (the tap's and the derived channels' readers) on bus's domain.
  LiveView(const bus::BusOptions& bus, FoxgloveServer& server, const core::RobotDescription& robot);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  // From one thread: channels for the topics discovered since the last call.
  void poll();
  // Messages sent per channel topic (derived and recorded alike).
  std::map<std::string, std::uint64_t> sent() const;
  // Samples of the derived channels' inputs that could not be drawn (counted, not fatal).
  core::Counters& counters();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsearch::live
