// The recognition function of paper §III-H on one view: SIFT on the image, each matched
// feature's 3D position from the stereo depth, ratio-test matching with the model, and a RANSAC
// fit of the rigid transform from the model's frame to the camera's, giving object poses with a
// likelihood. Two RANSAC estimators are available, 3D-3D registration (PCL's sample-consensus
// registration model) and 2D-3D PnP (OpenCV's solvePnPRansac); see kDefaultPoseMethod for which
// one the recognizer uses and the measurement behind the choice. PCL and OpenCV stay in src/.
#pragma once

#include "vsearch/recognition/detect.hpp"
#include "vsearch/recognition/object_model.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace vsearch::recognition {

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixel (u, v) looks along ((u - cx) / fx, (v - cy) / fy, 1)
};

enum class PoseMethod {
  kRigid3D,  // model points to depth-positioned image points: pcl::SampleConsensusModelRegistration + RANSAC
  kPnP,      // model points to image pixels: cv::solvePnPRansac (the depth only checks the result)
};

// The method PoseParams uses unless told otherwise: kPnP, by the measurement of
// build/bin/vsearch_pose_bench compare (tools/object_model/pose_bench.cpp): synthetic views of the
// box model (box.png, 0.20 m wide) over clutter, 640 x 480 camera with 33 deg fov (fx = 1080 px),
// 20 random poses per distance (yaw U(-50, 50) deg, pitch U(-10, 10) deg, the face in view),
// depth noise sigma = k d^2, default PoseParams. Success: found, translation error < 2 cm and
// rotation error < 3 deg. Success rate rigid3d / pnp (%):
//   distance (m)          0.5      1.0      1.5      2.0      2.5      3.0
//   k = 0.001           100/100  100/100  100/100   95/85    60/100   35/85
//   k = 0.005           100/100   95/100   20/100    0/85     0/15     0/0
//   k = 0.001 + 10 % outlier depths
//                       100/100   90/100  100/100   75/95    20/100   10/85
//   k = 0.005 + 10 % outlier depths
//                       100/100  100/100   15/95     0/80     0/0      0/0
// Overall 263 / 480 (54.8 %) rigid3d, 385 / 480 (80.2 %) pnp. Median errors of the found poses
// at 1 m (k = 0.001): rigid3d 0.3 mm / 0.15 deg, pnp 0.7 mm / 0.22 deg; at 3 m rigid3d 7.6 mm /
// 3.9 deg, pnp 7.5 mm / 0.7 deg. rigid3d's rotation comes from the depth across a 0.2 m face and
// its inliers from a fixed ransac_m: both degrade as sigma_d = k d^2 approaches ransac_m
// (k = 0.005: 1.1 cm at 1.5 m); pnp's pose comes from the pixels and the depth only checks it.
// Where pnp is worse: a frontal face beyond ~1.4 m, whose tilt the pixels barely show (rotation
// error 4 to 6 deg frontal at 1.4 .. 2.4 m with k = 0.001, where rigid3d stays under 2.3 deg to
// 2.15 m); a few near-frontal far faces get the other planar solution (gross errors, > 15 deg,
// in 4 of 480 poses, all with k = 0.005). Beyond ~2.2 m with k = 0.005 both methods fail mostly
// because the 3x3 depth-step check (max_depth_step = 5 cm) drops nearly every feature (the span
// of 9 samples of sigma >= 2.4 cm exceeds 5 cm): raise max_depth_step for such a sensor. (Measured
// alternative, not implemented: dropping a feature only when its depth differs from its 3x3
// neighbourhood's median by more than max_depth_step gives pnp 444 / 480 = 92.5 %, rigid3d
// 282 / 480, with pnp 75 % at 2.5 and 3 m for k = 0.005.)
inline constexpr PoseMethod kDefaultPoseMethod = PoseMethod::kPnP;

struct PoseParams {
  DetectParams match;             // ratio test, min_inliers (also the least pose inliers), ransac_px (PnP)
  PoseMethod method = kDefaultPoseMethod;
  double ransac_m = 0.01;         // rigid 3D RANSAC inlier distance (metres); kPnP: depth check within 5 ransac_m
  int max_iterations = 1000;
  double max_depth_step = 0.05;   // a feature's depth: the pixel's, unless its 3x3 neighbourhood spans more (then dropped)
};

