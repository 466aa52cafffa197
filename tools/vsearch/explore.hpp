// vsearch explore: the exploration mission of the paper's §IV-A across all services (see explore.cpp).
#pragma once

namespace vsearch::launcher {

int explore_main(int argc, char** argv);

}  // namespace vsearch::launcher
