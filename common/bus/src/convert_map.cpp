// Map message adapters (see convert_map.hpp).
#include "vsearch/bus/convert_map.hpp"

namespace vsearch::bus {

msg::MapDelta to_msg(const world::MapDelta& delta) {
  msg::MapDelta d;
  d.header().frame_id("world");
  d.header().map_version(delta.version);
  d.base_version(delta.base_version);
  d.resolution(delta.resolution);
  std::vector<msg::VoxelUpdate> voxels(delta.voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const auto& v = delta.voxels[i];
    voxels[i].kx(v.key[0]);
    voxels[i].ky(v.key[1]);
    voxels[i].kz(v.key[2]);
    voxels[i].log_odds(v.log_odds);
    voxels[i].state(static_cast<uint8_t>(v.state));
  }
  d.voxels(std::move(voxels));
  d.boundary_changes_hint(static_cast<uint32_t>(delta.state_changes));
  return d;
}

world::MapDelta from_msg(const msg::MapDelta& d) {
  world::MapDelta delta;
  delta.version = d.header().map_version();
  delta.base_version = d.base_version();
  delta.resolution = d.resolution();
  delta.state_changes = d.boundary_changes_hint();
  delta.voxels.resize(d.voxels().size());
  for (std::size_t i = 0; i < delta.voxels.size(); ++i) {
    const auto& v = d.voxels()[i];
    delta.voxels[i].key = octomap::OcTreeKey(v.kx(), v.ky(), v.kz());
    delta.voxels[i].log_odds = v.log_odds();
    delta.voxels[i].state = static_cast<world::VoxelState>(v.state());
  }
  return delta;
}

msg::MapSnapshot to_snapshot(const world::OccupancyMap& map) {
  msg::MapSnapshot s;
  const std::string bytes = map.to_bt_bytes();
  s.header().frame_id("world");
  s.header().map_version(map.version());
  s.resolution(map.resolution());
  s.octree_bt(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  return s;
}

world::OccupancyMap from_snapshot(const msg::MapSnapshot& s) {
  world::OccupancyMap m = world::OccupancyMap::from_bt_bytes(
      std::string(reinterpret_cast<const char*>(s.octree_bt().data()), s.octree_bt().size()));
  m.set_version(s.header().map_version());
  return m;
}

}  // namespace vsearch::bus
