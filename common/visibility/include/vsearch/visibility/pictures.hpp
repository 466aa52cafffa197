// Pictures of the visibility map as PNG (OpenCV): the cluster visibility heat map over the
// room's top view, as the paper's Fig. 2, and the candidates drawn on it.
#pragma once

#include "vsearch/visibility/local_maxima.hpp"
#include "vsearch/world_model/projection.hpp"

#include <string>
#include <vector>

namespace vsearch::visibility {

struct PictureInputs {
  const VisibilityMap* map = nullptr;
  const world::Grid2D* obstacles = nullptr;       // top view: obstacles dark, free light, unknown grey
  const std::vector<std::uint8_t>* reachable = nullptr;
  const std::vector<Candidate>* candidates = nullptr;
  double robot_x = 0.0, robot_y = 0.0;
  int scale = 4;  // pixels per cell
};

// Writes <dir>/clusters.png (heat map of the cluster visibility over the reachable area) and
// <dir>/candidates.png (the candidates as arrows in their pan direction, on the top view), each
// under a title line and with a colour bar at its right: the clusters' jet colours from 0 to the
// largest cluster visibility, the arrows' blue to red from 0 to the best candidate's visibility.
// Returns the paths written; throws std::runtime_error naming the file it could not write.
std::vector<std::string> write_pictures(const std::string& dir, const PictureInputs& in);

}  // namespace vsearch::visibility
