// ConfigReader: defaults kept, unknown keys and wrong types named.
#include "vsearch/core/config.hpp"

#include <gtest/gtest.h>

namespace vsearch::core {
namespace {

struct Demo {
  double resolution = 0.05;
  int views = 10;
};

TEST(Config, MissingKeysKeepDefaults) {
  Demo d;
  ConfigReader r(nlohmann::json{{"views", 3}}, "demo");
  r.get("resolution", d.resolution);
  r.get("views", d.views);
  r.finish();
  EXPECT_EQ(d.views, 3);
  EXPECT_DOUBLE_EQ(d.resolution, 0.05);
}

TEST(Config, UnknownKeyIsNamed) {
  Demo d;
  ConfigReader r(nlohmann::json{{"resolutoin", 0.1}}, "demo");
  r.get("resolution", d.resolution);
  try {
    r.finish();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("resolutoin"), std::string::npos);
  }
}

// -1 for a count once became 18446744073709551615 (no limit); 2.5 became 2.
TEST(Config, IntegersOutOfTheFieldsRangeOrWithAFractionAreNamed) {
  std::size_t count = 7;
  int small = 7;
  for (const nlohmann::json& bad : {nlohmann::json(-1), nlohmann::json(2.5), nlohmann::json(1e30)}) {
    ConfigReader r(nlohmann::json{{"max_points", bad}}, "demo");
    try {
      r.get("max_points", count);
      FAIL() << "expected ConfigError for " << bad.dump();
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("max_points"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(count, 7u);
  ConfigReader big(nlohmann::json{{"n", 3000000000LL}}, "demo");
  EXPECT_THROW(big.get("n", small), ConfigError);
  ConfigReader ok(nlohmann::json{{"n", -3}, {"max_points", 12}}, "demo");
  ok.get("n", small);
  ok.get("max_points", count);
  EXPECT_EQ(small, -3);
  EXPECT_EQ(count, 12u);
}

TEST(Config, WrongTypeIsNamed) {
  Demo d;
  ConfigReader r(nlohmann::json{{"views", "many"}}, "demo");
  EXPECT_THROW(r.get("views", d.views), ConfigError);
}

}  // namespace
}  // namespace vsearch::core
