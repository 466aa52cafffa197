// vsearch explore and vsearch search: the missions across all services (see mission.cpp).
#pragma once

namespace vsearch::launcher {

int explore_main(int argc, char** argv);
int search_main(int argc, char** argv);

}  // namespace vsearch::launcher
