// The HRP-2 gateway and the mission's answer to refusals, with real services over DDS:
// - domain 51: next views the gateway must refuse (not finite, outside the map, tilt beyond the
//   head's limits, a goal no footprint path reaches) are refused with the reason and the counter,
//   and the gateway goes on to reach the next valid one;
// - domain 52: the planner's mission, the test standing in for the gateway: a refused next view
//   is counted and the planner sends the next candidate instead of stalling;
// - domain 57: a walk over floor the map has not seen free is looked at first (glances: depth
//   clouds the map server integrates, no views), then walked without a contact, and walked back;
// - domain 58: with no glance allowed the same walk is refused (rejected.unseen_way) and the robot
//   stays where it stood; the same goal again walks round the cell it was refused on.
#include "harness.hpp"

#include <vsearch/msg/planningPubSubTypes.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <deque>
#include <fstream>
#include <mutex>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;

std::string small_room() { return std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json"; }

msg::NextView next_view(std::uint64_t id, double x, double y, double pan_deg, double tilt_deg) {
  msg::NextView nv;
  nv.decision_id(id);
  msg::SensorConfiguration c;
  c.x(x);
  c.y(y);
  c.pan(pan_deg * M_PI / 180);
  c.tilt(tilt_deg * M_PI / 180);
  nv.config(c);
  return nv;
}

// Collects the samples of one topic.
template <typename PubSub, typename Msg>
struct Inbox {
  std::mutex m;
  std::deque<Msg> items;
  std::unique_ptr<bus::Reader<PubSub>> reader;
  Inbox(bus::Participant& p, const bus::TopicSpec& t) {
    reader = p.reader<PubSub>(t, [this](const Msg& x) {
      std::lock_guard<std::mutex> lock(m);
      items.push_back(x);
    });
  }
  std::optional<Msg> next(std::chrono::milliseconds timeout) {
    std::optional<Msg> out;
    process::Supervisor::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(m);
          if (items.empty()) return false;
          out = items.front();
          items.pop_front();
          return true;
        },
        timeout);
    return out;
  }
};

TEST(Gateway, RefusesBadNextViewsWithTheReasonAndGoesOn) {
  TempDir tmp("gateway");
  ServiceHarness h(51, tmp.path / "logs");
  h.start("sim_plant", {"--scene", small_room()});
  h.start("map_server", {});
  h.start("hrp2_gateway", {});
  auto out = h.participant.writer<msg::NextViewPubSubType>(bus::kNextView);
  Inbox<msg::ViewReachedPubSubType, msg::ViewReached> reached(h.participant, bus::kViewReached);
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  wait_matched(h, "hrp2_gateway", bus::kNextView.name);
  ASSERT_TRUE(out->wait_for_matched(1, 10s));
  ASSERT_TRUE(reached.reader->wait_for_matched(1, 10s));

  // The initial view, where the robot stands (1, 2): no map needed.
  out->write(next_view(1, 1.0, 2.0, 0, -20));
  auto r = reached.next(20s);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->reached()) << r->refusal_reason();
  EXPECT_EQ(r->view_id(), 1u);
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("map_server", "processed") >= 1; }, 10s));
  std::this_thread::sleep_for(300ms);  // the gateway's 2D map of version 1

  struct Bad {
    msg::NextView nv;
    const char* counter;
    const char* says;
  };
  const std::vector<Bad> bad = {
      {next_view(2, std::nan(""), 2.0, 0, 0), "rejected.nonfinite", "not finite"},
      {next_view(3, 1.0, 2.0, std::nan(""), 0), "rejected.nonfinite", "not finite"},
      {next_view(4, 100.0, 100.0, 0, 0), "rejected.outside_map", "outside the map"},
      {next_view(5, 1.0, 2.0, 0, 100), "rejected.head_limits", "tilt"},
      {next_view(6, 1.6, 2.0, 0, -95), "rejected.head_limits", "tilt"},
      {next_view(7, 3.2, 2.0, 0, 0), "rejected.unreachable", "no path"},  // on the table, seen from the start
  };
  for (const auto& b : bad) {
    out->write(b.nv);
    r = reached.next(20s);
    ASSERT_TRUE(r) << b.counter;
    EXPECT_EQ(r->decision_id(), b.nv.decision_id());
    EXPECT_FALSE(r->reached()) << b.counter;
    EXPECT_EQ(r->refusal_counter(), b.counter) << r->refusal_reason();
    EXPECT_NE(r->refusal_reason().find(b.says), std::string::npos) << r->refusal_reason();
  }
  // ... and the next valid one is reached: a turn on the spot, the head within its limits.
  out->write(next_view(8, 1.0, 2.0, 150, -10));
  r = reached.next(20s);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->reached()) << r->refusal_reason();
  EXPECT_EQ(r->view_id(), 2u);
  EXPECT_NEAR(std::remainder(r->config().pan() - 150 * M_PI / 180, 2 * M_PI), 0.0, 1e-9);
  EXPECT_TRUE(h.supervisor.running("hrp2_gateway"));
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] {
        return h.monitor.counter("hrp2_gateway", "rejected.nonfinite") == 2 &&
               h.monitor.counter("hrp2_gateway", "rejected.head_limits") == 2 &&
               h.monitor.counter("hrp2_gateway", "rejected.outside_map") == 1 &&
               h.monitor.counter("hrp2_gateway", "rejected.unreachable") == 1 &&
               h.monitor.counter("hrp2_gateway", "views.reached") == 2;
      },
      5s));
  const auto stats = h.requester.call("hrp2_gateway", "stats", "", 10s);
  ASSERT_TRUE(stats && stats->error_code == 0);
  EXPECT_GT(nlohmann::json::parse(stats->body_json).at("head_rotation_rad").get<double>(), 0.0);
}

