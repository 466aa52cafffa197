// vsearch live: the live view for Foxglove (live.cpp).
#pragma once

namespace vsearch::launcher {

int live_main(int argc, char** argv);

}  // namespace vsearch::launcher
