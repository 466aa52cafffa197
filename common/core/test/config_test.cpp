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

TEST(Config, WrongTypeIsNamed) {
  Demo d;
  ConfigReader r(nlohmann::json{{"views", "many"}}, "demo");
  EXPECT_THROW(r.get("views", d.views), ConfigError);
}

}  // namespace
}  // namespace vsearch::core
