// Local maxima of the visibility map (paper §II-D): non-maximum suppression with a window of
// 9 cells in x, y and 3 bins in pan, tilt (pan wraps around, tilt does not), over the
// reachable area only; and clusters, the sum over orientations per cell (paper Fig. 2).
//
// Rule: a configuration c is a candidate when it is reachable, visibility(c) > 0, no reachable
// configuration in its window has a higher visibility, and no candidate already taken in its
// window has the same visibility (ties go to the earlier in (visibility desc, index asc) order).
#pragma once

#include "vsearch/visibility/visibility_map.hpp"

#include <cstdint>
#include <vector>

namespace vsearch::visibility {

struct LocalMaximaParams {
  int window_xy = 9;           // cells, odd
  int window_orientation = 3;  // bins, odd
  std::size_t max_candidates = 0;  // 0: all
  // Threads, each over a share of the rows (the result does not depend on it): 0 = the machine's
  // cores, at most kDefaultThreads.
  static constexpr int kDefaultThreads = 4;
  int threads = 0;
};

struct Candidate {
  int ix = 0, iy = 0, k = 0, j = 0;  // cell and pan / tilt bins
  std::uint32_t visibility = 0;
};

// reachable: one byte per grid cell (iy * nx + ix), nonzero = reachable; empty = every cell.
// Candidates sorted by visibility (desc), then index.
std::vector<Candidate> local_maxima(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                                    const LocalMaximaParams& params = {});
// The reference: the same rule by visiting each configuration's whole window.
std::vector<Candidate> local_maxima_reference(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable,
                                              const LocalMaximaParams& params = {});
// Cluster visibility per cell (iy * nx + ix), 0 outside the reachable area.
std::vector<std::uint64_t> clusters(const VisibilityMap& map, const std::vector<std::uint8_t>& reachable);

}  // namespace vsearch::visibility
