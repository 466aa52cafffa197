// JSON forms of the target belief and the map info (see convert_json.hpp).
#include "vsearch/bus/convert_json.hpp"

#include <cmath>
#include <stdexcept>

namespace vsearch::bus {

namespace {
double finite(const nlohmann::json& j, const char* key) {
  const double v = j.at(key).get<double>();
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(key) + " is not finite");
  return v;
}
}  // namespace

nlohmann::json places_to_json(const msg::TargetBelief& b) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& q : b.places()) a.push_back({q.x(), q.y(), q.z(), q.mass(), q.concentration()});
  return a;
}

nlohmann::json to_json(const msg::TargetBelief& b) {
  return {{"version", b.version()},
          {"view_id", b.view_id()},
          {"detected", b.detected()},
          {"detections", b.detections()},
          {"has_position", b.has_position()},
          {"best", {b.best_x(), b.best_y(), b.best_z()}},
          {"confidence", b.confidence()},
          {"confidence_radius", b.confidence_radius()},
          {"max_voxel_p", b.max_voxel_p()},
          {"detection_prior", b.detection_prior()},
          {"likelihood", b.likelihood()},
          {"inliers", b.inliers()},
          {"places", places_to_json(b)}};
}

msg::TargetBelief belief_from_json(const nlohmann::json& j) {
  msg::TargetBelief b;
  b.version(j.at("version").get<std::uint64_t>());
  b.view_id(j.at("view_id").get<std::uint64_t>());
  b.detected(j.at("detected").get<bool>());
  b.detections(j.at("detections").get<std::uint32_t>());
  b.has_position(j.at("has_position").get<bool>());
  const auto& best = j.at("best");
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(best.at(k).get<double>())) throw std::invalid_argument("best is not finite");
  b.best_x(best.at(0).get<double>());
  b.best_y(best.at(1).get<double>());
  b.best_z(best.at(2).get<double>());
  b.confidence(finite(j, "confidence"));
  b.confidence_radius(finite(j, "confidence_radius"));
  b.max_voxel_p(finite(j, "max_voxel_p"));
  b.detection_prior(finite(j, "detection_prior"));
  b.likelihood(finite(j, "likelihood"));
  b.inliers(j.at("inliers").get<std::uint32_t>());
  if (j.contains("places")) {  // [x, y, z, mass, concentration] each; absent in files of earlier versions
    std::vector<msg::MassPlace> places;
    for (const auto& e : j.at("places")) {
      if (places.size() >= 16) throw std::invalid_argument("places: more than 16");
      msg::MassPlace q;
      for (int k = 0; k < 5; ++k)
        if (!std::isfinite(e.at(k).get<double>())) throw std::invalid_argument("places: a value is not finite");
      q.x(e.at(0).get<double>());
      q.y(e.at(1).get<double>());
      q.z(e.at(2).get<double>());
      q.mass(e.at(3).get<double>());
      q.concentration(e.at(4).get<double>());
      places.push_back(q);
    }
    b.places(std::move(places));
  }
  return b;
}

nlohmann::json to_json(const msg::MapInfo& i) {
  return {{"version", i.header().map_version()},
          {"view_id", i.view_id()},
          {"revealed", i.revealed()},
          {"known_in_bounds", i.known_in_bounds()},
          {"bounds_voxels", i.bounds_voxels()},
          {"unknown_percent", i.unknown_percent()},
          {"observable_unknown_percent", i.observable_unknown_percent()},
          {"occupied", i.occupied()},
          {"free", i.free()}};
}

msg::MapInfo map_info_from_json(const nlohmann::json& j) {
  msg::MapInfo i;
  i.header().map_version(j.at("version").get<std::uint64_t>());
  i.view_id(j.at("view_id").get<std::uint64_t>());
  i.revealed(j.at("revealed").get<std::uint64_t>());
  i.known_in_bounds(j.at("known_in_bounds").get<std::uint64_t>());
  i.bounds_voxels(j.at("bounds_voxels").get<std::uint64_t>());
  i.unknown_percent(finite(j, "unknown_percent"));
  i.observable_unknown_percent(finite(j, "observable_unknown_percent"));
  i.occupied(j.at("occupied").get<std::uint64_t>());
  i.free(j.at("free").get<std::uint64_t>());
  return i;
}

}  // namespace vsearch::bus