struct ObjectPose {
  bool found = false;
  int matches = 0;        // ratio-test matches
  int positioned = 0;     // of those, with a usable depth
  int inliers = 0;        // RANSAC inliers of the rigid transform (kRigid3D: 3D, kPnP: reprojection)
  Eigen::Isometry3d object_in_camera = Eigen::Isometry3d::Identity();  // model frame -> optical frame
  double rms_m = 0;       // RMS 3D distance of the inliers (kPnP: those with a depth) after the fit (metres)
  double likelihood = 0;  // pose_likelihood(inliers) when found, else 0
};

// pose_likelihood's constants, measured (see pose.cpp): the most RANSAC inliers a false
// detection of the box model reached in 1074 tries on images without the box (either method),
// and the scale (inliers) of the decay of the false-positive probability above it, chosen so
// that pose_likelihood(12) = 0.90 and pose_likelihood(30) = 0.9999.
inline constexpr int kPoseFalseInliers = 6;
inline constexpr double kPoseLikelihoodScale = 2.6;

// The likelihood the target probability update takes: 1 - the probability that a detection with
// this many inliers is false, modelled as exp(-(inliers - kPoseFalseInliers) / kPoseLikelihoodScale).
// 0 below min_inliers (and at or below kPoseFalseInliers), monotone non-decreasing, in [0, 1)
// (saturates just below 1). See the .cpp for the measurement behind the constants.
double pose_likelihood(int inliers, int min_inliers = 12);

// Throws std::invalid_argument, its message starting with "estimate_pose: " and naming what is
// wrong, for: a bad image (check_image's message), depth.size() != width * height, intrinsics not
// finite or fx, fy <= 0, a model that is not planar (as detect_planar), bad params (match.ratio
// not in (0, 1], match.min_inliers < 4, match.ransac_px or ransac_m not finite and > 0,
// max_iterations < 1, max_depth_step not > 0, an unknown method). Non-finite, zero or negative
// depths count as no depth (not an error).
//
// Matching: detect_planar's (SIFT, ratio test match.ratio; one shared function). A match's depth:
// that of the pixel nearest to its keypoint, when finite and > 0 and the depths of its 3x3
// neighbourhood (those finite and > 0, the pixel's included) span at most max_depth_step;
// otherwise the match has none. Its 3D point: the keypoint back-projected with that depth
// (positioned = the matches with one).
// kRigid3D: RANSAC (pcl::SampleConsensusModelRegistration + pcl::RandomSampleConsensus,
// threshold ransac_m, max_iterations, PCL's fixed seed) of the transform taking the positioned
// features' model positions to their 3D points, then up to 3 rounds of Umeyama (no scaling) on
// the points within ransac_m. inliers: the positioned matches within ransac_m of the result;
// rms_m over them. Needs >= match.min_inliers positioned matches.
// kPnP: cv::solvePnPRansac on all matches (no distortion, reprojection error match.ransac_px,
// max_iterations, confidence 0.99, SOLVEPNP_ITERATIVE, OpenCV's fixed seed), Levenberg-Marquardt
// on the inliers; the two planar solutions (IPPE) on those inliers are refined likewise and,
// among the candidates with >= 80 % of the most inliers, the one whose depth residuals at the
// inliers have the least spread is taken (the depth tells a planar face's two tilts apart).
// inliers: the matches reprojected within match.ransac_px; rms_m: the RMS 3D distance between
// transformed model point and back-projected point over the inliers that have a depth.
// found when inliers >= match.min_inliers, the transform is finite and proper (det R = +1), the
// object lies in front of the camera (z > 0 at the 8 corners of its bounding box), the face is
// seen from its front (the model's z axis points away from the camera at the face's centre: a
// face seen from behind cannot match), and: kRigid3D rms_m <= 2 ransac_m; kPnP at least 3
// inliers have a depth and the median |predicted - measured depth| over them is <= 5 ransac_m.
// The other fields are filled as far as the pipeline got, also when not found. Repeatable: the
// same input gives the same result (both RANSACs use fixed seeds).
ObjectPose estimate_pose(const ObjectModel& model, const Image& image, const std::vector<float>& depth,
                         const CameraIntrinsics& intrinsics, const PoseParams& params = {});

}  // namespace vsearch::recognition