// The gateway with sim_plant and the map server, the initial view taken (the robot at (1, 2) in the
// small room, facing +x): the map has seen the floor ahead from afar only.
struct WayFixture {
  TempDir tmp;
  ServiceHarness h;
  std::unique_ptr<bus::Writer<msg::NextViewPubSubType>> out;
  std::unique_ptr<Inbox<msg::ViewReachedPubSubType, msg::ViewReached>> reached;
  WayFixture(int domain, const std::string& name, const nlohmann::json& gateway_config)
      : tmp(name), h(domain, tmp.path / "logs") {
    const auto cfg = tmp.path / "gateway.json";
    std::ofstream(cfg) << gateway_config.dump();
    h.start("sim_plant", {"--scene", small_room()});
    h.start("map_server", {});
    h.start("hrp2_gateway", {"--config", cfg.string()});
    out = h.participant.writer<msg::NextViewPubSubType>(bus::kNextView);
    reached = std::make_unique<Inbox<msg::ViewReachedPubSubType, msg::ViewReached>>(h.participant, bus::kViewReached);
    wait_matched(h, "map_server", bus::kSensorCloud.name);
    wait_matched(h, "hrp2_gateway", bus::kNextView.name);
    wait_matched(h, "hrp2_gateway", bus::kMapGrid2D.name);
    EXPECT_TRUE(out->wait_for_matched(1, 10s));
    EXPECT_TRUE(reached->reader->wait_for_matched(1, 10s));
    out->write(next_view(1, 1.0, 2.0, 0, -20));
    const auto r = reached->next(20s);
    EXPECT_TRUE(r && r->reached());
    EXPECT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("map_server", "processed") >= 1; }, 10s));
    std::this_thread::sleep_for(300ms);  // the gateway's 2D map of version 1
  }
};

TEST(Gateway, LooksAtTheWayBeforeItWalksIt) {
  WayFixture f(57, "way_looked", nlohmann::json::object());
  f.out->write(next_view(2, 1.8, 2.0, 0, -20));
  auto r = f.reached->next(60s);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->reached()) << r->refusal_reason();
  EXPECT_FALSE(r->collision());
  EXPECT_NEAR(r->config().x(), 1.8, 1e-6);
  auto stats = f.h.requester.call("hrp2_gateway", "stats", "", 10s);
  ASSERT_TRUE(stats && stats->error_code == 0);
  const auto glances = nlohmann::json::parse(stats->body_json).at("glances").get<std::uint64_t>();
  EXPECT_GE(glances, 1u);
  // Each glance is a cloud the map server integrated, besides the two views.
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] { return f.h.monitor.counter("map_server", "processed") >= 2 + glances; }, 10s));
  EXPECT_EQ(r->view_id(), 2 + glances);  // the glances took view ids of their own, before the view
  // Back where it came from: the body has been there, no glance needed for that part.
  f.out->write(next_view(3, 1.0, 2.0, 180, -20));
  r = f.reached->next(60s);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->reached()) << r->refusal_reason();
  stats = f.h.requester.call("hrp2_gateway", "stats", "", 10s);
  ASSERT_TRUE(stats && stats->error_code == 0);
  EXPECT_GE(nlohmann::json::parse(stats->body_json).at("glances").get<std::uint64_t>(), glances);
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return f.h.monitor.counter("sim_plant", "processed") >= 3 + glances; }, 10s));
  EXPECT_EQ(f.h.monitor.counter("sim_plant", "collisions"), 0u);
}

