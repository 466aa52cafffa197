// map_server: the versioned map of record (see map_server_node.hpp).
#include "map_server_node.hpp"

#include "vsearch/core/service_main.hpp"

#include <cmath>

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<map_server::MapServerConfig, map_server::MapServerNode>(
      argc, argv, "map_server",
      "The map of record: integrates depth clouds, publishes versions, deltas, snapshots.",
      [](core::Cli& cli) {
        cli.option("state-dir", "", "directory to persist the map in and restore it from")
            .option("export-dir", "",
                    "directory a \"save\" request may write in (default: the state directory)")
            .option("bounds", "",
                    "the environment's box xmin,ymin,zmin,xmax,ymax,zmax (unknown % on map/info)")
            .option("coverage-mask", "",
                    ".bt of the voxels observable from the reachable area (needs --bounds)")
            .flag("target-search",
                  "keep the target probability p(v, t), updated with recognizer/detections (needs --bounds)")
            .option(
                "support-depth", "",
                "metres: a voxel with only known free space this far below cannot hold the target (0: off)")
            .option("object-size", "",
                    "metres: the object's largest horizontal extent; where the map shows a thing this size, "
                    "p is --thing-evidence times higher (0: off)")
            .option("thing-evidence", "",
                    "how much likelier the map shows a thing of the object's size where the target is than "
                    "where it is not (>= 1; default 50)")
            .option("detector-range", "",
                    "the detector model of p's update: rmin,rmax[,r0] in metres (r0: full resolution up to "
                    "there; default rmin)")
            .option("detector-elevation", "",
                    "full,zero in degrees: views steeper than full detect less, from zero on nothing "
                    "(default: 90,90, off)");
      },
      [](const core::Cli& cli, map_server::MapServerConfig& cfg) {
        if (cli.has("state-dir")) cfg.state_dir = cli.get("state-dir");
        if (cli.has("export-dir")) cfg.export_dir = cli.get("export-dir");
        if (cli.has("bounds")) {
          const std::vector<double> b = core::parse_doubles(cli.get("bounds"), "--bounds");
          if (b.size() != 6) throw core::CliError("--bounds needs 6 numbers: xmin,ymin,zmin,xmax,ymax,zmax");
          cfg.bounds_min.assign(b.begin(), b.begin() + 3);
          cfg.bounds_max.assign(b.begin() + 3, b.end());
        }
        if (cli.has("coverage-mask")) cfg.coverage_mask = cli.get("coverage-mask");
        if (cli.has("target-search")) cfg.target_search = true;
        if (cli.has("support-depth")) cfg.target.support_depth = cli.get_double("support-depth");
        if (cli.has("object-size")) cfg.target.object_size = cli.get_double("object-size");
        if (cli.has("thing-evidence")) cfg.target.thing_evidence = cli.get_double("thing-evidence");
        if (cli.has("detector-range")) {
          const std::vector<double> r = core::parse_doubles(cli.get("detector-range"), "--detector-range");
          if (r.size() != 2 && r.size() != 3)
            throw core::CliError("--detector-range needs 2 or 3 numbers: rmin,rmax[,r0]");
          cfg.target.detector.rmin = r[0];
          cfg.target.detector.rmax = r[1];
          if (r.size() == 3) cfg.target.detector.rho_range = r[2];
        }
        if (cli.has("detector-elevation")) {
          const std::vector<double> e = core::parse_doubles(cli.get("detector-elevation"), "--detector-elevation");
          if (e.size() != 2)
            throw core::CliError("--detector-elevation needs 2 numbers: full,zero (degrees)");
          cfg.target.detector.elevation_full = e[0] * M_PI / 180;
          cfg.target.detector.elevation_zero = e[1] * M_PI / 180;
        }
      });
}
