// stereo: the stereo head's depth from its rectified pairs (see stereo_node.hpp).
#include "stereo_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<stereo_service::StereoConfig, stereo_service::StereoNode>(
      argc, argv, "stereo",
      "Turns each view's rectified stereo pair (sensor/stereo) into its depth cloud (sensor/cloud; "
      "StereoSGBM)\n"
      "and, with --images, its left image with that depth (sensor/image) for the recognizer.",
      [](core::Cli& cli) {
        cli.flag("images", "publish the left image with the pair's depth for views to recognise in");
      },
      [](const core::Cli& cli, stereo_service::StereoConfig& cfg) {
        if (cli.has("images")) cfg.images = true;
      });
}
