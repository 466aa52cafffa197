// The perception tests' measure of a map (perception_loop_test, stereo_integration_test): its
// occupied voxels against the ground-truth surfaces a look-around's views saw (rendered without
// noise), each side counted as matched within one voxel of the other.
#pragma once

#include "harness.hpp"

#include "vsearch/world_model/occupancy_map.hpp"

#include <string>
#include <vector>

namespace vsearch::testing {

struct SurfaceMatch {
  double precision = 0, recall = 0;  // occupied voxels near the truth; truth voxels near an occupied one
  std::size_t occupied = 0, truth = 0;
};

SurfaceMatch surface_match(const world::OccupancyMap& map, const std::string& scene_path,
                           const std::vector<ViewPose>& views, double head_height);

}  // namespace vsearch::testing
