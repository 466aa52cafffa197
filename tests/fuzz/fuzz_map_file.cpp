// libFuzzer target: the map file loaders (world::OccupancyMap::load_bt for .bt, load_ot for .ot,
// as the map server's --map, "load" request and restore read them). The first byte picks the
// loader, the rest is the file's content, written to a private temporary file (the loaders read
// paths). A refusal (world::MapFormatError, std::runtime_error) is fine; a crash, a sanitizer
// report, a hang or an allocation past libFuzzer's limit is a bug. Seeds:
// tests/fuzz/corpus/fuzz_map_file (small maps of both formats, made by make_seeds).
#include "vsearch/world_model/occupancy_map.hpp"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool ot = data[0] & 1;
  static const std::string path = "/tmp/vsearch-fuzz-map-" + std::to_string(getpid()) + (ot ? ".ot" : ".bt");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    const auto map = ot ? vsearch::world::OccupancyMap::load_ot(path) : vsearch::world::OccupancyMap::load_bt(path);
    (void)map.count(vsearch::world::VoxelState::kOccupied);
  } catch (const std::exception&) {
  }
  return 0;
}
