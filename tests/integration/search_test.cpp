// The search mission across all processes: `vsearch search` on the small room with the target
// placed by seed 0, every service its own process on a private domain (55). Asserts what the
// mission promises: the recognizer finds the box in the simulator's images, the target
// probability concentrates on it, the mission ends "found" within the budget, the reported
// position is the ground truth's (which the test recomputes from the seed), and the report holds
// the search's keys and pictures, which `vsearch replay --pictures` draws again, the same, from the
// mission's recording. Needs the real object photo (shared/data/images/box.png): skipped, saying
// so, without it. And bad search options (the thing evidence, the support depth, the detector's
// range and elevations, the object's size) are refused before any service starts.
#include "harness.hpp"

#include "vsearch/sim/scene.hpp"
#include "vsearch/sim/target.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace vsearch::testing {
namespace {

using namespace std::chrono_literals;

// Bad search options are refused before any service starts: a non-zero exit, a line naming the
// option, no service log.
TEST(Search, BadOptionsAreRefusedBeforeAnyServiceStarts) {
  TempDir tmp("search_bad");
  const std::string scene = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json";
  const std::vector<std::vector<std::string>> bad = {{"--thing-evidence", "0"},   {"--thing-evidence", "nan"},
                                                     {"--thing-evidence", "2e6"}, {"--support-depth", "-0.1"},
                                                     {"--support-depth", "inf"},  {"--range", "3,1"},
                                                     {"--elevation", "70,30"},    {"--object-size", "0.2,0"}};
  int k = 0;
  for (const auto& option : bad) {
    const auto out = tmp.path / std::to_string(k++);
    std::vector<std::string> args = {std::string(VSEARCH_BIN_DIR) + "/vsearch",
                                     "search",
                                     "--scene",
                                     scene,
                                     "--no-record",
                                     "--out",
                                     out.string()};
    args.insert(args.end(), option.begin(), option.end());
    const auto run = process::run_command(args, 60s);
    ASSERT_FALSE(run.timed_out) << option[0] << " " << option[1];
    EXPECT_NE(run.status.code, 0) << option[0] << " " << option[1] << ": " << run.output;
    EXPECT_NE(run.output.find(option[0]), std::string::npos)
        << option[0] << " " << option[1] << ": " << run.output;
    const auto logs = out / "logs";
    EXPECT_TRUE(!std::filesystem::exists(logs) || std::filesystem::is_empty(logs))
        << option[0] << ": a service started";
  }
}

TEST(Search, FindsTheBoxInTheSmallRoom) {
  const std::string image = std::string(VSEARCH_DATA_DIR) + "/images/box.png";
  if (!std::filesystem::exists(image)) GTEST_SKIP() << "no " << image << " (the shared data): the search needs the object photo";
  TempDir tmp("search");
  const std::string scene = std::string(VSEARCH_DEPLOY_DIR) + "/scenes/small_room.json";
  const auto run = process::run_command({std::string(VSEARCH_BIN_DIR) + "/vsearch", "search", "--scene", scene, "--seed", "0",
                                          "--views", "12", "--workers", "1", "--no-observable", "--out",
                                          (tmp.path / "out").string(), "--domain", "55"},
                                         180s);
  ASSERT_FALSE(run.timed_out) << run.output;
  ASSERT_EQ(run.status.code, 0) << run.output;
  const auto out = tmp.path / "out";
  const auto m = nlohmann::json::parse(std::ifstream(out / "metrics.json"));
  ASSERT_TRUE(m.at("found").get<bool>()) << m.at("end_reason") << "\n" << run.output;
  EXPECT_EQ(m.at("end_state"), "done");
  EXPECT_NE(m.at("end_reason").get<std::string>().find("found"), std::string::npos);
  const int views = m.at("views_to_detection").get<int>();
  EXPECT_GE(views, 1);
  EXPECT_LE(views, 12);
  EXPECT_EQ(views, m.at("views").get<int>());
  ASSERT_FALSE(m.at("first_detection_view").is_null());
  EXPECT_LE(m.at("first_detection_view").get<int>(), views);
  EXPECT_GE(m.at("confidence").get<double>(), 0.9);

  // The ground truth is where the seed places the target; the found position is near it.
  sim::Scene s = sim::Scene::load(scene);
  const auto placed = sim::place_target(s, Eigen::Vector3d(0.2, 0.2, 0.138), 0);
  ASSERT_TRUE(placed.has_value());
  const auto& truth = m.at("true_position");
  EXPECT_NEAR(truth[0].get<double>(), placed->center.x(), 1e-9);
  EXPECT_NEAR(truth[1].get<double>(), placed->center.y(), 1e-9);
  EXPECT_NEAR(truth[2].get<double>(), placed->center.z(), 1e-9);
  const auto& found = m.at("found_position");
  const double err = std::hypot(found[0].get<double>() - placed->center.x(), found[1].get<double>() - placed->center.y(),
                                found[2].get<double>() - placed->center.z());
  EXPECT_LT(err, 0.05) << found.dump();
  EXPECT_NEAR(m.at("position_error_m").get<double>(), err, 1e-9);
  EXPECT_GE(m.at("distance_to_detection_m").get<double>(), 0.0);
  // Every view's belief is reported, the recognizer saw every view.
  EXPECT_EQ(static_cast<int>(m.at("beliefs").size()), views);
  EXPECT_EQ(m.at("recognizer").at("counters").at("processed").get<int>(), views);
  for (const char* f : {"logs/recognizer.log", "state/object.vsmodel", "pictures/top_view.png"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;

  // The target probability at the end and at the first detection (it was found: there was one),
  // named in metrics.json beside the other pictures.
  const auto& files = m.at("files");
  EXPECT_EQ(files.at("top_view"), "pictures/top_view.png");
  EXPECT_EQ(files.at("target_probability"), "pictures/target_probability.png");
  EXPECT_EQ(files.at("target_probability_first_detection"),
            "pictures/target_probability_first_detection.png");
  // `vsearch replay --pictures` draws the same pictures again from the mission's recording alone
  // (no service, no DDS): the same maps, path, views, probabilities and truth give the same bytes.
  const auto bytes = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const auto again = tmp.path / "replay_pictures";
  const auto replay = process::run_command({std::string(VSEARCH_BIN_DIR) + "/vsearch", "replay",
                                            (out / "mission.mcap").string(), "--pictures", again.string()},
                                           60s);
  ASSERT_FALSE(replay.timed_out) << replay.output;
  ASSERT_EQ(replay.status.code, 0) << replay.output;
  for (const char* f :
       {"top_view.png", "progress.png", "target_probability.png", "target_probability_first_detection.png"}) {
    ASSERT_TRUE(std::filesystem::exists(again / f)) << f << "\n" << replay.output;
    const std::string drawn = bytes(out / "pictures" / f);
    EXPECT_GT(drawn.size(), 1000u) << f;
    EXPECT_TRUE(drawn == bytes(again / f)) << f << " differs from the mission's";
  }
  EXPECT_FALSE(std::filesystem::exists(again / "clusters.png"));  // the visibility map's: its service's
  // ...but its heat, recorded on vismap/heat, is drawn.
  EXPECT_GT(std::filesystem::exists(again / "visibility.png") ? bytes(again / "visibility.png").size() : 0u, 1000u)
      << replay.output;
}

}  // namespace
}  // namespace vsearch::testing
