// Adapters between the map messages (map/delta, map/snapshot, map/grid2d) and the world model,
// used by the map server and by every consumer of the map (visibility map, planner, rating
// workers, tests).
#pragma once

#include "vsearch/core/counters.hpp"
#include "vsearch/world_model/occupancy_map.hpp"
#include "vsearch/world_model/projection.hpp"

#include <vsearch/msg/world_map.h>

#include <optional>

namespace vsearch::bus {

msg::MapDelta to_msg(const world::MapDelta& delta);
world::MapDelta from_msg(const msg::MapDelta& delta);
msg::MapSnapshot to_snapshot(const world::OccupancyMap& map);
// Throws world::MapFormatError when the snapshot's octree is not a valid .bt stream.
world::OccupancyMap from_snapshot(const msg::MapSnapshot& snapshot);
// The grid's cells and geometry (the header's stamp, seq and map_version are the caller's).
msg::Grid2D to_msg(const world::Grid2D& grid, msg::Grid2DKind kind);
world::Grid2D from_msg(const msg::Grid2D& grid);
// Keeps the latest obstacle grid of map/grid2d (planner, gateway): other kinds are ignored, a
// malformed grid is counted ("rejected.bad_grid") and logged, an older version dropped. True when
// grid / version were replaced.
bool update_obstacle_grid(const msg::Grid2D& g, std::optional<world::Grid2D>& grid, std::uint64_t& version,
                          core::Counters& counters);

}  // namespace vsearch::bus
