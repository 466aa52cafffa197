// build/bin/vsearch_model: builds a planar object model from a photograph of one face of the
// object (vsearch::recognition::build_planar_model) and saves it (save_model), or prints the
// summary of a model file (load_model). Exit codes: 0 done, 2 bad input (the message names the
// argument or the file).
#include "vsearch/core/cli.hpp"
#include "vsearch/recognition/object_model.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

namespace vc = vsearch::core;
namespace vr = vsearch::recognition;

namespace {

// The camera the range is derived for by default: 640 px wide, 33 degrees horizontal field of
// view (focal = 320 / tan(16.5 deg) = 1080.3 px), 480 px high.
const double kDefaultFocalPx = 320.0 / std::tan(16.5 * M_PI / 180.0);
constexpr int kDefaultImagePx = 480;

constexpr const char* kUsage =
    "usage: vsearch_model build --image FILE --width M [--depth M] [--name NAME] [--focal PX] [--image-px N] [--out FILE]\n"
    "       vsearch_model info FILE\n"
    "       vsearch_model [build|info] --help\n"
    "Builds a planar object model (SIFT features of one face, positions in the object's frame, recognition\n"
    "range [Rmin, Rmax]) from a photograph of the face, or prints a model file's summary.\n";

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void print_summary(const vr::ObjectModel& m) {
  std::printf("name      %s\n", m.name.c_str());
  std::printf("size      %.4f x %.4f x %.4f m\n", m.size.x(), m.size.y(), m.size.z());
  std::printf("features  %zu\n", m.features.size());
  std::printf("range     Rmin %.3f m, Rmax %.3f m%s\n", m.rmin, m.rmax, m.rmax < m.rmin ? " (empty)" : "");
  std::printf("focal     %.1f px\n", m.focal_px);
  if (m.model_width_px > 0) std::printf("image     %d x %d px (planar)\n", m.model_width_px, m.model_height_px);
}

double positive(const vc::Cli& cli, const std::string& opt, bool zero_ok) {
  const double v = cli.get_double(opt);  // throws CliError naming the option when not a finite number
  if (zero_ok ? v < 0 : v <= 0) {
    throw BadInput("vsearch_model build: --" + opt + " = " + cli.get(opt) + " must be " + (zero_ok ? ">= 0" : "> 0"));
  }
  return v;
}

int build(int argc, char** argv) {
  char focal[32];
  std::snprintf(focal, sizeof focal, "%.4f", kDefaultFocalPx);
  vc::Cli cli("vsearch_model build",
              "Builds the planar model of one face of an object from its photograph (seen frontally, cropped to the\n"
              "face) and saves it. The range [Rmin, Rmax] is the face's, for a camera of focal length --focal whose\n"
              "image's smaller dimension is --image-px pixels (see vsearch/recognition/object_model.hpp).");
  cli.option("image", "", "the face's photograph (any format OpenCV reads; required)")
      .option("width", "", "the face's width in metres (required)")
      .option("depth", "0", "the object's extent behind the face in metres (size.z; the range is the face's)")
      .option("name", "", "the object's name (default: the image's file name without extension)")
      .option("focal", focal, "camera focal length in pixels; the default: 640 px wide, 33 deg fov")
      .option("image-px", std::to_string(kDefaultImagePx), "camera image's smaller dimension in pixels")
      .option("out", "", "the model file to write (default: NAME.vsobj in the current folder)");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  if (!cli.positional().empty()) throw BadInput("vsearch_model build: unexpected argument '" + cli.positional()[0] + "'");
  if (!cli.has("image")) throw BadInput("vsearch_model build: --image FILE is required");
  if (!cli.has("width")) throw BadInput("vsearch_model build: --width M is required");
  const std::string image = cli.get("image");
  const double width = positive(cli, "width", false);
  const double depth = positive(cli, "depth", true);
  const double focal_px = cli.get("focal") == focal ? kDefaultFocalPx : positive(cli, "focal", false);
  const int image_px = cli.get_int("image-px");
  if (image_px <= 0) throw BadInput("vsearch_model build: --image-px = " + cli.get("image-px") + " must be > 0");
  const std::string name = cli.has("name") ? cli.get("name") : std::filesystem::path(image).stem().string();
  if (name.empty()) throw BadInput("vsearch_model build: --name must not be empty");
  const std::string out = cli.has("out") ? cli.get("out") : name + ".vsobj";

  if (!std::filesystem::is_regular_file(image)) {
    throw BadInput("vsearch_model build: --image: " + image + ": no such file");
  }
  vr::Image face;
  try {
    face = vr::load_image(image);
  } catch (const std::exception& e) {
    throw BadInput(std::string("vsearch_model build: --image: ") + e.what());
  }
  vr::ObjectModel m;
  try {
    m = vr::build_planar_model(face, width, name, focal_px, image_px);
  } catch (const std::exception& e) {
    throw BadInput(std::string("vsearch_model build: ") + image + ": " + e.what());
  }
  m.size.z() = static_cast<float>(depth);
  try {
    vr::save_model(m, out);
  } catch (const std::exception& e) {
    throw BadInput(std::string("vsearch_model build: --out: ") + e.what());
  }
  std::printf("built %s from %s (%d x %d px)\n", out.c_str(), image.c_str(), face.width, face.height);
  print_summary(m);
  return 0;
}

int info(int argc, char** argv) {
  vc::Cli cli("vsearch_model info FILE", "Prints the summary of an object model file: name, size, features, range, focal.");
  cli.parse(argc, argv, 2);
  if (cli.help_requested()) {
    std::cout << cli.help();
    return 0;
  }
  if (cli.positional().empty()) throw BadInput("vsearch_model info: the model FILE is required");
  if (cli.positional().size() > 1) throw BadInput("vsearch_model info: unexpected argument '" + cli.positional()[1] + "'");
  const std::string file = cli.positional()[0];
  vr::ObjectModel m;
  try {
    m = vr::load_model(file);  // the message names the file and what is wrong
  } catch (const std::exception& e) {
    throw BadInput(std::string("vsearch_model info: ") + e.what());
  }
  std::printf("file      %s\n", file.c_str());
  print_summary(m);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  try {
    if (cmd == "build") return build(argc, argv);
    if (cmd == "info") return info(argc, argv);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    std::cerr << (cmd.empty() ? std::string("vsearch_model: a command is required")
                              : "vsearch_model: unknown command '" + cmd + "'")
              << "\n"
              << kUsage;
    return 2;
  } catch (const std::exception& e) {  // BadInput, vc::CliError (unknown option, bad number)
    std::cerr << e.what() << "\n";
    return 2;
  }
}
