// The perception tests' measure of a map (see surface_match.hpp).
#include "surface_match.hpp"

#include "vsearch/core/geometry.hpp"
#include "vsearch/sim/depth_camera.hpp"
#include "vsearch/sim/scene.hpp"
#include "vsearch/world_model/dense_view.hpp"

#include <unordered_set>

namespace vsearch::testing {

namespace {
struct KeyHash {
  std::size_t operator()(const octomap::OcTreeKey& k) const {
    return (static_cast<std::size_t>(k[0]) << 32) ^ (static_cast<std::size_t>(k[1]) << 16) ^ k[2];
  }
};
using KeySet = std::unordered_set<octomap::OcTreeKey, KeyHash>;

bool near(const KeySet& set, const octomap::OcTreeKey& k) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (set.count(octomap::OcTreeKey(static_cast<uint16_t>(k[0] + dx), static_cast<uint16_t>(k[1] + dy),
                                         static_cast<uint16_t>(k[2] + dz))))
          return true;
  return false;
}
}  // namespace

SurfaceMatch surface_match(const world::OccupancyMap& map, const std::string& scene_path,
                           const std::vector<ViewPose>& views, double head_height) {
  const sim::Scene scene = sim::Scene::load(scene_path);
  sim::DepthCameraParams cam;
  cam.noise_k = 0.0;
  cam.outlier_fraction = 0.0;
  KeySet truth;
  for (const auto& v : views) {
    const auto frame =
        sim::render_depth(scene, core::sensor_pose({v.x, v.y, v.pan, v.tilt}, head_height), cam);
    for (const auto& p : frame.points)
      if (auto k = map.key_of(p.cast<double>())) truth.insert(*k);
  }
  KeySet occupied;
  const world::DenseView dense = world::DenseView::of_known(map);
  for (int z = 0; z < dense.dims().z(); ++z)
    for (int y = 0; y < dense.dims().y(); ++y)
      for (int x = 0; x < dense.dims().x(); ++x)
        if (dense.at(x, y, z) == world::VoxelState::kOccupied) occupied.insert(dense.key(x, y, z));
  SurfaceMatch m;
  m.occupied = occupied.size();
  m.truth = truth.size();
  std::size_t tp_precision = 0, tp_recall = 0;
  for (const auto& k : occupied) tp_precision += near(truth, k);
  for (const auto& k : truth) tp_recall += near(occupied, k);
  m.precision = occupied.empty() ? 0.0 : static_cast<double>(tp_precision) / occupied.size();
  m.recall = truth.empty() ? 0.0 : static_cast<double>(tp_recall) / truth.size();
  return m;
}

}  // namespace vsearch::testing
