// The map the benchmarks rate and search: deploy/scenes/lab.json mapped by a 36-view look-around
// from the robot's start (12 azimuths x tilts -35, -10, 15 degrees, head at 1.4 m), as
// `vsearch lookaround` does; each view's delta handed to `each` as it is inserted.
#pragma once

#include "vsearch/sim/scene.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <functional>

namespace vsearch::bench {

world::OccupancyMap lab_look_around(const sim::Scene& scene,
                                    const std::function<void(const world::OccupancyMap&, const world::MapDelta&)>& each = {});

}  // namespace vsearch::bench
