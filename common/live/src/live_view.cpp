// The live view (see live_view.hpp): raw channels from the topic tap, derived channels from
// typed readers, as Foxglove's JSON schemas (foxglove.Grid, foxglove.RawImage, ...; bytes in
// base64, times as {sec, nsec}).
#include "vsearch/live/live_view.hpp"

#include "vsearch/bus/topics.hpp"
#include "vsearch/core/base64.hpp"
#include "vsearch/core/geometry.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/record/schemas.hpp"
#include "vsearch/record/topic_tap.hpp"
#include "vsearch/report/heat_map.hpp"

#include <vsearch/msg/missionPubSubTypes.h>
#include <vsearch/msg/planningPubSubTypes.h>
#include <vsearch/msg/robotPubSubTypes.h>
#include <vsearch/msg/world_mapPubSubTypes.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <vector>

namespace vsearch::live {

using nlohmann::json;

namespace {

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}
json stamp(std::uint64_t ns) { return {{"sec", ns / 1000000000ull}, {"nsec", ns % 1000000000ull}}; }
std::uint64_t ns_of(const msg::Time& t) { return static_cast<std::uint64_t>(t.sec()) * 1000000000ull + t.nanosec(); }

json vec3(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
// Yaw about z then pitch about the new y (+ pitch: nose down, as a tilt of -pitch).
json quat(double yaw, double pitch = 0.0) {
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2), cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  return {{"x", -sy * sp}, {"y", cy * sp}, {"z", sy * cp}, {"w", cy * cp}};
}
json pose(double x, double y, double z, double yaw = 0.0, double pitch = 0.0) {
  return {{"position", vec3(x, y, z)}, {"orientation", quat(yaw, pitch)}};
}
json color(double r, double g, double b, double a = 1.0) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

// --- The JSON schemas of the derived channels (Foxglove's message schemas, the fields we send).
json obj(json props) { return {{"type", "object"}, {"properties", std::move(props)}}; }
json num() { return {{"type", "number"}}; }
json integer() { return {{"type", "integer"}}; }
json str() { return {{"type", "string"}}; }
json arr(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
json bytes() { return {{"type", "string"}, {"contentEncoding", "base64"}}; }
json time_s() { return obj({{"sec", integer()}, {"nsec", integer()}}); }
json vec3_s() { return obj({{"x", num()}, {"y", num()}, {"z", num()}}); }
json pose_s() { return obj({{"position", vec3_s()}, {"orientation", obj({{"x", num()}, {"y", num()}, {"z", num()}, {"w", num()}})}}); }
json color_s() { return obj({{"r", num()}, {"g", num()}, {"b", num()}, {"a", num()}}); }

constexpr std::size_t kProgressLatch = 100000;

json schema_of(const std::string& name) {
  json s;
  if (name == "foxglove.PoseInFrame") {
    s = obj({{"timestamp", time_s()}, {"frame_id", str()}, {"pose", pose_s()}});
  } else if (name == "foxglove.PosesInFrame") {
    s = obj({{"timestamp", time_s()}, {"frame_id", str()}, {"poses", arr(pose_s())}});
  } else if (name == "foxglove.Grid") {
    s = obj({{"timestamp", time_s()}, {"frame_id", str()}, {"pose", pose_s()}, {"column_count", integer()},
             {"cell_size", obj({{"x", num()}, {"y", num()}})}, {"row_stride", integer()}, {"cell_stride", integer()},
             {"fields", arr(obj({{"name", str()}, {"offset", integer()}, {"type", integer()}}))}, {"data", bytes()}});
  } else if (name == "foxglove.RawImage") {
    s = obj({{"timestamp", time_s()}, {"frame_id", str()}, {"width", integer()}, {"height", integer()},
             {"encoding", str()}, {"step", integer()}, {"data", bytes()}});
  } else if (name == "foxglove.SceneUpdate") {
    const json line = obj({{"type", integer()}, {"pose", pose_s()}, {"thickness", num()}, {"scale_invariant", {{"type", "boolean"}}},
                           {"points", arr(vec3_s())}, {"color", color_s()}, {"colors", arr(color_s())}, {"indices", arr(integer())}});
    const json shape = obj({{"pose", pose_s()}, {"size", vec3_s()}, {"color", color_s()}});
    const json text = obj({{"pose", pose_s()}, {"billboard", {{"type", "boolean"}}}, {"font_size", num()},
                           {"scale_invariant", {{"type", "boolean"}}}, {"color", color_s()}, {"text", str()}});
    const json entity = obj({{"timestamp", time_s()}, {"frame_id", str()}, {"id", str()}, {"lifetime", time_s()},
                             {"frame_locked", {{"type", "boolean"}}}, {"metadata", arr(obj({{"key", str()}, {"value", str()}}))},
                             {"arrows", arr(obj({}))}, {"cubes", arr(shape)}, {"spheres", arr(shape)},
                             {"cylinders", arr(obj({}))}, {"lines", arr(line)}, {"triangles", arr(obj({}))},
                             {"texts", arr(text)}, {"models", arr(obj({}))}});
    s = obj({{"deletions", arr(obj({{"timestamp", time_s()}, {"type", integer()}, {"id", str()}}))}, {"entities", arr(entity)}});
  } else {  // vsearch.Progress
    s = obj({{"view", integer()}, {"unknown_percent", num()}, {"observable_unknown_percent", num()}, {"distance_m", num()},
             {"decision_ms", num()}, {"revealed", integer()}, {"reachable_cells", integer()}, {"map_version", integer()},
             {"sim_time", num()}, {"refused", integer()}, {"stalls", integer()}, {"state", str()}, {"reason", str()}});
  }
  s["title"] = name;
  return s;
}

json entity(std::uint64_t t, const std::string& id) {
  return {{"timestamp", stamp(t)}, {"frame_id", "world"}, {"id", id}, {"lifetime", {{"sec", 0}, {"nsec", 0}}},
          {"frame_locked", false}, {"metadata", json::array()}, {"arrows", json::array()}, {"cubes", json::array()},
          {"spheres", json::array()}, {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()}, {"models", json::array()}};
}

// A grid of one field: Foxglove's NumericType 1 = UINT8, 7 = FLOAT32.
json grid(std::uint64_t t, double x0, double y0, double res, int nx, int ny, const std::string& field, int type,
          int cell_bytes, const void* data) {
  return {{"timestamp", stamp(t)},
          {"frame_id", "world"},
          {"pose", pose(x0, y0, 0.0)},
          {"column_count", nx},
          {"cell_size", {{"x", res}, {"y", res}}},
          {"row_stride", nx * cell_bytes},
          {"cell_stride", cell_bytes},
          {"fields", {{{"name", field}, {"offset", 0}, {"type", type}}}},
          {"data", core::base64_encode(data, static_cast<std::size_t>(nx) * ny * cell_bytes)}};
}

// An rgb8 image of a grid, north up (row 0 is the grid's last row).
json image(std::uint64_t t, const cv::Mat& bgr_grid_rows) {
  cv::Mat flipped, rgb;
  cv::flip(bgr_grid_rows, flipped, 0);
  cv::cvtColor(flipped, rgb, cv::COLOR_BGR2RGB);
  if (!rgb.isContinuous()) rgb = rgb.clone();
  return {{"timestamp", stamp(t)}, {"frame_id", "world"}, {"width", rgb.cols}, {"height", rgb.rows}, {"encoding", "rgb8"},
          {"step", rgb.cols * 3}, {"data", core::base64_encode(rgb.data, rgb.total() * 3)}};
}

// values (row y, column x) -> a heat picture (0: dark blue; the largest: red), scaled up so that
// small grids are seen.
cv::Mat heat(const std::vector<float>& values, int nx, int ny, float top) {
  cv::Mat v(ny, nx, CV_8UC1);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const float f = top > 0 ? values[static_cast<std::size_t>(y) * nx + x] / top : 0.0f;
      v.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::clamp(f, 0.0f, 1.0f) * 255.0f);
    }
  cv::Mat c;
  cv::applyColorMap(v, c, cv::COLORMAP_JET);
  const int scale = std::max(1, 480 / std::max(1, std::max(nx, ny)));
  if (scale > 1) cv::resize(c, c, cv::Size(nx * scale, ny * scale), 0, 0, cv::INTER_NEAREST);
  return c;
}

