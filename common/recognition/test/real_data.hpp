// The shared reference images the recognition tests read (../shared/data/images: box.png and
// box_in_scene.png, never copied into this repository), and the skip, with the reason, of a test
// that needs them where they are missing (a clone without the shared folder).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace vsearch::recognition::testing {

inline std::string data_path(const std::string& name) { return std::string(VSEARCH_DATA_DIR) + "/images/" + name; }

inline bool have_box_data() {
  return std::filesystem::exists(data_path("box.png")) && std::filesystem::exists(data_path("box_in_scene.png"));
}

}  // namespace vsearch::recognition::testing

#define VSEARCH_REQUIRE_BOX_DATA()                                                                         \
  do {                                                                                                     \
    if (!::vsearch::recognition::testing::have_box_data()) {                                               \
      GTEST_SKIP() << "real data missing: " << ::vsearch::recognition::testing::data_path("box.png")       \
                   << " / box_in_scene.png (set VSEARCH_DATA_DIR to the shared data folder)";              \
    }                                                                                                      \
  } while (0)
