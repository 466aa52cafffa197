// build/bin/vsearch_maps: writes test maps as OctoMap binary trees (.bt): hard variants of a real
// scan (vsearch_maps variant: moved down, tilted, stray returns below the floor, an uneven floor,
// a region emptied) and a large synthetic outdoor map (vsearch_maps outdoor), and prints a map's
// facts (vsearch_maps info). The maps themselves are made by map_making.cpp (vsearch_map_making).
// Exit codes: 0 done, 2 bad input (the message names the argument or the file), 1 anything else.
#include "map_making.hpp"
#include "vsearch/core/cli.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace vc = vsearch::core;
namespace vm = vsearch::maps;

namespace {

constexpr const char* kUsage =
    "usage: vsearch_maps info IN.bt\n"
    "       vsearch_maps variant IN.bt OUT.bt [--shift-z DZ] [--tilt-deg A] [--stray N [--stray-depth D]]\n"
    "                    [--uneven AMP [--patch SIZE] [--smooth]] [--empty-region X,Y[,R]|centre] [--seed S]\n"
    "       vsearch_maps outdoor OUT.bt [--size X,Y,Z] [--resolution R] [--seed S] [--buildings N] [--trees N]\n"
    "                    [--hills AMP]\n"
    "       vsearch_maps bad no-floor|no-free|huge OUT.bt [--resolution R]\n"
    "       vsearch_maps [info|variant|outdoor|bad] --help\n"
    "Writes test maps as OctoMap binary trees (.bt, occupied/free only): hard variants of a real map and a\n"
    "large synthetic outdoor map; prints a map's facts.\n";

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::uint64_t parse_seed(const vc::Cli& cli, const std::string& program) {
  const std::string v = cli.get("seed");
  bool ok = !v.empty() && v.find_first_not_of("0123456789") == std::string::npos;
  std::uint64_t seed = 0;
  if (ok) {
    try {
      seed = std::stoull(v);
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok) throw BadInput(program + ": --seed = '" + v + "' is not a non-negative integer");
  return seed;
}

// One stream per random part, so that adding one option leaves another's result as it was.
std::mt19937_64 stream(std::uint64_t seed, unsigned part) {
  std::seed_seq seq{static_cast<unsigned>(seed & 0xFFFFFFFFu), static_cast<unsigned>(seed >> 32), part};
  return std::mt19937_64(seq);
}

vm::MapPtr read_input(const std::string& program, const std::string& path) {
  try {
    return vm::read_map(path);
  } catch (const vm::MapError& e) {
    throw BadInput(program + ": IN.bt: " + e.what());
  }
}

void write_output(const std::string& program, vm::MapPtr& map, const std::string& path) {
  try {
    vm::write_map(*map, path);
  } catch (const vm::MapError& e) {
    throw BadInput(program + ": OUT.bt: " + e.what());
  }
}

// OUT.bt's folder must exist before any work is done.
void check_output(const std::string& program, const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw BadInput(program + ": OUT.bt: " + path + ": no such folder " + dir.string());
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int info(int argc, char** argv) {
  const std::string program = "vsearch_maps info";
  vc::Cli cli("vsearch_maps info IN.bt",
              "Prints a map's resolution, metric bounds, leaves, occupied and free voxels (at the finest\n"
              "resolution) and a histogram of occupied voxel centre heights in 0.25 m bins.");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  if (cli.positional().empty()) throw BadInput(program + ": the map IN.bt is required");
  if (cli.positional().size() > 1) throw BadInput(program + ": unexpected argument '" + cli.positional()[1] + "'");
  const std::string in = cli.positional()[0];
  vm::MapPtr map = read_input(program, in);
  std::printf("file        %s\n%s", in.c_str(), vm::info_text(vm::map_info(*map)).c_str());
  return 0;
}

int variant(int argc, char** argv) {
  const std::string program = "vsearch_maps variant";
  vc::Cli cli("vsearch_maps variant IN.bt OUT.bt",
              "Writes a hard variant of a real map. The options combine and apply in this order: --shift-z,\n"
              "--tilt-deg, --stray, --uneven, --empty-region. Every voxel keeps its state (occupied or free) and\n"
              "the input's resolution; voxels moved onto one voxel: occupied wins. --uneven's tiles are\n"
              "independent, so the steps at tile edges (up to 2 AMP) exceed a robot's step limit and become\n"
              "obstacles; with --smooth the offsets are the tiles' corners', interpolated in between: a\n"
              "continuous floor (at most a voxel between neighbouring columns) that a robot walks.\n"
              "Each random part has its own stream from --seed (std::mt19937_64, deterministic).");
  cli.option("shift-z", "", "move the whole map by DZ metres in z (rounded to whole voxels; e.g. -0.5)")
      .option("tilt-deg", "", "rotate the whole map by A degrees about the y axis through its centre (|A| <= 45; "
                              "A > 0: a floor falls towards +x)")
      .option("stray", "", "add N isolated occupied voxels below the floor: x, y within the map's bounds, z in "
                           "[lowest occupied z - D, lowest occupied z - 0.1]")
      .option("stray-depth", "1.0", "D for --stray, metres (>= 0.1)")
      .option("uneven", "", "move every voxel of each SIZE x SIZE m tile in z by the tile's own offset, uniform in "
                            "[-AMP, AMP] metres rounded to whole voxels")
      .option("patch", "2.0", "SIZE for --uneven, metres")
      .flag("smooth", "--uneven with the offsets at the tiles' corners, interpolated bilinearly in between")
      .option("empty-region", "", "delete every voxel (occupied and free, all heights) within R of (X, Y) in x, y: "
                                  "X,Y[,R] (R default 1.5) or 'centre' (the centre of the map's x, y bounds)")
      .option("seed", "1", "seed of the random parts (--stray, --uneven)");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  const auto& pos = cli.positional();
  if (pos.size() < 2) throw BadInput(program + ": IN.bt and OUT.bt are required");
  if (pos.size() > 2) throw BadInput(program + ": unexpected argument '" + pos[2] + "'");
  // Every option is checked before the map is read.
  const std::uint64_t seed = parse_seed(cli, program);
  const bool shift = cli.has("shift-z"), tilt = cli.has("tilt-deg"), stray = cli.has("stray"), uneven = cli.has("uneven"),
             empty = cli.has("empty-region");
  const double dz = shift ? cli.get_double("shift-z") : 0;
  const double tilt_deg = tilt ? cli.get_double("tilt-deg") : 0;
  if (std::abs(tilt_deg) > 45) throw BadInput(program + ": --tilt-deg = " + cli.get("tilt-deg") + " must be within [-45, 45]");
  const int n_stray = stray ? cli.get_int("stray") : 0;
  if (n_stray < 0 || n_stray > 10000000) throw BadInput(program + ": --stray = " + cli.get("stray") + " must be within [0, 1e7]");
  const double stray_depth = cli.get_double("stray-depth");
  if (stray_depth < 0.1) throw BadInput(program + ": --stray-depth = " + cli.get("stray-depth") + " must be >= 0.1");
  const double amp = uneven ? cli.get_double("uneven") : 0;
  if (amp < 0) throw BadInput(program + ": --uneven = " + cli.get("uneven") + " must be >= 0");
  const double patch = cli.get_double("patch");
  if (patch <= 0) throw BadInput(program + ": --patch = " + cli.get("patch") + " must be > 0");
  bool empty_centre = false;
  double ex = 0, ey = 0, er = 1.5;
  if (empty) {
    const std::string v = cli.get("empty-region");
    if (v == "centre" || v == "center") {
      empty_centre = true;
    } else {
      const std::vector<double> xyr = vc::parse_doubles(v, program + ": --empty-region");
      if (xyr.size() < 2 || xyr.size() > 3) throw BadInput(program + ": --empty-region = '" + v + "' must be X,Y or X,Y,R or centre");
      ex = xyr[0];
      ey = xyr[1];
      if (xyr.size() == 3) er = xyr[2];
    }
    if (er <= 0) throw BadInput(program + ": --empty-region = '" + v + "': R must be > 0");
  }

  check_output(program, pos[1]);
  const auto t0 = std::chrono::steady_clock::now();
  vm::MapPtr map = read_input(program, pos[0]);
  std::vector<std::string> done;
  std::string what;
  try {
    if (shift) {
      map = vm::shift_z(*map, dz, &what);
      done.push_back(what);
    }
    if (tilt) {
      map = vm::tilt_about_y(*map, tilt_deg, &what);
      done.push_back(what);
    }
    if (stray) {
      auto rng = stream(seed, 1);
      vm::add_stray(*map, n_stray, stray_depth, rng, &what);
      done.push_back(what);
    }
    if (uneven) {
      auto rng = stream(seed, 2);
      map = vm::make_uneven(*map, amp, patch, rng, &what, cli.has("smooth"));
      done.push_back(what);
    }
    if (empty) {
      if (empty_centre) std::tie(ex, ey) = vm::xy_centre(*map);
      map = vm::empty_region(*map, ex, ey, er, &what);
      done.push_back(what);
    }
  } catch (const vm::MapError& e) {
    throw BadInput(program + ": " + e.what());
  }
  write_output(program, map, pos[1]);
  std::string steps;
  for (const auto& s : done) steps += (steps.empty() ? "" : "; ") + s;
  if (steps.empty()) steps = "unchanged";
  std::printf("wrote %s from %s (%s) in %.1f s: %s\n", pos[1].c_str(), pos[0].c_str(), steps.c_str(), seconds_since(t0),
              vm::summary_line(vm::map_info(*map)).c_str());
  return 0;
}

int outdoor(int argc, char** argv) {
  const std::string program = "vsearch_maps outdoor";
  const vm::OutdoorOptions defaults;
  vc::Cli cli("vsearch_maps outdoor OUT.bt",
              "Writes a large synthetic outdoor map centred on (0, 0): a smooth terrain (a few plane waves, |height| <=\n"
              "--hills, steepest slope under 4.5 %) as occupied ground two voxels thick, free air from the ground up\n"
              "to ground + 3 m everywhere outside buildings (as if scanned; above that, below the ground and inside\n"
              "buildings is unknown), hollow box buildings (6..20 m sides, 4..15 m tall, walls one voxel thick and\n"
              "a roof, base at the lowest terrain under them, none within 8 m of the centre) and trees (a 0.4 m\n"
              "square trunk of 2..4 m and a solid crown of radius 1.5..3 m, clear of buildings, none within 5 m of\n"
              "the centre). z spans -hills - 1 .. size z.");
  cli.option("size", "200,200,20", "X,Y,Z extent in metres (x in [-X/2, X/2], y in [-Y/2, Y/2])")
      .option("resolution", "0.2", "voxel size in metres")
      .option("seed", "1", "seed of the terrain and the layout (std::mt19937_64, deterministic)")
      .option("buildings", std::to_string(defaults.buildings), "number of buildings")
      .option("trees", std::to_string(defaults.trees), "number of trees")
      .option("hills", "1.5", "the terrain's amplitude in metres");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  const auto& pos = cli.positional();
  if (pos.empty()) throw BadInput(program + ": OUT.bt is required");
  if (pos.size() > 1) throw BadInput(program + ": unexpected argument '" + pos[1] + "'");
  vm::OutdoorOptions o;
  const std::vector<double> size = vc::parse_doubles(cli.get("size"), program + ": --size");
  if (size.size() != 3) throw BadInput(program + ": --size = '" + cli.get("size") + "' must be X,Y,Z");
  o.size_x = size[0];
  o.size_y = size[1];
  o.size_z = size[2];
  o.resolution = cli.get_double("resolution");
  o.seed = parse_seed(cli, program);
  o.buildings = cli.get_int("buildings");
  o.trees = cli.get_int("trees");
  o.hills = cli.get_double("hills");

  check_output(program, pos[0]);
  const auto t0 = std::chrono::steady_clock::now();
  vm::OutdoorLayout layout;
  vm::MapPtr map;
  try {
    map = vm::make_outdoor(o, &layout);
  } catch (const vm::MapError& e) {
    throw BadInput(program + ": " + e.what());
  }
  write_output(program, map, pos[0]);
  const double took = seconds_since(t0);
  double steepest = 0;
  const double step = std::max(o.resolution, std::max(o.size_x, o.size_y) / 400);
  for (double x = -o.size_x / 2; x <= o.size_x / 2; x += step)
    for (double y = -o.size_y / 2; y <= o.size_y / 2; y += step) steepest = std::max(steepest, layout.terrain.slope(x, y));
  std::printf("wrote %s: outdoor %g x %g x %g m at %g m, seed %llu, %zu of %d buildings, %zu of %d trees, hills %g m "
              "(steepest slope %.1f %%), free air to ground + %g m, in %.1f s: %s\n",
              pos[0].c_str(), o.size_x, o.size_y, o.size_z, o.resolution, static_cast<unsigned long long>(o.seed),
              layout.buildings.size(), o.buildings, layout.trees.size(), o.trees, o.hills, 100 * steepest, o.air, took,
              vm::summary_line(vm::map_info(*map)).c_str());
  return 0;
}

int bad(int argc, char** argv) {
  const std::string program = "vsearch_maps bad";
  vc::Cli cli("vsearch_maps bad KIND OUT.bt",
              "Writes a map that a mission must refuse with one clear line: no-floor (free space only), no-free (a\n"
              "solid block filling its bounds), huge (two floor patches 4 km apart: no grid holds them).");
  cli.option("resolution", "0.1", "voxel size in metres");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  const auto& pos = cli.positional();
  if (pos.size() != 2) throw BadInput(program + ": KIND and OUT.bt are required");
  check_output(program, pos[1]);
  vm::MapPtr map = vm::make_bad(pos[0], cli.get_double("resolution"));
  write_output(program, map, pos[1]);
  std::printf("wrote %s: %s, %s\n", pos[1].c_str(), pos[0].c_str(), vm::summary_line(vm::map_info(*map)).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  try {
    if (cmd == "info") return info(argc, argv);
    if (cmd == "variant") return variant(argc, argv);
    if (cmd == "outdoor") return outdoor(argc, argv);
    if (cmd == "bad") return bad(argc, argv);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    std::cerr << (cmd.empty() ? std::string("vsearch_maps: a command is required") : "vsearch_maps: unknown command '" + cmd + "'")
              << "\n"
              << kUsage;
    return 2;
  } catch (const BadInput& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const vc::CliError& e) {  // unknown option, missing value, not a number
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const vm::MapError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vsearch_maps " << cmd << ": " << e.what() << "\n";
    return 1;
  }
}
