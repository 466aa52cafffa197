// Synthetic views with known ground truth for the pose tests (pose_test.cpp) and the pose
// benchmark (tools/object_model/pose_bench.cpp): a planar face (a model image, width_m metres
// wide) placed at a known pose in front of a pinhole camera, drawn with cv::warpPerspective over a
// cluttered background (random rectangles), and the exact depth of every pixel (the face's plane
// where the face is, the background's depth elsewhere: the face is always in front, also beyond
// the background's depth), with depth noise, outlier depths and grey noise. Header-only; needs OpenCV (core, imgproc).
//
// Frames: the model's as object_model.hpp (x right, y down on the face, origin at the face's
// top-left corner, z into the object); the camera's optical frame (x right, y down, z forward).
// Model pixel (u, v) (OpenCV's coordinates, integer = pixel centre) is the face point (u s, v s, 0),
// s = width_m / face width; the view's homography is K [r1 r2 t] diag(s, s, 1).
#pragma once

#include "vsearch/recognition/object_model.hpp"
#include "vsearch/recognition/pose.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace vsearch::recognition::synth {

// 640 x 480, 33 degrees horizontal field of view: fx = fy = 320 / tan(16.5 deg) = 1080.3 px.
struct Camera {
  int width = 640, height = 480;
  double f = 320.0 / std::tan(16.5 * M_PI / 180.0);
  double cx = 319.5, cy = 239.5;
  CameraIntrinsics intrinsics() const { return {f, f, cx, cy}; }
};

struct Noise {
  double depth_k = 0.001;          // depth noise sigma = depth_k * d^2 (metres)
  double outlier_fraction = 0.0;   // pixels whose depth is replaced by uniform [0.3, 5] m
  double grey_sigma = 2.0;         // grey-level noise (levels)
  double background_m = 3.0;       // depth of the background
};

struct View {
  Image image;                   // mono8
  std::vector<float> depth;      // metres, row-major
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();  // model frame -> optical frame
  int face_pixels = 0;           // pixels on the face
};

// The pose of a w x h face whose centre is at (x_off, y_off, dist) in the optical frame, turned by
// yaw about the vertical axis (the camera's y) and then pitch about the horizontal axis (x), both
// through the face's centre. yaw = pitch = 0: frontal, the face's x along the camera's x.
inline Eigen::Isometry3d face_pose(double w, double h, double dist, double yaw_rad, double pitch_rad = 0,
                                   double x_off = 0, double y_off = 0) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(x_off, y_off, dist) - R * Eigen::Vector3d(w / 2, h / 2, 0);
  return T;
}

// Random rectangles of random grey levels over a random grey: w x h mono8.
inline cv::Mat clutter(int w, int h, unsigned seed, int rects = 400) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255), px(-40, w), py(-40, h), len(4, 90);
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(grey(rng)));
  for (int k = 0; k < rects; ++k) {
    const cv::Rect r(px(rng), py(rng), len(rng), len(rng));
    cv::rectangle(img, r, cv::Scalar(grey(rng)), cv::FILLED);
  }
  return img;
}

inline cv::Mat as_mat(const Image& img) {  // mono8 only
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data.data()));
}

inline Image to_image(const cv::Mat& m) {
  Image img;
  img.width = m.cols;
  img.height = m.rows;
  img.encoding = "mono8";
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  img.data.assign(c.data, c.data + c.total());
  return img;
}

// face: the model image (mono8); with_face = false draws the background only (the truth is kept,
// face_pixels = 0). The face is drawn 2x supersampled (and pre-blurred where it is minified) so
// that far views are not aliased; the depth is exact per pixel centre before the noise.
inline View render(const Image& face, double width_m, const Eigen::Isometry3d& T, const Noise& noise, unsigned seed,
                   const Camera& cam = {}, bool with_face = true) {
  std::mt19937 rng(seed * 7919u + 17u);
  const int ss = 2;
  const double s = width_m / face.width;
  const double h_m = s * face.height;
  View v;
  v.truth = T;
  cv::Mat big;
  cv::resize(clutter(cam.width, cam.height, seed + 1000u), big, cv::Size(cam.width * ss, cam.height * ss), 0, 0,
             cv::INTER_NEAREST);
  if (with_face) {
    const Eigen::Matrix3d K = (Eigen::Matrix3d() << cam.f * ss, 0, ss * (cam.cx + 0.5) - 0.5, 0, cam.f * ss,
                               ss * (cam.cy + 0.5) - 0.5, 0, 0, 1)
                                  .finished();
    Eigen::Matrix3d M;
    M.col(0) = T.linear().col(0) * s;
    M.col(1) = T.linear().col(1) * s;
    M.col(2) = T.translation();
    const Eigen::Matrix3d H = K * M;
    cv::Mat Hc(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hc.at<double>(r, c) = H(r, c);
    // Image pixels per model pixel at the face's centre; blur the face where it is minified.
    const double zc = (T * Eigen::Vector3d(width_m / 2, h_m / 2, 0)).z();
    const double mag = cam.f * ss * s / zc;
    cv::Mat src = as_mat(face).clone();
    if (mag < 1.0) cv::GaussianBlur(src, src, cv::Size(0, 0), 0.5 * std::sqrt(1.0 / (mag * mag) - 1.0));
    cv::warpPerspective(src, big, Hc, big.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  }
  cv::Mat img;
  cv::resize(big, img, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  std::normal_distribution<double> grey(0.0, noise.grey_sigma), unit(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0), outlier(0.3, 5.0);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const double g = img.at<std::uint8_t>(y, x) + grey(rng);
      img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  }
  v.image = to_image(img);

  v.depth.resize(static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));
  const Eigen::Vector3d n = T.linear().col(2);
  const double nt = n.dot(T.translation());
  const Eigen::Isometry3d Tinv = T.inverse();
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d r((x - cam.cx) / cam.f, (y - cam.cy) / cam.f, 1.0);
      double d = noise.background_m;
      if (with_face) {
        const double nr = n.dot(r);
        if (std::abs(nr) > 1e-12) {
          const double t = nt / nr;
          if (t > 0) {
            const Eigen::Vector3d m = Tinv * (t * r);
            if (m.x() >= 0 && m.x() <= width_m && m.y() >= 0 && m.y() <= h_m) {
              d = t;
              ++v.face_pixels;
            }
          }
        }
      }
      d += noise.depth_k * d * d * unit(rng);
      if (noise.outlier_fraction > 0 && u01(rng) < noise.outlier_fraction) d = outlier(rng);
      v.depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(cam.width) + static_cast<std::size_t>(x)] =
          static_cast<float>(d);
    }
  }
  return v;
}

inline double translation_error_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

inline double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle() * 180.0 / M_PI;
}

}  // namespace vsearch::recognition::synth
