// Depth from the stereo head's two images (issue 18): a rectified pair (the same intrinsics, the
// right camera baseline metres along the left one's x axis, rows aligned) to a disparity map
// (OpenCV's StereoSGBM; StereoBM as the plain baseline), and the disparity to a cloud in the left
// camera's optical frame (z forward, x right, y down) with the map server's validity rules: no
// point where the disparity is invalid, below min_disparity + 1 px (too far to measure), or its
// depth outside [min_range, max_range]; speckles (small patches of disparities unlike their
// surroundings) removed by the matcher. Bad input (empty images, sizes that differ, an
// unrectified pair: features whose rows differ) is refused with one line naming what was wrong.
// OpenCV stays inside src/stereo.cpp.
#pragma once

#include <nlohmann/json.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace vsearch::stereo {

// mono8, rows top to bottom, width * height bytes.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> grey;
};

// The left camera's pinhole (the right's is the same, rectified); pixels.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

struct StereoParams {
  double baseline = 0.14;  // metres: HRP-2's head cameras
  // StereoSGBM (disparities in [min_disparity, min_disparity + num_disparities), 1/16 px)
  int min_disparity = 0;
  // A multiple of 16: 0.14 m x 555 px / 96 = 0.8 m nearest at 640 px wide. 0: from the pair (a
  // real rig's pair of any size and depth): the ORB features matched left to right, the largest of
  // their disparities (the 98th percentile) plus a quarter and 16 px, a multiple of 16 at most
  // half the width; a quarter of the width when fewer than 12 match.
  int num_disparities = 96;
  int block_size = 5;        // odd
  int p1 = 0, p2 = 0;        // smoothness; 0: 8 and 32 x channels x block_size^2
  int disp12_max_diff = 1;   // left-right check, pixels (< 0: off)
  int pre_filter_cap = 31;
  // Uniqueness (percent: the best cost this much below the second) and speckles trade the map's
  // precision against the floor it sees. A look-around's occupied voxels: precision 0.886 with
  // 10 and 100, 0.962 with 20 and 400. But with 20 and 400 the floor near the robot went unmatched,
  // and 18 of 20 lab searches got stuck on ways not seen free. With 10 and 100: none stuck.
  int uniqueness_ratio = 10;
  int speckle_window = 100;   // pixels: patches this small are speckles (0: off)
  int speckle_range = 2;      // their disparity spread, pixels
  std::string mode = "sgbm";  // "sgbm", "hh" (full two-pass), "sgbm3way"
  // the cloud
  double min_range = 0.3, max_range = 6.0;  // metres
  int stride = 2;                           // every stride-th pixel in x and y becomes a point
  // the rectification check: ORB features matched left to right, their rows' median difference
  double max_row_error = 1.5;  // pixels
  int check_features = 500;    // 0: no check

  void validate() const;  // throws core::ConfigError naming the key
  static StereoParams from_json(const nlohmann::json& j);
  nlohmann::json to_json() const;
};

// A disparity map: width * height values in 1/16 pixel (OpenCV's CV_16S fixed point); invalid
// pixels hold min_disparity * 16 - 16 or less (negative).
struct Disparity {
  int width = 0;
  int height = 0;
  std::vector<std::int16_t> value;
  double valid_fraction = 0;  // of the pixels
};

struct Result {
  bool ok = false;
  std::string counter;  // on refusal: "rejected.size_mismatch", "rejected.empty", "rejected.unrectified", ...
  std::string error;    // on refusal: what was wrong
  Disparity disparity;
  double row_error = 0;  // the check's median |row difference| (pixels), 0 when not checked
  int num_disparities = 0;  // the range searched (params' num_disparities, or from the pair)
};

enum class Matcher { kSgbm, kBm };

// The pair's disparity (refused: ok false with counter and error).
Result disparity(const Image& left, const Image& right, const StereoParams& params,
                 Matcher matcher = Matcher::kSgbm);

// The rectification check alone: the median |row difference| of matched features (pixels), or a
// negative value when too few features matched to tell (fewer than 12).
double row_error(const Image& left, const Image& right, int features);

// The disparity range for num_disparities 0 (see StereoParams): from the matched features'
// disparities (left x - right x, pixels), for images `width` wide.
int disparities_from_matches(std::vector<double> disparities, int width);

// Depth of a disparity d (pixels): fx baseline / d.
inline double depth_of(double d, const Intrinsics& k, const StereoParams& p) { return k.fx * p.baseline / d; }

// The points of a disparity map in the left camera's optical frame (see the top of the file).
std::vector<Eigen::Vector3f> to_cloud(const Disparity& d, const Intrinsics& k, const StereoParams& p);

// 16-bit PNG of the disparity in 1/16 pixel (invalid: 0); false with why on failure.
bool write_disparity_png(const std::string& path, const Disparity& d, std::string& why);
// A grey PNG (any depth, converted to mono8); false with why when missing or unreadable.
bool read_grey_png(const std::string& path, Image& out, std::string& why);
// An 8-bit grey PNG, and a 16-bit one of width * height values; false with why on failure.
bool write_grey_png(const std::string& path, const Image& image, std::string& why);
bool write_png16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& values,
                 std::string& why);

}  // namespace vsearch::stereo
