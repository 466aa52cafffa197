// Unit tests of the restart policy: the backoff doubles up to its cap, the limit counts only
// restarts inside the window, and names are independent.
#include "vsearch/process/restart_policy.hpp"

#include <gtest/gtest.h>

namespace vsearch::process {
namespace {

using namespace std::chrono_literals;
using Clock = RestartPolicy::Clock;

TEST(RestartPolicy, BackoffDoublesUpToTheCapAndTheLimitEndsIt) {
  RestartPolicy p({250ms, 1000ms, 4, 60s});
  const auto t0 = Clock::time_point{} + 1000s;
  EXPECT_EQ(p.on_death("planner", t0), 250ms);
  EXPECT_EQ(p.on_death("planner", t0 + 1s), 500ms);
  EXPECT_EQ(p.on_death("planner", t0 + 2s), 1000ms);
  EXPECT_EQ(p.on_death("planner", t0 + 3s), 1000ms);  // capped
  EXPECT_EQ(p.recent("planner", t0 + 3s), 4);
  EXPECT_FALSE(p.on_death("planner", t0 + 4s).has_value());  // a fifth death within 60 s
  EXPECT_NE(p.why("planner").find("planner died 5 times within 60 s"), std::string::npos) << p.why("planner");
  EXPECT_EQ(p.on_death("map_server", t0 + 4s), 250ms);  // another service has its own count
}

TEST(RestartPolicy, DeathsOutsideTheWindowNoLongerCount) {
  RestartPolicy p({100ms, 800ms, 2, 10s});
  const auto t0 = Clock::time_point{} + 1000s;
  EXPECT_TRUE(p.on_death("w1", t0).has_value());
  EXPECT_TRUE(p.on_death("w1", t0 + 1s).has_value());
  EXPECT_FALSE(p.on_death("w1", t0 + 2s).has_value());
  EXPECT_EQ(p.recent("w1", t0 + 10500ms), 1);  // the first has left the window
  EXPECT_EQ(p.on_death("w1", t0 + 12s), 100ms);  // both left: the backoff starts again
}

TEST(RestartPolicy, BadLimitsAreRefused) {
  EXPECT_THROW(RestartPolicy({2s, 1s, 3, 60s}), std::invalid_argument);
  EXPECT_THROW(RestartPolicy({1s, 2s, -1, 60s}), std::invalid_argument);
  EXPECT_THROW(RestartPolicy({1s, 2s, 3, 0s}), std::invalid_argument);
}

}  // namespace
}  // namespace vsearch::process
