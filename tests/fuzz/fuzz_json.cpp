// libFuzzer target: the JSON the services and the launcher read from files: robot descriptions
// (core::RobotDescription), scenes (sim::Scene::from_json) and the config reader every service's
// config goes through (core::ConfigReader: types, ranges, unknown keys), with the first byte
// picking which. A refusal (nlohmann::json::exception, core::ConfigError, std::invalid_argument,
// ...) is fine; a crash, a sanitizer report or a hang is a bug. Seeds: tests/fuzz/corpus/fuzz_json
// (the robot and scenes of deploy/, configs).
#include "vsearch/core/config.hpp"
#include "vsearch/core/robot_description.hpp"
#include "vsearch/sim/scene.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const int which = data[0] % 3;
  try {
    const auto j = nlohmann::json::parse(data + 1, data + size);
    if (which == 0) {
      const auto r = vsearch::core::RobotDescription::from_json(j);
      r.validate();
    } else if (which == 1) {
      const auto s = vsearch::sim::Scene::from_json(j);
      (void)s.bounds_min();
    } else {
      vsearch::core::ConfigReader r(j, "fuzz");
      double d = 0;
      int i = 0;
      std::uint64_t u = 0;
      bool b = false;
      std::string str;
      std::vector<double> v;
      r.get("a", d);
      r.get("b", i);
      r.get("c", u);
      r.get("d", b);
      r.get("e", str);
      r.get("f", v);
      r.finish();
    }
  } catch (const std::exception&) {
  }
  return 0;
}
