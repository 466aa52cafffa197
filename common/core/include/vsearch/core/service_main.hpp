// The main() of a service: --config FILE (JSON, keys as --print-config prints them), --domain N,
// --robot FILE (the robot description, for services whose Config has apply_robot()),
// --print-config, --help; then the node runs until SIGINT / SIGTERM. Config needs
// from_json(json), to_json(), validate() and a `domain` member; Node(Config) and run().
// The robot's constants (camera, visual plane, footprint, ...) come only from the robot
// description: apply_robot(const RobotDescription&) sets them, after the config file.
#pragma once

#include "vsearch/core/cli.hpp"
#include "vsearch/core/config.hpp"
#include "vsearch/core/log.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/core/signals.hpp"

#include <functional>
#include <iostream>
#include <type_traits>

namespace vsearch::core {

namespace detail {
template <typename C, typename = void>
struct takes_robot : std::false_type {};
template <typename C>
struct takes_robot<C, std::void_t<decltype(std::declval<C&>().apply_robot(std::declval<const RobotDescription&>()))>>
    : std::true_type {};
}  // namespace detail

template <typename Config, typename Node>
int service_main(int argc, char** argv, const char* name, const char* about,
                 const std::function<void(Cli&)>& more_options = {},
                 const std::function<void(const Cli&, Config&)>& apply_options = {}) {
  set_log_name(name);
  Cli cli(name, about);
  cli.option("config", "", "JSON config file (keys as printed by --print-config)")
      .option("domain", "-1", "DDS domain id (-1: $VSEARCH_DOMAIN_ID or 0)")
      .flag("print-config", "print the effective config and exit");
  add_secure_option(cli);
  if constexpr (detail::takes_robot<Config>::value)
    cli.option("robot", VSEARCH_DEPLOY_DIR "/robots/hrp2.json", "robot description (JSON): camera, head, footprint, speeds");
  if (more_options) more_options(cli);
  try {
    cli.parse(argc, argv);
    if (cli.help_requested()) {
      std::cout << cli.help();
      return 0;
    }
    Config cfg = cli.has("config") ? Config::from_json(read_json_file(cli.get("config"))) : Config{};
    if constexpr (detail::takes_robot<Config>::value) {
      const RobotDescription robot = RobotDescription::load(cli.get("robot"));
      cfg.apply_robot(robot);
      if (!cli.has("print-config")) log_info("robot '", robot.name, "' from ", cli.get("robot"));
    }
    if (apply_options) apply_options(cli, cfg);
    cfg.domain = cli.get_int("domain");
    cfg.validate();
    if (cli.has("print-config")) {
      std::cout << cfg.to_json().dump(2) << "\n";
      return 0;
    }
    apply_secure_option(cli);
    install_stop_handler();
    Node node(cfg);
    node.run();
  } catch (const std::exception& e) {
    log_error(e.what());
    return 1;
  }
  return 0;
}

}  // namespace vsearch::core