// A frustum's edges (line list) at depth d: apex to the four corners, and the far rectangle.
json frustum_points(double x, double y, double z, double pan, double tilt, double hfov, double vfov, double d) {
  const Eigen::Vector3d apex(x, y, z);
  Eigen::Vector3d c[4];
  int i = 0;
  for (double sv : {-1.0, 1.0})
    for (double sh : {-1.0, 1.0}) c[i++] = apex + d * core::line_of_sight(pan + sh * hfov / 2, tilt + sv * vfov / 2);
  json pts = json::array();
  auto add = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    pts.push_back(vec3(a.x(), a.y(), a.z()));
    pts.push_back(vec3(b.x(), b.y(), b.z()));
  };
  for (const auto& k : c) add(apex, k);
  add(c[0], c[1]);
  add(c[1], c[3]);
  add(c[3], c[2]);
  add(c[2], c[0]);
  return pts;
}

}  // namespace

struct LiveView::Impl {
  FoxgloveServer& server;
  core::RobotDescription robot;
  core::Counters counters;
  std::unique_ptr<record::TopicTap> tap;
  std::unique_ptr<bus::Participant> participant;

  mutable std::mutex mutex;  // guards everything below
  std::vector<std::pair<std::uint32_t, std::string>> raw_channel;  // tap index -> server channel (0: none), topic
  std::map<std::string, std::uint32_t> derived;
  std::map<std::string, std::uint64_t> sent;
  std::optional<msg::RobotState> robot_state;
  json path = json::array();
  struct View {
    double x, y, z, pan, tilt;
  };
  std::vector<View> views;
  std::optional<View> next_view;
  std::optional<Eigen::Vector3d> found;

