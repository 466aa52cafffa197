// vsearch lookaround: the perception loop's first mission (see lookaround.cpp).
#pragma once

namespace vsearch::launcher {

int lookaround_main(int argc, char** argv);

}  // namespace vsearch::launcher
