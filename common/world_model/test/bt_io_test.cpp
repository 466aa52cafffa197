// .bt I/O: round trips, atomic save, and every way a stream can be wrong.
#include "test_util.hpp"

#include "vsearch/world_model/dense_view.hpp"
#include "vsearch/world_model/occupancy_map.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <unistd.h>

namespace vsearch::world {
namespace {

OccupancyMap sample_map() {
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  OccupancyMap map;
  for (int f = 0; f < 3; ++f) {
    std::vector<Eigen::Vector3f> pts;
    for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), u(rng) * 0.5f + 1.0f);
    map.insert_cloud(Eigen::Vector3d(0.1 * f, 0.0, 1.0), pts, 2.5);
  }
  return map;
}

std::string error_of(const std::string& bytes) {
  try {
    OccupancyMap::from_bt_bytes(bytes);
  } catch (const MapFormatError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BtIo, RoundTripKeepsStatesAndClampsLogOdds) {
  const OccupancyMap map = sample_map();
  const std::string bytes = map.to_bt_bytes();
  ASSERT_EQ(bytes.rfind("# Octomap OcTree binary file", 0), 0u);
  const OccupancyMap back = OccupancyMap::from_bt_bytes(bytes);
  EXPECT_DOUBLE_EQ(back.resolution(), map.resolution());
  EXPECT_EQ(back.count(VoxelState::kFree), map.count(VoxelState::kFree));
  EXPECT_EQ(back.count(VoxelState::kOccupied), map.count(VoxelState::kOccupied));
  const DenseView a = DenseView::of_known(map), b = DenseView::of_known(back);
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_TRUE(a.origin_key() == b.origin_key());
  EXPECT_EQ(a.cells(), b.cells());
  const auto voxels = test::finest_voxels(back.octree());
  for (const auto& [k, v] : voxels) {
    EXPECT_TRUE(v == back.octree().getClampingThresMinLog() ||
                v == back.octree().getClampingThresMaxLog());
  }
  // a round trip of the round trip is byte-identical
  EXPECT_EQ(back.to_bt_bytes(), OccupancyMap::from_bt_bytes(back.to_bt_bytes()).to_bt_bytes());
}

TEST(BtIo, EmptyMapRoundTrips) {
  const OccupancyMap empty;
  const OccupancyMap back = OccupancyMap::from_bt_bytes(empty.to_bt_bytes());
  Eigen::Vector3d mn, mx;
  EXPECT_FALSE(back.known_bounds(mn, mx));
}

TEST(BtIo, SaveIsAtomicAndLoads) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("vsearch_bt_" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "map.bt").string();
  const OccupancyMap map = sample_map();
  map.save_bt(path);
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const OccupancyMap back = OccupancyMap::load_bt(path);
  EXPECT_EQ(back.count(VoxelState::kOccupied), map.count(VoxelState::kOccupied));
  EXPECT_THROW(OccupancyMap::load_bt((dir / "missing.bt").string()), std::runtime_error);
  // A bad file: the message names the file.
  { std::ofstream(dir / "bad.bt") << "hello\n"; }
  try {
    OccupancyMap::load_bt((dir / "bad.bt").string());
    FAIL();
  } catch (const MapFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.bt"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(BtIo, TruncatedStreamIsRejected) {
  const std::string bytes = sample_map().to_bt_bytes();
  const std::string msg = error_of(bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(msg.find("truncated .bt: expected"), std::string::npos) << msg;
  EXPECT_NE(msg.find("nodes, read"), std::string::npos) << msg;
  // cut one byte short, and cut inside the header
  EXPECT_NE(error_of(bytes.substr(0, bytes.size() - 1)).find("truncated"), std::string::npos);
  EXPECT_NE(error_of(bytes.substr(0, 60)).find("truncated"), std::string::npos);
}

TEST(OtIo, RoundTripKeepsLogOddsExactly) {
  const OccupancyMap map = sample_map();
  std::ostringstream out(std::ios::binary);
  map.write_ot(out);
  ASSERT_EQ(out.str().rfind("# Octomap OcTree file", 0), 0u);
  std::istringstream in(out.str());
  const OccupancyMap back = OccupancyMap::read_ot(in);
  EXPECT_TRUE(back.same_voxels(map));
  // .bt does not: it keeps only the states.
  EXPECT_FALSE(OccupancyMap::from_bt_bytes(map.to_bt_bytes()).same_voxels(map));
}

TEST(OtIo, SaveAndLoadChooseTheFormatByExtension) {
  const auto dir = std::filesystem::temp_directory_path() / ("vsearch_ot_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const OccupancyMap map = sample_map();
  map.save((dir / "m.ot").string());
  map.save((dir / "m.bt").string());
  EXPECT_TRUE(OccupancyMap::load((dir / "m.ot").string()).same_voxels(map));
  const OccupancyMap bt = OccupancyMap::load((dir / "m.bt").string());
  EXPECT_EQ(DenseView::of_known(bt).cells(), DenseView::of_known(map).cells());
  std::filesystem::remove_all(dir);
}

TEST(OtIo, TruncatedOrWrongStreamIsRejected) {
  const OccupancyMap map = sample_map();
  std::ostringstream out(std::ios::binary);
  map.write_ot(out);
  const std::string bytes = out.str();
  auto error = [](const std::string& b) -> std::string {
    std::istringstream in(b);
    try {
      OccupancyMap::read_ot(in);
    } catch (const MapFormatError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_NE(error(bytes.substr(0, bytes.size() / 2)).find("truncated .ot: expected"), std::string::npos)
      << error(bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(error(bytes.substr(0, bytes.size() - 1)).find("truncated .ot"), std::string::npos);
  // every child flag set in the root's data: a tree that claims more nodes than it has
  std::string deep = bytes;
  deep[deep.find("data\n") + 5 + 4] = static_cast<char>(0xff);
  EXPECT_NE(error(deep).find(".ot"), std::string::npos) << error(deep);
  EXPECT_NE(error(map.to_bt_bytes()).find("not an OctoMap .ot stream"), std::string::npos);
}

TEST(BtIo, GarbageAndWrongHeadersAreRejected) {
  std::mt19937 rng(5);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng() & 0xFF);
  EXPECT_NE(error_of(garbage).find("not an OctoMap binary stream"), std::string::npos);
  EXPECT_NE(error_of("").find("not an OctoMap binary stream"), std::string::npos);
  const std::string ascii = "# Octomap OcTree file\nid OcTree\nsize 1\nres 0.05\ndata\n";
  const std::string m = error_of(ascii);
  EXPECT_NE(m.find("header '# Octomap OcTree file'"), std::string::npos) << m;

  std::string bytes = sample_map().to_bt_bytes();
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string b = bytes;
    const auto pos = b.find(from);
    EXPECT_NE(pos, std::string::npos);
    return b.replace(pos, from.size(), to);
  };
  EXPECT_EQ(error_of(replace("res 0.05", "res nan")), "resolution nan");
  EXPECT_EQ(error_of(replace("res 0.05", "res -0.05")), "resolution -0.05");
  EXPECT_EQ(error_of(replace("res 0.05", "res 0")), "resolution 0");
  EXPECT_NE(error_of(replace("id OcTree", "id ColorOcTree")).find("ColorOcTree"), std::string::npos);
  // a size line that disagrees with the data
  const auto size_pos = bytes.find("size ");
  const auto eol = bytes.find('\n', size_pos);
  const std::string size_line = bytes.substr(size_pos, eol - size_pos);
  const long n = std::stol(size_line.substr(5));
  const std::string m2 = error_of(replace(size_line, "size " + std::to_string(n + 1)));
  EXPECT_NE(m2.find("expected " + std::to_string(n + 1) + " nodes, read " + std::to_string(n)),
            std::string::npos)
      << m2;
  EXPECT_NE(error_of(replace(size_line, "size -3")).find("size"), std::string::npos);
}

TEST(BtIo, RealMapFr079) {
  const std::string path = std::string(VSEARCH_DATA_DIR) + "/maps/fr_079.bt";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real map missing: " << path;
  const OccupancyMap map = OccupancyMap::load_bt(path);
  std::size_t occ = 0, free = 0;
  for (auto it = map.octree().begin_leafs(), end = map.octree().end_leafs(); it != end; ++it) {
    if (map.octree().isNodeOccupied(*it)) ++occ;
    else ++free;
  }
  EXPECT_EQ(occ, 372904u);
  EXPECT_EQ(free, 1103266u);
  Eigen::Vector3d mn, mx;
  ASSERT_TRUE(map.known_bounds(mn, mx));
  const Eigen::Vector3d ext = mx - mn;
  EXPECT_NEAR(ext.x(), 43.7, 0.5);
  EXPECT_NEAR(ext.y(), 18.2, 0.5);
  EXPECT_NEAR(ext.z(), 3.25, 0.3);
  const DenseView view = DenseView::of_known(map);
  std::size_t n_occ = 0, n_free = 0;
  for (auto c : view.cells()) {
    n_occ += c == static_cast<std::uint8_t>(VoxelState::kOccupied);
    n_free += c == static_cast<std::uint8_t>(VoxelState::kFree);
  }
  EXPECT_EQ(n_occ, map.count(VoxelState::kOccupied));
  EXPECT_EQ(n_free, map.count(VoxelState::kFree));
  EXPECT_EQ(view.cells().size() - n_occ - n_free, map.count(VoxelState::kUnknown));
}

}  // namespace
}  // namespace vsearch::world