  std::unique_ptr<bus::Reader<msg::RobotStatePubSubType>> state_in;
  std::unique_ptr<bus::Reader<msg::MissionProgressPubSubType>> progress_in;
  std::unique_ptr<bus::Reader<msg::NextViewPubSubType>> next_in;
  std::unique_ptr<bus::Reader<msg::Grid2DPubSubType>> grid_in;
  std::unique_ptr<bus::Reader<msg::VisibilityHeatPubSubType>> heat_in;
  std::unique_ptr<bus::Reader<msg::TargetProbabilityPubSubType>> target_in;
  std::unique_ptr<bus::Reader<msg::TargetBeliefPubSubType>> belief_in;

  Impl(FoxgloveServer& s, const core::RobotDescription& r) : server(s), robot(r) {}

  // Called with mutex held. Made even with nobody subscribed: the channel keeps its last one for
  // a client that comes later.
  void publish(const std::string& topic, std::uint64_t t, const json& j) {
    server.send(derived.at(topic), t, j.dump());
    ++sent[topic];
  }

  double head_z() const { return robot_state ? robot_state->head_height() : robot.visual_plane_height; }

  void scene(std::uint64_t t) {
    json body = entity(t, "robot");
    if (robot_state) {
      const auto& b = robot_state->body();
      const double floor = robot_state->head_height() - robot.visual_plane_height;
      body["cubes"].push_back({{"pose", pose(b.x(), b.y(), floor + robot.body_height / 2, b.yaw())},
                               {"size", vec3(2 * robot.half_length, 2 * robot.half_width, robot.body_height)},
                               {"color", color(0.2, 0.4, 0.9, 0.6)}});
      const double pan = b.yaw() + robot_state->head_pan(), tilt = robot_state->head_tilt();
      body["lines"].push_back({{"type", 2}, {"pose", pose(0, 0, 0)}, {"thickness", 0.02}, {"scale_invariant", false},
                               {"points", frustum_points(b.x(), b.y(), head_z(), pan, tilt, robot.hfov, robot.vfov, 1.0)},
                               {"color", color(0.1, 0.3, 1.0)}, {"colors", json::array()}, {"indices", json::array()}});
    }
    json taken = entity(t, "views");
    json pts = json::array();
    for (const auto& v : views)
      for (auto& p : frustum_points(v.x, v.y, v.z, v.pan, v.tilt, robot.hfov, robot.vfov, 0.6)) pts.push_back(std::move(p));
    taken["lines"].push_back({{"type", 2}, {"pose", pose(0, 0, 0)}, {"thickness", 0.01}, {"scale_invariant", false},
                              {"points", pts}, {"color", color(1.0, 0.6, 0.0, 0.8)}, {"colors", json::array()},
                              {"indices", json::array()}});
    for (std::size_t k = 0; k < views.size(); ++k)
      taken["texts"].push_back({{"pose", pose(views[k].x, views[k].y, views[k].z + 0.15)}, {"billboard", true},
                                {"font_size", 14}, {"scale_invariant", true}, {"color", color(1, 1, 1)},
                                {"text", std::to_string(k + 1)}});
    json next = entity(t, "next_view");
    if (next_view)
      next["lines"].push_back({{"type", 2}, {"pose", pose(0, 0, 0)}, {"thickness", 0.03}, {"scale_invariant", false},
                               {"points", frustum_points(next_view->x, next_view->y, next_view->z, next_view->pan,
                                                         next_view->tilt, robot.hfov, robot.vfov, 1.0)},
                               {"color", color(0.1, 0.9, 0.2)}, {"colors", json::array()}, {"indices", json::array()}});
    json target = entity(t, "found");
    if (found)
      target["spheres"].push_back({{"pose", pose(found->x(), found->y(), found->z())}, {"size", vec3(0.25, 0.25, 0.25)},
                                   {"color", color(1.0, 0.1, 0.8, 0.9)}});
    publish("/vsearch/scene", t, {{"deletions", json::array()}, {"entities", {body, taken, next, target}}});
  }

