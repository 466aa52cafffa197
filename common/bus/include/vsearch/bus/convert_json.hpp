// JSON forms of the messages a service keeps across its own restart or hands over in a reply:
// the target belief (map/target_belief) and a map version's info (map/info). The planner's
// mission checkpoint holds beliefs in this form, the map server's "view" request answers in it.
// The *_from_json functions throw nlohmann::json::exception (a missing or mistyped field) or
// std::invalid_argument (a value that is not finite).
#pragma once

#include <vsearch/msg/world_map.h>

#include <nlohmann/json.hpp>

namespace vsearch::bus {

nlohmann::json to_json(const msg::TargetBelief& b);
// The belief's places alone: [[x, y, z, mass, concentration], ...] (to_json's "places").
nlohmann::json places_to_json(const msg::TargetBelief& b);
msg::TargetBelief belief_from_json(const nlohmann::json& j);
nlohmann::json to_json(const msg::MapInfo& info);  // the header's map_version as "version"
msg::MapInfo map_info_from_json(const nlohmann::json& j);

}  // namespace vsearch::bus
