// The lab look-around map of the benchmarks (see lab_look_around.hpp).
#include "lab_look_around.hpp"

#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/world_model/cloud_filter.hpp"

#include <cmath>

namespace vsearch::bench {

world::OccupancyMap lab_look_around(const sim::Scene& scene,
                                    const std::function<void(const world::OccupancyMap&, const world::MapDelta&)>& each) {
  sim::DepthCameraParams cam;
  world::OccupancyMap map;
  const auto& s = scene.robot_start();
  std::uint64_t id = 1;
  for (double tilt : {-35.0, -10.0, 15.0})
    for (int a = 0; a < 12; ++a) {
      const auto pose = core::sensor_pose({s.x, s.y, s.yaw + a * M_PI / 6, tilt * M_PI / 180}, 1.4);
      const auto f = sim::render_depth(scene, pose, cam, id++);
      const auto delta =
          map.insert_cloud(pose.translation(), world::filter_cloud(f.points, {}), cam.max_range, f.free_ends);
      if (each) each(map, delta);
    }
  return map;
}

}  // namespace vsearch::bench
