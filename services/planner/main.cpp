// planner: chooses the next view from the visibility map's candidates (see planner_node.hpp).
// GCC 12 takes the inlined config's strings for maybe-uninitialized in service_main (a false
// positive that comes and goes with PlannerNode's size); the config is value-initialised.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "planner_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<planner::PlannerConfig, planner::PlannerNode>(
      argc, argv, "planner",
      "Chooses the next view: examines the visibility map's candidates, has the rating workers rate\n"
      "them, and publishes the best one with an A* path on planner/next_view. With --state-dir the\n"
      "mission is persisted there, and a planner restarted on it goes on with the mission.",
      [](core::Cli& cli) { cli.option("state-dir", "", "persist the mission here (mission.json); a restart goes on from it"); },
      [](const core::Cli& cli, planner::PlannerConfig& cfg) {
        if (cli.has("state-dir")) cfg.state_dir = cli.get("state-dir");
      });
}
