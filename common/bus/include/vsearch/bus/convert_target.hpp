// Message adapters for the target probability (map/target_probability): its grid to and from
// probability::ProbabilityGrid, so that the grid's layout is defined once (common/probability).
#pragma once

#include "vsearch/probability/target_probability.hpp"

#include <vsearch/msg/world_map.h>

namespace vsearch::bus {

// The grid's geometry and p (as float); header, version and view_id are the caller's.
msg::TargetProbability to_msg(const probability::ProbabilityGrid& g);
// The grid as the message holds it, unchecked: call validate() on it before use.
probability::ProbabilityGrid from_msg(const msg::TargetProbability& m);

}  // namespace vsearch::bus
