// A replica of the map of record, kept by version from map/snapshot and map/delta: the map
// every consumer of the map (visibility map, rating workers, planner) holds. One owner thread
// feeds it the samples its DDS callbacks queued.
// - a delta whose base is the replica's version is applied;
// - an older one is ignored; one that skips versions is buffered, and the replica asks the map
//   server for a snapshot (request "snapshot", off the owner's thread, retried every 2 s);
// - a snapshot at or after the replica's version (a late joiner, or a resync) replaces it, then
//   the buffered deltas that follow it are applied, the others dropped.
// Everything rejected is counted (ignored.*, rejected.*) and logged with the versions involved.
#pragma once

#include "vsearch/bus/request_reply.hpp"
#include "vsearch/bus/status_reporter.hpp"
#include "vsearch/core/counters.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <vsearch/msg/world_map.h>

#include <chrono>
#include <functional>
#include <future>
#include <map>
#include <string>

namespace vsearch::bus {

class MapReplica {
 public:
  struct Listener {
    std::function<void()> replaced;                       // a snapshot replaced the map
    std::function<void(const world::MapDelta&)> applied;  // a delta was applied to it
  };
  MapReplica(core::Counters& counters, StatusReporter& status, Requester& requester, Listener listener);
  ~MapReplica();  // waits for a snapshot request in flight
  MapReplica(const MapReplica&) = delete;
  MapReplica& operator=(const MapReplica&) = delete;

  void handle(const msg::MapSnapshot& s);
  void handle(const msg::MapDelta& d);
  void tick();  // from the owner's loop: retries the snapshot request while resynchronising

  const world::OccupancyMap& map() const { return map_; }
  std::uint64_t version() const { return map_.version(); }
  bool fed() const { return fed_; }  // a snapshot or a delta arrived
  bool resyncing() const { return resyncing_; }

 private:
  void apply(const world::MapDelta& d);
  void apply_buffered();
  void request_snapshot(const std::string& why);

  core::Counters& counters_;
  StatusReporter& status_;
  Requester& requester_;
  Listener listener_;
  world::OccupancyMap map_;
  bool fed_ = false;
  bool resyncing_ = false;
  std::map<std::uint64_t, world::MapDelta> buffered_;
  std::chrono::steady_clock::time_point last_request_{};
  std::future<void> request_;
};

}  // namespace vsearch::bus
