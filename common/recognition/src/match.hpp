// Internal to vsearch_recognition (not installed, not included by the public headers): the OpenCV
// helpers object_model.cpp defines, and the one SIFT + ratio-test matching of a model against an
// image that detect_planar and estimate_pose share (defined in detect.cpp).
#pragma once

#include "vsearch/recognition/object_model.hpp"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <Eigen/Core>

#include <vector>

namespace vsearch::recognition::detail {

// A grey cv::Mat of img (copied; img is checked first). Defined in object_model.cpp.
cv::Mat to_gray(const Image& img);

// SIFT (OpenCV defaults) keypoints and CV_32F descriptors (one row each) of a grey image.
// Defined in object_model.cpp.
void sift(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors);

// One model feature matched to one image keypoint.
struct FeatureMatch {
  int feature = 0;        // index into model.features
  Eigen::Vector2d pixel;  // the image keypoint (OpenCV's sub-pixel keypoint coordinates)
};

// SIFT on image, then for each model feature its two nearest image descriptors (cv::BFMatcher,
// L2, knnMatch k = 2), kept when best < ratio * second best. In the order of the model's
// features. Empty when the model has < 2 features or the image < 2 keypoints. The caller checks
// image and ratio (check_image is repeated by to_gray).
std::vector<FeatureMatch> match_model(const ObjectModel& model, const Image& image, double ratio);

}  // namespace vsearch::recognition::detail
