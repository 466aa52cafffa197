// Object models for the recognition of a known object (paper §II-B): images as plain buffers,
// SIFT features with their positions in the object's frame, the recognition range [Rmin, Rmax]
// derived from the features' scales and the object's size, and a checked binary file format.
// OpenCV is used by the implementation only; nothing of it appears here.
//
// Planar model (build_planar_model): one image of a face of the object, seen frontally, that is
// width_m metres wide. With s = width_m / image width (metres per model pixel), a feature at model
// pixel (u, v) (OpenCV's keypoint coordinates, origin at the top-left corner of the top-left pixel,
// x right, y down) has position (u s, v s, 0) and metric size scale * s.
// Recognition range, for a camera of focal length focal_px (pixels) whose image's smaller
// dimension is image_px pixels; L is the object's largest side (of size), in metres:
// - Rmin = focal_px * L / image_px: nearer than Rmin the whole object no longer fits in the
//   image's smaller dimension.
// - Rmax = focal_px * m10 / min_feature_px: beyond Rmax the small features are imaged smaller than
//   min_feature_px pixels. m10 is the 10th percentile (lower nearest rank: the element at index
//   floor(0.1 (n - 1)) of the n sorted values), not the minimum, so that a few tiny features do
//   not set the limit alone, of the metric sizes (scale * s) of the usable features: those imaged
//   at >= min_feature_px pixels at Rmin (scale * s * focal_px / Rmin >= min_feature_px). A feature
//   smaller than that is never seen big enough anywhere in the range and cannot be what limits it
//   (with box.png, a 324 px wide model, and a 240 px camera image, about 2/3 of the SIFT features
//   are such; over all features the 10th percentile would give Rmax < Rmin). Hence Rmin <= Rmax
//   whenever some feature is usable. When none is, m10 is the largest feature's metric size and
//   Rmax < Rmin: an empty range (the camera cannot resolve the model's features where it sees the
//   whole object); the caller decides what that means.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vsearch::recognition {

// An image as a plain buffer, rows top to bottom, no padding.
// encoding "mono8": width * height bytes; "rgb8" / "bgr8": width * height * 3 bytes, interleaved.
struct Image {
  int width = 0, height = 0;
  std::string encoding;
  std::vector<std::uint8_t> data;
};

inline constexpr int kMaxImageSide = 8192;

// Throws std::invalid_argument, its message naming what is wrong, when: the encoding is not one
// of "mono8", "rgb8", "bgr8"; width or height is <= 0 or > kMaxImageSide; data.size() is not
// width * height * channels. Returns normally otherwise.
void check_image(const Image& img);

// Any file cv::imread reads, converted to mono8 (OpenCV's grey conversion). Throws
// std::runtime_error naming the file when it cannot be read or decoded, or is larger than
// kMaxImageSide on a side.
Image load_image(const std::string& path);

struct Feature {
  Eigen::Vector3f position;            // in the object's frame (metres)
  float scale = 0;                     // SIFT keypoint size (diameter) in pixels of the model image
  std::array<float, 128> descriptor{};  // SIFT descriptor (OpenCV's, float)
};

struct ObjectModel {
  std::string name;
  Eigen::Vector3f size = Eigen::Vector3f::Zero();  // the object's bounding box (metres)
  double rmin = 0, rmax = 0;                       // recognition range (metres), paper §II-B
  double focal_px = 0;                             // focal length (pixels) the range was derived for
  std::vector<Feature> features;
  int model_width_px = 0, model_height_px = 0;  // the model image (planar models; 0 otherwise)
};

// The planar model of one face (see the top of this file): SIFT (OpenCV defaults) on face,
// size = (width_m, width_m * height / width, 0), model_width_px / model_height_px = face's size,
// rmin / rmax as above.
// Throws std::invalid_argument for a bad face (check_image), width_m, focal_px or min_feature_px
// not finite and > 0, or image_px <= 0; std::runtime_error when the face has no SIFT feature.
ObjectModel build_planar_model(const Image& face, double width_m, const std::string& name, double focal_px,
                               int image_px, double min_feature_px = 3.0);

// Binary file, host byte order (little-endian on every target of this project):
//   "VSOBJMDL" (8 bytes), uint32 version (= 1),
//   uint32 name length, name bytes, float size[3], double rmin, rmax, focal_px,
//   int32 model_width_px, model_height_px, uint32 feature count,
//   per feature: float position[3], float scale, float descriptor[128].
// save_model throws std::runtime_error naming the file when it cannot be written, and
// std::invalid_argument when the model has non-finite values (they could not be loaded back).
void save_model(const ObjectModel& m, const std::string& path);

// Reads save_model's format; every read is checked. Throws std::runtime_error whose message names
// the file and what is wrong: cannot open, bad magic, unsupported version, truncated (in which
// field), a count beyond what the file can hold, a non-finite or out-of-range value (negative
// size, range, focal or model image size), or bytes after the last feature.
ObjectModel load_model(const std::string& path);

}  // namespace vsearch::recognition
