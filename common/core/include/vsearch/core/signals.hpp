// SIGINT / SIGTERM stop a service cleanly: the handler only sets a flag that run() loops poll.
#pragma once

#include <chrono>

namespace vsearch::core {

void install_stop_handler();
bool stop_requested();
void request_stop();
// Sleeps up to d, returning early (true) when a stop was requested.
bool wait_for_stop(std::chrono::milliseconds d);

}  // namespace vsearch::core
