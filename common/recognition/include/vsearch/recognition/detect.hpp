// Detection of a planar object model in an image (paper §II-B): SIFT features of the image,
// ratio-test matching against the model's descriptors, a homography fitted by RANSAC, and a
// geometric sanity check of the projected model outline. OpenCV stays in the implementation.
#pragma once

#include "vsearch/recognition/object_model.hpp"

#include <Eigen/Core>

#include <array>

namespace vsearch::recognition {

// likelihood = inliers / (inliers + kLikelihoodHalfInliers) when found, 0 otherwise: 0.5 at 10
// inliers, 0.67 at 20, 0.83 at 50; monotone in the inlier count, always in [0, 1).
inline constexpr double kLikelihoodHalfInliers = 10.0;

// Minimum area (image pixels squared) of the projected model outline for a detection.
inline constexpr double kMinOutlineAreaPx = 100.0;

struct PlanarDetection {
  bool found = false;
  int matches = 0;                     // model features whose match passed the ratio test
  int inliers = 0;                     // RANSAC inliers of the homography (0 without one)
  std::array<double, 9> homography{};  // model image pixels -> image pixels, row-major (0s without one)
  std::array<Eigen::Vector2d, 4> corners{};  // model image corners (0,0) (w,0) (w,h) (0,h) in the image
  double likelihood = 0;               // see kLikelihoodHalfInliers; 0 when not found
};

struct DetectParams {
  double ratio = 0.75;     // Lowe's ratio test: best distance < ratio * second best (L2)
  int min_inliers = 12;    // fewer RANSAC inliers: not found
  double ransac_px = 4.0;  // RANSAC reprojection threshold (image pixels)
};

// Throws std::invalid_argument for a bad image (check_image first), a model without a model image
// (model_width_px or model_height_px <= 0, or size.x() <= 0: not planar), or bad params (ratio not
// in (0, 1], min_inliers < 4, ransac_px not > 0).
// Otherwise: SIFT (OpenCV defaults) on the image, for each model feature the two nearest image
// descriptors (cv::BFMatcher, L2, knnMatch k = 2) kept when the ratio test passes; with >= 4
// matches, a homography from the model features' pixels (position / (size.x() / model_width_px))
// to the image keypoints by cv::findHomography(RANSAC, ransac_px). found when inliers >=
// min_inliers, the homography is finite, and the projected corners are finite, in front of the
// camera (positive homogeneous w), form a strictly convex quadrilateral (consistent turn
// direction at all four corners) of area >= kMinOutlineAreaPx. The corners may lie outside the
// image (a partly visible object). Fields other than found / likelihood are filled as far as the
// pipeline got, also when not found.
PlanarDetection detect_planar(const ObjectModel& model, const Image& image, const DetectParams& p = {});

}  // namespace vsearch::recognition
