// The map replica (see map_replica.hpp).
#include "vsearch/bus/map_replica.hpp"

#include "vsearch/bus/convert_map.hpp"
#include "vsearch/core/log.hpp"

namespace vsearch::bus {

using namespace std::chrono_literals;

namespace {
constexpr std::size_t kMaxBuffered = 64;
constexpr auto kRetry = 2s;
}  // namespace

MapReplica::MapReplica(core::Counters& counters, StatusReporter& status, Requester& requester, Listener listener)
    : counters_(counters), status_(status), requester_(requester), listener_(std::move(listener)) {}

MapReplica::~MapReplica() {
  if (request_.valid()) request_.wait();
}

void MapReplica::handle(const msg::MapSnapshot& s) {
  const std::uint64_t v = s.header().map_version();
  const std::uint64_t mine = map_.version();
  if (v < mine || (v == mine && fed_ && !resyncing_)) {
    counters_.add("ignored.old_snapshot");
    return;
  }
  world::OccupancyMap m;
  try {
    m = from_snapshot(s);
  } catch (const std::exception& e) {
    counters_.add("rejected.bad_snapshot");
    core::log_error("map/snapshot version ", v, " rejected: ", e.what());
    status_.publish("running", "map/snapshot version " + std::to_string(v) + ": " + e.what());
    return;
  }
  const bool was_resyncing = resyncing_;
  map_ = std::move(m);
  fed_ = true;
  resyncing_ = false;
  counters_.add("processed");
  if (was_resyncing) counters_.add("resyncs");
  core::log_info("map/snapshot version ", v, " replaces the replica (version ", mine,
                 was_resyncing ? ", resynchronising)" : ")");
  if (listener_.replaced) listener_.replaced();
  apply_buffered();
}

void MapReplica::apply(const world::MapDelta& d) {
  map_.apply_delta(d);
  fed_ = true;
  counters_.add("processed");
  if (listener_.applied) listener_.applied(d);
}

// After a snapshot: the buffered deltas that follow it are applied; the rest cannot be (older,
// or they do not join the snapshot's version: forged, or from a history we lost) and are dropped.
void MapReplica::apply_buffered() {
  std::size_t applied = 0, dropped = 0;
  for (auto& [v, d] : buffered_) {
    if (v <= map_.version() || d.base_version != map_.version()) {
      ++dropped;
      continue;
    }
    apply(d);
    ++applied;
  }
  if (applied || dropped)
    core::log_info("after the snapshot: ", applied, " buffered deltas applied, ", dropped,
                   " dropped; replica at version ", map_.version());
  buffered_.clear();
}

void MapReplica::handle(const msg::MapDelta& m) {
  world::MapDelta d = from_msg(m);
  const std::uint64_t mine = map_.version();
  if (d.version <= d.base_version) {
    counters_.add("rejected.bad_delta");
    core::log_warn("map/delta ", d.base_version, " -> ", d.version, " rejected: its version is not after its base");
    return;
  }
  if (d.version <= mine) {
    counters_.add("ignored.old_delta");
    return;
  }
  if (d.base_version == mine) {
    try {
      apply(d);
    } catch (const std::invalid_argument& e) {
      counters_.add("rejected.bad_delta");
      core::log_error("map/delta ", d.base_version, " -> ", d.version, " rejected: ", e.what());
      status_.publish("running", "map/delta " + std::to_string(d.version) + ": " + e.what());
      resyncing_ = true;
      request_snapshot("a delta that does not apply");
    }
    return;
  }
  if (d.base_version > mine) {
    counters_.add("rejected.version_gap");
    const std::string why = "map/delta " + std::to_string(d.base_version) + " -> " + std::to_string(d.version) +
                            " skips versions: the replica is at version " + std::to_string(mine);
    if (!resyncing_) {
      core::log_error(why, "; buffered, resynchronising from a snapshot");
      status_.publish("running", why);
    } else {
      core::log_info(why, "; buffered while resynchronising");
    }
    buffered_[d.version] = std::move(d);
    while (buffered_.size() > kMaxBuffered) buffered_.erase(buffered_.begin());
    resyncing_ = true;
    request_snapshot("version gap");
    return;
  }
  // base < mine < version: it overlaps versions the replica already has.
  counters_.add("rejected.overlapping_delta");
  core::log_error("map/delta ", d.base_version, " -> ", d.version, " overlaps the replica's version ", mine,
                  "; resynchronising from a snapshot");
  resyncing_ = true;
  request_snapshot("overlapping delta");
}

void MapReplica::tick() {
  if (resyncing_ && std::chrono::steady_clock::now() - last_request_ > kRetry)
    request_snapshot("still no snapshot at or after version " + std::to_string(map_.version()));
}

void MapReplica::request_snapshot(const std::string& why) {
  if (request_.valid() && request_.wait_for(0s) != std::future_status::ready) return;  // one in flight
  last_request_ = std::chrono::steady_clock::now();
  counters_.add("snapshot_requests");
  core::log_info("asking map_server for a snapshot (", why, ")");
  // The call waits for the reply: off the owner's thread, which keeps draining its queue meanwhile.
  request_ = std::async(std::launch::async, [this] {
    const auto r = requester_.call("map_server", "snapshot", "", 3s);
    if (!r) {
      core::log_warn("map_server did not answer the snapshot request");
    } else if (r->error_code != 0) {
      core::log_warn("map_server refused the snapshot request: ", r->message);
    }
  });
}

}  // namespace vsearch::bus
