// Adapters between the map messages (map/delta, map/snapshot) and the world model, used by
// the map server and by every replica of the map (visibility map, rating workers, tests).
#pragma once

#include "vsearch/world_model/occupancy_map.hpp"

#include <vsearch/msg/world_map.h>

namespace vsearch::bus {

msg::MapDelta to_msg(const world::MapDelta& delta);
world::MapDelta from_msg(const msg::MapDelta& delta);
msg::MapSnapshot to_snapshot(const world::OccupancyMap& map);
// Throws world::MapFormatError when the snapshot's octree is not a valid .bt stream.
world::OccupancyMap from_snapshot(const msg::MapSnapshot& snapshot);

}  // namespace vsearch::bus
