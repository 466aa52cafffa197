// The schemas of recorded channels: vsearch's IDL, known at build time, as MCAP "omgidl"
// schemas (the whole IDL text, every type's name fully qualified, e.g. vsearch::msg::RobotState),
// and the QoS of each topic of bus/topics.hpp (profile names of deploy/qos).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace vsearch::record {

// All of idl/*.idl, common.idl first, #include lines dropped (generated at configure time).
const char* idl_text();
// The fully qualified names of the structs the IDL defines ("vsearch::msg::RobotState", ...).
const std::vector<std::string>& idl_type_names();
bool is_idl_type(const std::string& type_name);

// The QoS profile bus/topics.hpp gives a topic ("state", "stream", ...; rating/job/<id>:
// "stream"), or nothing for a topic vsearch does not know.
std::optional<std::string> known_qos_profile(const std::string& topic);

// Whether topic is among topics (exact names; a name ending in '/' is a prefix); empty: all.
bool topic_selected(const std::vector<std::string>& topics, const std::string& topic);

// The sensor side of the system, what the robot produces (sim_plant, hrp2_gateway): what a
// replay feeds so that the live map server, visibility map, planner and workers recompute.
const std::vector<std::string>& sensor_topics();

}  // namespace vsearch::record