  void on_state(const msg::RobotState& s) {
    std::lock_guard<std::mutex> lock(mutex);
    const std::uint64_t t = ns_of(s.header().stamp());
    robot_state = s;
    const auto& b = s.body();
    const double floor = s.head_height() - robot.visual_plane_height;
    const json p = pose(b.x(), b.y(), floor, b.yaw());
    if (path.empty() || std::hypot(path.back()["position"]["x"].get<double>() - b.x(),
                                   path.back()["position"]["y"].get<double>() - b.y()) > 0.01)
      path.push_back(p);
    publish("/vsearch/robot", t, {{"timestamp", stamp(t)}, {"frame_id", "world"}, {"pose", p}});
    publish("/vsearch/camera", t,
            {{"timestamp", stamp(t)},
             {"frame_id", "world"},
             {"pose", pose(b.x(), b.y(), s.head_height(), b.yaw() + s.head_pan(), -s.head_tilt())}});
    publish("/vsearch/path", t, {{"timestamp", stamp(t)}, {"frame_id", "world"}, {"poses", path}});
    scene(t);
  }

  void on_progress(const msg::MissionProgress& p) {
    std::lock_guard<std::mutex> lock(mutex);
    const std::uint64_t t = ns_of(p.header().stamp());
    if (p.state() == "running") {
      const auto& c = p.config();
      views.push_back({c.x(), c.y(), head_z(), c.pan(), c.tilt()});
    }
    publish("/vsearch/progress", t,
            {{"view", p.view()},
             {"unknown_percent", p.unknown_percent()},
             {"observable_unknown_percent", p.observable_unknown_percent()},
             {"distance_m", p.distance_m()},
             {"decision_ms", p.decision_ms()},
             {"revealed", p.revealed()},
             {"reachable_cells", p.reachable_cells()},
             {"map_version", p.map_version()},
             {"sim_time", p.sim_time()},
             {"refused", p.refused()},
             {"stalls", p.stalls()},
             {"state", p.state()},
             {"reason", p.reason()}});
    scene(t);
  }

