// recognizer: the recognition function of paper §III-H as a service (see recognizer_node.hpp).
#include "recognizer_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<recognizer::RecognizerConfig, recognizer::RecognizerNode>(
      argc, argv, "recognizer",
      "Finds the object model in each camera image (SIFT, depth, ratio test, RANSAC rigid pose) and publishes\n"
      "the poses with their likelihood, and the frustum it looked into (a miss counts too).",
      [](core::Cli& cli) {
        cli.option("object", "", "the object model file (vsearch_model build); required")
            .option("range", "", "the detector's range rmin,rmax in metres (the frustum a miss covers)");
      },
      [](const core::Cli& cli, recognizer::RecognizerConfig& cfg) {
        if (cli.has("object")) cfg.model = cli.get("object");
        if (cli.has("range")) {
          const std::vector<double> r = core::parse_doubles(cli.get("range"), "--range");
          if (r.size() != 2) throw core::CliError("--range needs 2 numbers: rmin,rmax");
          cfg.rmin = r[0];
          cfg.rmax = r[1];
        }
      });
}
