// Adapters between the map messages (map/delta, map/snapshot, map/grid2d) and the world model,
// used by the map server and by every consumer of the map (visibility map, planner, rating
// workers, tests).
#pragma once

#include "vsearch/world_model/occupancy_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include <vsearch/msg/world_map.h>

namespace vsearch::bus {

msg::MapDelta to_msg(const world::MapDelta& delta);
world::MapDelta from_msg(const msg::MapDelta& delta);
msg::MapSnapshot to_snapshot(const world::OccupancyMap& map);
// Throws world::MapFormatError when the snapshot's octree is not a valid .bt stream.
world::OccupancyMap from_snapshot(const msg::MapSnapshot& snapshot);
// The grid's cells and geometry (the header's stamp, seq and map_version are the caller's).
msg::Grid2D to_msg(const world::Grid2D& grid, msg::Grid2DKind kind);
world::Grid2D from_msg(const msg::Grid2D& grid);

}  // namespace vsearch::bus