  void on_next(const msg::NextView& v) {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& c = v.config();
    next_view = View{c.x(), c.y(), head_z(), c.pan(), c.tilt()};
    scene(ns_of(v.header().stamp()));
  }

  void on_grid(const msg::Grid2D& g) {
    if (g.kind() != msg::GRID_OBSTACLES) return;
    const int nx = static_cast<int>(g.width()), ny = static_cast<int>(g.height());
    if (nx <= 0 || ny <= 0 || g.cells().size() != static_cast<std::size_t>(nx) * ny) {
      counters.add("rejected.bad_grid");
      return;
    }
    // Foxglove's gradient over one byte: free 0, unknown 50, occupied 100.
    std::vector<std::uint8_t> occupancy(g.cells().size());
    cv::Mat top(ny, nx, CV_8UC3);
    for (std::size_t i = 0; i < occupancy.size(); ++i) {
      const std::uint8_t c = g.cells()[i];
      occupancy[i] = c == 0 ? 0 : c == 1 ? 100 : 50;
      top.at<cv::Vec3b>(static_cast<int>(i / nx), static_cast<int>(i % nx)) =
          c == 0 ? cv::Vec3b(235, 235, 235) : c == 1 ? cv::Vec3b(40, 40, 40) : cv::Vec3b(150, 150, 150);
    }
    const int scale = std::max(1, 480 / std::max(nx, ny));
    if (scale > 1) cv::resize(top, top, cv::Size(nx * scale, ny * scale), 0, 0, cv::INTER_NEAREST);
    std::lock_guard<std::mutex> lock(mutex);
    const std::uint64_t t = ns_of(g.header().stamp());
    publish("/vsearch/map", t, grid(t, g.origin_x(), g.origin_y(), g.resolution(), nx, ny, "occupancy", 1, 1, occupancy.data()));
    publish("/vsearch/map_image", t, image(t, top));
  }

  void on_heat(const msg::VisibilityHeat& h) {
    const int nx = static_cast<int>(h.nx()), ny = static_cast<int>(h.ny());
    if (nx <= 0 || ny <= 0 || h.value().size() != static_cast<std::size_t>(nx) * ny) {
      counters.add("rejected.bad_heat");
      return;
    }
    std::lock_guard<std::mutex> lock(mutex);
    const std::uint64_t t = ns_of(h.header().stamp());
    publish("/vsearch/visibility", t,
            grid(t, h.origin_x(), h.origin_y(), h.resolution(), nx, ny, "visibility", 7, 4, h.value().data()));
    publish("/vsearch/visibility_image", t, image(t, heat(h.value(), nx, ny, h.max())));
  }

  void on_target(const msg::TargetProbability& p) {
    const int nx = static_cast<int>(p.nx()), ny = static_cast<int>(p.ny()), nz = static_cast<int>(p.nz());
    if (nx <= 0 || ny <= 0 || nz <= 0 || p.p().size() != static_cast<std::size_t>(nx) * ny * nz) {
      counters.add("rejected.bad_target_probability");
      return;
    }
    // Max over height, as the report's target probability pictures.
    const std::vector<float> top =
        report::column_max(p.origin_x(), p.origin_y(), p.resolution(), nx, ny, nz, p.p()).values;
    const float peak = *std::max_element(top.begin(), top.end());
    std::lock_guard<std::mutex> lock(mutex);
    const std::uint64_t t = ns_of(p.header().stamp());
    publish("/vsearch/target_probability", t,
            grid(t, p.origin_x(), p.origin_y(), p.resolution(), nx, ny, "probability", 7, 4, top.data()));
    publish("/vsearch/target_probability_image", t, image(t, heat(top, nx, ny, peak)));
  }

  void on_belief(const msg::TargetBelief& b) {
    if (!b.detected() || !b.has_position()) return;
    std::lock_guard<std::mutex> lock(mutex);
    found = Eigen::Vector3d(b.best_x(), b.best_y(), b.best_z());
    scene(ns_of(b.header().stamp()));
  }

