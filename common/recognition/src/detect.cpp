// Planar detection (see detect.hpp): SIFT on the image, ratio-test matching against the model,
// RANSAC homography, and the convexity / area check of the projected model outline.
#include "vsearch/recognition/detect.hpp"

#include "match.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <cmath>
#include <stdexcept>

namespace vsearch::recognition {

namespace detail {

std::vector<FeatureMatch> match_model(const ObjectModel& model, const Image& image, double ratio) {
  std::vector<FeatureMatch> out;
  if (model.features.size() < 2) return out;
  const cv::Mat gray = to_gray(image);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  sift(gray, kps, desc);
  if (kps.size() < 2) return out;

  cv::Mat model_desc(static_cast<int>(model.features.size()), 128, CV_32F);
  for (std::size_t i = 0; i < model.features.size(); ++i) {
    std::copy(model.features[i].descriptor.begin(), model.features[i].descriptor.end(),
              model_desc.ptr<float>(static_cast<int>(i)));
  }
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(model_desc, desc, knn, 2);
  for (const auto& k : knn) {
    if (k.size() < 2 || !(k[0].distance < ratio * k[1].distance)) continue;
    const cv::Point2f& pt = kps[static_cast<std::size_t>(k[0].trainIdx)].pt;
    out.push_back({k[0].queryIdx, Eigen::Vector2d(pt.x, pt.y)});
  }
  return out;
}

}  // namespace detail

namespace {

// Strictly convex (all four turns the same sign, none zero) with |area| >= min_area.
bool convex_quad(const std::array<Eigen::Vector2d, 4>& c, double min_area) {
  int sign = 0;
  double area2 = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = c[i];
    const Eigen::Vector2d& b = c[(i + 1) % 4];
    const Eigen::Vector2d& d = c[(i + 2) % 4];
    const Eigen::Vector2d e1 = b - a, e2 = d - b;
    const double cross = e1.x() * e2.y() - e1.y() * e2.x();
    const int s = cross > 0 ? 1 : (cross < 0 ? -1 : 0);
    if (s == 0 || (sign != 0 && s != sign)) return false;
    sign = s;
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  return std::abs(area2) / 2 >= min_area;
}

}  // namespace

PlanarDetection detect_planar(const ObjectModel& model, const Image& image, const DetectParams& p) {
  check_image(image);
  if (model.model_width_px <= 0 || model.model_height_px <= 0 || !(model.size.x() > 0.f)) {
    throw std::invalid_argument("detect_planar: model '" + model.name + "' is not planar (no model image size)");
  }
  if (!(p.ratio > 0 && p.ratio <= 1) || p.min_inliers < 4 || !(p.ransac_px > 0)) {
    throw std::invalid_argument("detect_planar: bad params (ratio in (0,1], min_inliers >= 4, ransac_px > 0)");
  }
  PlanarDetection det;
  const std::vector<detail::FeatureMatch> matches = detail::match_model(model, image, p.ratio);
  const double s = static_cast<double>(model.size.x()) / model.model_width_px;  // metres per model pixel
  std::vector<cv::Point2f> src, dst;
  src.reserve(matches.size());
  dst.reserve(matches.size());
  for (const detail::FeatureMatch& m : matches) {
    const Feature& f = model.features[static_cast<std::size_t>(m.feature)];
    src.emplace_back(static_cast<float>(f.position.x() / s), static_cast<float>(f.position.y() / s));
    dst.emplace_back(static_cast<float>(m.pixel.x()), static_cast<float>(m.pixel.y()));
  }
  det.matches = static_cast<int>(src.size());
  if (src.size() < 4) return det;

  cv::Mat mask;
  const cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, p.ransac_px, mask);
  if (H.empty()) return det;
  det.inliers = cv::countNonZero(mask);
  cv::Mat Hd;
  H.convertTo(Hd, CV_64F);
  bool finite = true;
  for (int i = 0; i < 9; ++i) {
    det.homography[static_cast<std::size_t>(i)] = Hd.at<double>(i / 3, i % 3);
    finite = finite && std::isfinite(det.homography[static_cast<std::size_t>(i)]);
  }
  if (!finite) return det;

  const double w = model.model_width_px, h = model.model_height_px;
  const std::array<Eigen::Vector2d, 4> model_corners = {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0),
                                                        Eigen::Vector2d(w, h), Eigen::Vector2d(0, h)};
  Eigen::Matrix3d Hm;
  for (int i = 0; i < 9; ++i) Hm(i / 3, i % 3) = det.homography[static_cast<std::size_t>(i)];
  bool in_front = true;
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector3d q = Hm * Eigen::Vector3d(model_corners[i].x(), model_corners[i].y(), 1.0);
    in_front = in_front && q.z() > 0 && std::isfinite(q.x() / q.z()) && std::isfinite(q.y() / q.z());
    det.corners[i] = Eigen::Vector2d(q.x() / q.z(), q.y() / q.z());
  }
  det.found = det.inliers >= p.min_inliers && in_front && convex_quad(det.corners, kMinOutlineAreaPx);
  det.likelihood = det.found ? det.inliers / (det.inliers + kLikelihoodHalfInliers) : 0.0;
  return det;
}

}  // namespace vsearch::recognition
