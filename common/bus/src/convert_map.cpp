// Map message adapters (see convert_map.hpp).
#include "vsearch/bus/convert_map.hpp"

#include "vsearch/core/log.hpp"

#include <cmath>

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

msg::Grid2D to_msg(const world::Grid2D& g, msg::Grid2DKind kind) {
  msg::Grid2D m;
  m.kind(kind);
  m.resolution(g.resolution);
  m.origin_x(g.origin_x);
  m.origin_y(g.origin_y);
  m.width(static_cast<std::uint32_t>(g.width));
  m.height(static_cast<std::uint32_t>(g.height));
  m.z_min(g.z_min);
  m.z_max(g.z_max);
  m.cells(g.cells);
  return m;
}

world::Grid2D from_msg(const msg::Grid2D& m) {
  world::Grid2D g;
  g.resolution = m.resolution();
  g.origin_x = m.origin_x();
  g.origin_y = m.origin_y();
  g.width = static_cast<int>(m.width());
  g.height = static_cast<int>(m.height());
  g.z_min = m.z_min();
  g.z_max = m.z_max();
  g.cells = m.cells();
  return g;
}

bool update_obstacle_grid(const msg::Grid2D& g, std::optional<world::Grid2D>& grid, std::uint64_t& version,
                          core::Counters& counters) {
  if (g.kind() != msg::GRID_OBSTACLES) return false;
  if (g.width() == 0 || g.height() == 0 || g.cells().size() != static_cast<std::size_t>(g.width()) * g.height() ||
      !(g.resolution() > 0) || !std::isfinite(g.origin_x()) || !std::isfinite(g.origin_y())) {
    counters.add("rejected.bad_grid");
    core::log_warn("map/grid2d version ", g.header().map_version(), " rejected: ", g.width(), " x ", g.height(),
                   " cells, ", g.cells().size(), " values, resolution ", g.resolution());
    return false;
  }
  if (grid && g.header().map_version() < version) return false;
  grid = from_msg(g);
  version = g.header().map_version();
  return true;
}

}  // namespace vsearch::bus