  void on_raw(std::size_t index, std::uint64_t t, std::vector<std::uint8_t>&& bytes) {
    std::uint32_t id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (index < raw_channel.size()) id = raw_channel[index].first;
      if (id == 0) return;
      ++sent[raw_channel[index].second];
    }
    server.send(id, t ? t : now_ns(), bytes.data(), bytes.size());
  }
};

LiveView::LiveView(const bus::BusOptions& bus, FoxgloveServer& server, const core::RobotDescription& robot)
    : impl_(std::make_unique<Impl>(server, robot)) {
  Impl* impl = impl_.get();
  // Each keeps its last message (the progress: all of it, for a plot of the whole mission).
  for (const auto& d : kDerived)
    impl->derived[d.topic] = server.add_channel({d.topic, "json", d.schema_name, schema_of(d.schema_name).dump(), "jsonschema"},
                                                std::string(d.topic) == "/vsearch/progress" ? kProgressLatch : 1);
  bus::BusOptions tap_bus = bus;
  tap_bus.name += "-tap";
  impl->tap = std::make_unique<record::TopicTap>(
      tap_bus, std::vector<std::string>{},
      [impl](std::size_t i, std::uint64_t t, std::vector<std::uint8_t>&& b) { impl->on_raw(i, t, std::move(b)); });
  impl->participant = std::make_unique<bus::Participant>(bus);
  auto& p = *impl->participant;
  impl->state_in = p.reader<msg::RobotStatePubSubType>(bus::kRobotState, [impl](const msg::RobotState& s) { impl->on_state(s); });
  impl->progress_in =
      p.reader<msg::MissionProgressPubSubType>(bus::kMissionProgress, [impl](const msg::MissionProgress& m) { impl->on_progress(m); });
  impl->next_in = p.reader<msg::NextViewPubSubType>(bus::kNextView, [impl](const msg::NextView& v) { impl->on_next(v); });
  impl->grid_in = p.reader<msg::Grid2DPubSubType>(bus::kMapGrid2D, [impl](const msg::Grid2D& g) { impl->on_grid(g); });
  impl->heat_in = p.reader<msg::VisibilityHeatPubSubType>(bus::kVisibilityHeat, [impl](const msg::VisibilityHeat& h) { impl->on_heat(h); });
  impl->target_in = p.reader<msg::TargetProbabilityPubSubType>(bus::kTargetProbability,
                                                              [impl](const msg::TargetProbability& t) { impl->on_target(t); });
  impl->belief_in = p.reader<msg::TargetBeliefPubSubType>(bus::kTargetBelief, [impl](const msg::TargetBelief& b) { impl->on_belief(b); });
}

LiveView::~LiveView() {
  impl_->tap->close();
  impl_->state_in.reset();
  impl_->progress_in.reset();
  impl_->next_in.reset();
  impl_->grid_in.reset();
  impl_->heat_in.reset();
  impl_->target_in.reset();
  impl_->belief_in.reset();
}

void LiveView::poll() {
  impl_->tap->poll([this](const record::TappedTopic& t, std::size_t index) {
    std::uint32_t id = 0;
    // vsearch's types carry the IDL; a topic of a type we have no schema for is not served.
    // A transient-local topic keeps what DDS keeps for a late joiner (bus/topics.hpp's profiles).
    const std::size_t latch = t.durability != "transient_local" ? 0
                              : t.qos_profile == "delta"        ? static_cast<std::size_t>(bus::kDeltaHistory)
                              : t.qos_profile == "status"       ? 64
                                                                : 1;
    if (record::is_idl_type(t.type))
      id = impl_->server.add_channel({t.topic, "cdr", t.type, record::idl_text(), "omgidl"}, latch);
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->raw_channel.size() <= index) impl_->raw_channel.resize(index + 1);
    impl_->raw_channel[index] = {id, t.topic};
  });
}

std::map<std::string, std::uint64_t> LiveView::sent() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->sent;
}

core::Counters& LiveView::counters() { return impl_->counters; }

}  // namespace vsearch::live
