// The view in flight when something on its way fails (issue 14): the planner's NextView goes to
// the gateway, which walks the robot (sim_plant) and takes the view; the map server integrates
// its cloud (map/info) and, searching, the recognizer's detections (map/target_belief). A service
// on that way that restarts (its status carries a new "incarnation"), the planner's own restart,
// or an answer that has not come for resend_after_s may have lost a part of it. Then, by phase:
// - waiting for the gateway: the same NextView again (same decision id): a gateway that answered
//   it answers again, one that never got it (or restarted) walks there and takes the view;
// - waiting for the view's map version or belief: the map server is asked ("view"): if it has
//   integrated the view, its info (and the belief) come from the answer; only if the view was
//   lost there (or its detections were) is it taken again: a new decision for the same view
//   where the robot stands, counted as the same view (no walk, one more cloud).
// So a view is never walked twice, counted twice or skipped, and it is taken again only when
// what it saw is lost.
#include "planner_node.hpp"

#include "vsearch/bus/convert.hpp"
#include "vsearch/bus/convert_json.hpp"
#include "vsearch/core/log.hpp"

namespace vsearch::planner {

void PlannerNode::watch_restarts() {
  const auto now = Clock::now();
  std::vector<std::string> chain = {"hrp2_gateway", "sim_plant", "map_server"};
  if (mission_.rules.search) chain.push_back("recognizer");
  for (const auto& name : chain) {
    const std::uint64_t inc = monitor_->counter(name, "incarnation");
    if (inc == 0) continue;
    std::uint64_t& known = incarnations_[name];
    if (known != 0 && inc != known) {
      counters_.add("mission.restarts_seen");
      core::log_warn("mission: ", name, " restarted", waits_for_view() ? ": the view in flight is recovered when it runs" : "");
      if (waits_for_view()) {
        resend_at_ = now + std::chrono::seconds(1);  // its readers match meanwhile
        resend_waits_for_ = name;
        resend_lost_ = true;
      }
    }
    known = inc;
  }
  if (!waits_for_view()) {
    resend_at_.reset();
    return;
  }
  if (!resend_at_ && now - in_flight_sent_ > std::chrono::duration<double>(config_.resend_after_s)) {
    recover_view("no answer for " + std::to_string(static_cast<int>(config_.resend_after_s)) + " s", true);
    return;
  }
  if (!resend_at_ || now < *resend_at_ || !robot_ || next_view_out_->matched() == 0) return;
  // Restored: the mission's progress must reach whoever follows it (volatile: a sample written
  // before the match is lost), unless nobody has for 3 s.
  if (resend_waits_for_.empty() && progress_out_->matched() == 0 && now - started_ < std::chrono::seconds(3)) return;
  if (!resend_waits_for_.empty()) {
    const auto st = monitor_->latest(resend_waits_for_);
    if (!st || st->state() != "running") return;
  }
  recover_view(resend_waits_for_.empty() ? std::string("the planner restarted") : resend_waits_for_ + " restarted",
               resend_lost_);
}

void PlannerNode::recover_view(const std::string& why, bool lost) {
  resend_at_.reset();
  resend_waits_for_.clear();
  resend_lost_ = false;
  if (!in_flight_ || !waits_for_view()) return;
  Mission& m = mission_;
  if (m.phase == Phase::kWaitView) {
    in_flight_->header().stamp(bus::now_stamp());
    in_flight_->header().seq(++seq_);
    next_view_out_->write(*in_flight_);
    in_flight_sent_ = Clock::now();
    m.phase_since = Clock::now();
    m.resent = true;
    counters_.add("mission.resent");
    core::log_warn("mission: the view in flight (decision ", in_flight_->decision_id(), ") sent again: ", why);
    // Once more in 2 s if no answer came: a just matched gateway may miss it (both ends must
    // have matched); a gateway that has it answers a repeat again.
    if (++followups_ <= 5) resend_at_ = Clock::now() + std::chrono::seconds(2);
    return;
  }
  // The view was reached: what became of it at the map server?
  const std::uint64_t view = m.awaited_view;
  const auto reply = requester_->call("map_server", "view", nlohmann::json{{"view_id", view}}.dump(),
                                      std::chrono::milliseconds(2000));
  if (!reply || reply->error_code != 0) {
    core::log_warn("mission: the map server does not answer about view id ", view, " (", why, "): asking again in 1 s");
    resend_at_ = Clock::now() + std::chrono::seconds(1);
    resend_lost_ = lost;
    return;
  }
  try {
    const auto j = nlohmann::json::parse(reply->body_json);
    if (j.at("integrated").get<bool>()) {
      if (m.phase == Phase::kWaitMapInfo) {
        counters_.add("mission.info_recovered");
        core::log_info("mission: view id ", view, "'s map version from the map server (", why, ")");
        handle(bus::map_info_from_json(j.at("info")));
      }
      if (m.phase == Phase::kWaitBelief && m.awaited_view == view) {
        if (m.belief && m.belief->view_id() >= view) {
          after_view();
        } else if (!j.at("belief").is_null()) {
          const msg::TargetBelief b = bus::belief_from_json(j.at("belief"));
          if (b.view_id() >= view) {
            counters_.add("mission.belief_recovered");
            handle(b);
          }
        }
      }
    }
  } catch (const std::exception& e) {
    counters_.add("rejected.bad_view_reply");
    core::log_warn("mission: the map server's answer about view id ", view, " is not usable: ", e.what());
  }
  if (!lost || !waits_for_view() || m.awaited_view != view) return;  // it went on, or may still come
  // Reached just now (by a restarted driver, say): its cloud and image may still be on their way.
  const auto settle = std::chrono::seconds(5);
  if (Clock::now() - reached_at_ < settle) {
    resend_at_ = reached_at_ + settle;
    resend_lost_ = true;
    return;
  }
  retake_view(why + ": view id " + std::to_string(view) +
              (m.phase == Phase::kWaitMapInfo ? " was not integrated" : " has no belief (its detections were lost)"));
}

void PlannerNode::retake_view(const std::string& why) {
  Mission& m = mission_;
  msg::NextView nv = *in_flight_;
  nv.header().stamp(bus::now_stamp());
  nv.header().seq(++seq_);
  nv.decision_id(next_decision_++);
  nv.config(bus::to_msg(m.pending));  // where the view was taken: no walk
  nv.path({});
  nv.reason("the view again: " + why);
  m.next_view_id = nv.decision_id();
  m.phase_since = Clock::now();
  in_flight_ = nv;
  in_flight_sent_ = Clock::now();
  next_view_out_->write(nv);
  counters_.add("mission.view_retaken");
  core::log_warn("mission: view ", m.views, " taken again (decision ", nv.decision_id(), "): ", why);
  save_checkpoint();
}

}  // namespace vsearch::planner
