// Schemas and topic QoS for recordings (see schemas.hpp).
#include "vsearch/record/schemas.hpp"

#include "vsearch/bus/topics.hpp"

#include <algorithm>
#include <regex>

namespace vsearch::record {

const std::vector<std::string>& idl_type_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    // Module nesting is vsearch { msg { ... } } throughout idl/: every struct is vsearch::msg::X.
    const std::string text = idl_text();
    const std::regex re(R"((?:^|\n)\s*struct\s+([A-Za-z_][A-Za-z0-9_]*))");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
      out.push_back("vsearch::msg::" + (*it)[1].str());
    return out;
  }();
  return names;
}

bool is_idl_type(const std::string& type_name) {
  const auto& n = idl_type_names();
  return std::find(n.begin(), n.end(), type_name) != n.end();
}

std::optional<std::string> known_qos_profile(const std::string& topic) {
  for (const auto& t : bus::kAllTopics)
    if (topic == t.name) return std::string(t.qos);
  if (topic.rfind(bus::kRatingJobPrefix, 0) == 0) return std::string(bus::kRatingJobQos);
  return std::nullopt;
}

bool topic_selected(const std::vector<std::string>& topics, const std::string& topic) {
  if (topics.empty()) return true;
  for (const auto& t : topics)
    if (t == topic || (!t.empty() && t.back() == '/' && topic.rfind(t, 0) == 0)) return true;
  return false;
}

const std::vector<std::string>& sensor_topics() {
  static const std::vector<std::string> topics = {bus::kRobotState.name, bus::kCommandResult.name, bus::kSensorCloud.name,
                                                  bus::kSensorImage.name, bus::kViewReached.name};
  return topics;
}

}  // namespace vsearch::record
