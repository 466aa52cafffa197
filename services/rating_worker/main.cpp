// rating_worker: rates candidate views for the planner (see rating_worker_node.hpp).
#include "rating_worker_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<rating_worker::RatingWorkerConfig, rating_worker::RatingWorkerNode>(
      argc, argv, "rating_worker",
      "Rates candidate views (DP, Imin, Imax, NI) on its replica of the map, for the planner; any number\n"
      "of workers, started in any order, on any host.",
      [](core::Cli& cli) { cli.option("id", "", "worker id (default <hostname>-<pid>); names its job topic"); },
      [](const core::Cli& cli, rating_worker::RatingWorkerConfig& cfg) {
        if (cli.has("id")) cfg.worker_id = cli.get("id");
      });
}
