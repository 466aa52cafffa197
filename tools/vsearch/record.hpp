// vsearch record and vsearch replay (record.cpp; the replay's --recompute: replay.cpp).
#pragma once

#include "vsearch/core/cli.hpp"
#include "vsearch/record/mcap.hpp"

#include <string>
#include <vector>

namespace vsearch::launcher {

int record_main(int argc, char** argv);
int replay_main(int argc, char** argv);
// vsearch replay FILE --recompute: fresh services, the recorded sensor side, decisions compared.
int recompute(const record::McapFile& file, const core::Cli& cli);
// vsearch replay FILE --pictures DIR: the mission's pictures from the recording (replay_pictures.cpp).
int replay_pictures(const record::McapFile& file, const core::Cli& cli);
std::vector<std::string> split_topics(const std::string& list);
// Parses a subcommand's options (with --secure, applied); false when --help was printed.
bool parse_subcommand(core::Cli& cli, int argc, char** argv);

}  // namespace vsearch::launcher