TEST(Gateway, RefusesAWayItCannotSeeFree) {
  WayFixture f(58, "way_refused", {{"glances_max", 0}});
  f.out->write(next_view(2, 1.8, 2.0, 0, -20));
  const auto r = f.reached->next(60s);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->reached());
  EXPECT_EQ(r->refusal_counter(), "rejected.unseen_way") << r->refusal_reason();
  EXPECT_NE(r->refusal_reason().find("not seen free"), std::string::npos) << r->refusal_reason();
  EXPECT_EQ(f.h.monitor.counter("hrp2_gateway", "glances"), 0u);
  // The robot did not move.
  const auto st = f.h.requester.call("hrp2_gateway", "stats", "", 10s);
  ASSERT_TRUE(st && st->error_code == 0);
  EXPECT_EQ(nlohmann::json::parse(st->body_json).at("distance_m").get<double>(), 0.0);
  EXPECT_TRUE(f.h.supervisor.running("hrp2_gateway"));
  // The same goal again from where it stands: the walk goes round the cell the way was refused on
  // (office seed 17 was refused 20 times on one cell beside the body, the same shortest way each
  // time), so the refusal names another first cell.
  const auto first_at = [](const std::string& why) { return why.substr(why.find("first at")); };
  f.out->write(next_view(3, 1.8, 2.0, 0, -20));
  const auto again = f.reached->next(60s);
  ASSERT_TRUE(again);
  EXPECT_FALSE(again->reached());
  EXPECT_EQ(again->refusal_counter(), "rejected.unseen_way") << again->refusal_reason();
  EXPECT_NE(first_at(again->refusal_reason()), first_at(r->refusal_reason())) << again->refusal_reason();
  EXPECT_TRUE(process::Supervisor::wait_until(
      [&] { return f.h.monitor.counter("hrp2_gateway", "walks.round_refused_cells") == 1; }, 5s));
}

TEST(Gateway, TheMissionGoesOnWithTheNextCandidateAfterARefusal) {
  TempDir tmp("refusal");
  ServiceHarness h(52, tmp.path / "logs");
  h.start("sim_plant", {"--scene", small_room()});
  h.start("map_server", {});
  h.start("visibility_map", {});
  h.start("rating_worker-w1", "rating_worker", {"--id", "w1"});
  h.start("planner", {});
  // The test is the gateway: it reads the next views, answers them, and drives sim_plant.
  if (!h.robot) h.robot = std::make_unique<bus::RobotClient>(h.participant);
  Inbox<msg::NextViewPubSubType, msg::NextView> views(h.participant, bus::kNextView);
  auto answer = h.participant.writer<msg::ViewReachedPubSubType>(bus::kViewReached);
  wait_matched(h, "map_server", bus::kSensorCloud.name);
  for (const char* t : {bus::kViewReached.name, bus::kMapInfo.name, bus::kCandidates.name, bus::kRobotState.name})
    wait_matched(h, "planner", t);
  ASSERT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("planner", "workers.joined") >= 1; }, 10s));
  ASSERT_TRUE(views.reader->wait_for_matched(1, 10s));
  ASSERT_TRUE(answer->wait_for_matched(1, 10s));
  ASSERT_TRUE(h.robot->wait_ready(10s));
  auto r = h.requester.call("planner", "start", R"({"views": 5})", 10s);
  ASSERT_TRUE(r && r->error_code == 0);

  // The initial view: take it where the robot stands.
  auto first = views.next(10s);
  ASSERT_TRUE(first);
  msg::RobotCommand c;
  c.command_id(++h.commands_sent);
  c.body_path({h.robot->state()->body()});
  c.head_tilt(first->config().tilt());
  c.capture_on_arrival(true);
  const auto done = h.robot->execute(c, 20s);
  ASSERT_TRUE(done && done->reached());
  msg::ViewReached ok;
  ok.decision_id(first->decision_id());
  ok.reached(true);
  ok.config(first->config());
  ok.view_id(done->view_id());
  answer->write(ok);

  // The planner decides on the view's map version; refuse what it chose.
  auto second = views.next(30s);
  ASSERT_TRUE(second) << h.supervisor.read_log("planner");
  msg::ViewReached no;
  no.decision_id(second->decision_id());
  no.reached(false);
  no.config(second->config());
  no.refusal_reason("refused by the test");
  no.refusal_counter("rejected.unreachable");
  answer->write(no);
  // The next candidate comes at once, elsewhere, for the same view.
  auto third = views.next(10s);
  ASSERT_TRUE(third) << h.supervisor.read_log("planner");
  EXPECT_NE(third->decision_id(), second->decision_id());
  const auto &a = second->config(), &b = third->config();
  EXPECT_TRUE(std::hypot(a.x() - b.x(), a.y() - b.y()) > 1e-6 || std::abs(a.pan() - b.pan()) > 1e-6 ||
              std::abs(a.tilt() - b.tilt()) > 1e-6);
  r = h.requester.call("planner", "mission", "", 10s);
  ASSERT_TRUE(r && r->error_code == 0);
  const auto m = nlohmann::json::parse(r->body_json);
  EXPECT_EQ(m.at("refused").get<int>(), 1) << m.dump();
  EXPECT_EQ(m.at("views").get<int>(), 1) << m.dump();
  EXPECT_EQ(m.at("phase").get<std::string>(), "wait_view") << m.dump();
  EXPECT_TRUE(process::Supervisor::wait_until([&] { return h.monitor.counter("planner", "mission.refused") == 1; }, 5s));
  r = h.requester.call("planner", "stop", "", 10s);
  ASSERT_TRUE(r && r->error_code == 0);
  ASSERT_TRUE(process::Supervisor::wait_until(
      [&] {
        auto s = h.requester.call("planner", "mission", "", 5s);
        return s && nlohmann::json::parse(s->body_json).value("phase", "") == "done";
      },
      10s));
}

}  // namespace
}  // namespace vsearch::testing
