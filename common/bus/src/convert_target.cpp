// Target probability messages <-> probability::ProbabilityGrid (see convert_target.hpp).
#include "vsearch/bus/convert_target.hpp"

#include <limits>

namespace vsearch::bus {

msg::TargetProbability to_msg(const probability::ProbabilityGrid& g) {
  msg::TargetProbability m;
  m.origin_x(g.origin.x());
  m.origin_y(g.origin.y());
  m.origin_z(g.origin.z());
  m.resolution(g.resolution);
  m.nx(static_cast<std::uint32_t>(g.nx));
  m.ny(static_cast<std::uint32_t>(g.ny));
  m.nz(static_cast<std::uint32_t>(g.nz));
  m.p(std::vector<float>(g.p.begin(), g.p.end()));
  return m;
}

probability::ProbabilityGrid from_msg(const msg::TargetProbability& m) {
  // Sizes beyond int become 0 (an inconsistent grid validate() names) rather than wrapping.
  auto size = [](std::uint32_t n) { return n > static_cast<std::uint32_t>(std::numeric_limits<int>::max()) ? 0 : static_cast<int>(n); };
  probability::ProbabilityGrid g;
  g.origin = {m.origin_x(), m.origin_y(), m.origin_z()};
  g.resolution = m.resolution();
  g.nx = size(m.nx());
  g.ny = size(m.ny());
  g.nz = size(m.nz());
  g.p.assign(m.p().begin(), m.p().end());
  return g;
}

}  // namespace vsearch::bus
