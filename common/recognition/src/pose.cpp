// Object pose from one view (see pose.hpp): the shared SIFT + ratio-test matching (match.hpp),
// each match's depth and 3D point in the optical frame, and one of two RANSAC estimators: 3D-3D
// rigid registration (PCL's SampleConsensusModelRegistration + RandomSampleConsensus, refined by
// Umeyama on the inliers) or 2D-3D PnP (cv::solvePnPRansac, refined by Levenberg-Marquardt, the
// planar face's two solutions told apart by the depth, then checked against the depth). The only
// translation unit with PCL headers.
//
// pose_likelihood: the measurement behind kPoseFalseInliers and kPoseLikelihoodScale
// -------------------------------------------------------------------------------------------
// pose_likelihood(n) = 1 - P(false | n), P(false | n) = exp(-(n - n_false) / s) for n >= min_inliers
// and n > n_false, 0 otherwise. Measured with build/bin/vsearch_pose_bench false --clutter 150
// (tools/object_model/pose_bench.cpp): estimate_pose with the box model (box.png, 0.20 m, camera
// fx = 1080 px), default params except match.min_inliers = 4 (so that every false hypothesis shows
// its inliers), both methods, on 179 images without the box: 150 synthetic clutter images
// (640 x 480, 400 random grey rectangles), the 4 strips of box_in_scene.png beside the box, the
// scene with the box's outline filled with its mean grey, and that blanked scene scaled 0.8 /
// 1.25 / 1.6, rotated by 0 / 90 / 180 / 270 deg and mirrored (24 more); each with 3 depth maps
// (a frontal plane at 1 m, a tilted plane, 60 random boxes at 0.5 .. 3 m; sigma = 0.001 d^2):
// 1074 calls. The ratio test leaves such images about 15 matches at most. Inliers reached:
//   rigid3d: 0: 400, 1: 102, 2: 25, 3: 7, 4: 3      (max 4; those 3 passed every other check)
//   pnp:     0: 468, 1: 9, 2: 3, 4: 6, 5: 36, 6: 15 (max 6; 5 is EPnP's minimal sample of 5
//            points fitting itself; none of these passed the depth check)
// So n_false = kPoseFalseInliers = 6, the most any false detection reached with either method
// (no false detection with >= 7 inliers in 1074 tries). The tails of both histograms fall by a
// factor 2.3 .. 4 per inlier (a scale of 0.7 .. 1.2 inliers); s = kPoseLikelihoodScale = 2.6 is
// slower, i.e. conservative, and puts L(12) = 1 - exp(-6 / 2.6) = 0.900 at the default
// min_inliers, L(20) = 0.9954, L(30) = 0.99990. For reference the true detections of the
// synthetic views (pose_bench compare) have 12 .. 430 inliers, typically > 50 up to 2 m.
#include "vsearch/recognition/pose.hpp"

#include "match.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_registration.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vsearch::recognition {

namespace {

// How many rounds of "inliers of the current transform -> Umeyama on them" refine the RANSAC
// result (stops earlier when the inlier set no longer changes).
constexpr int kRefineRounds = 3;

// The least inliers with a usable depth for the PnP depth check to mean anything.
constexpr int kMinDepthChecked = 3;

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("estimate_pose: " + what); }

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void check_inputs(const ObjectModel& model, const Image& image, const std::vector<float>& depth,
                  const CameraIntrinsics& k, const PoseParams& p) {
  try {
    check_image(image);
  } catch (const std::invalid_argument& e) {
    bad(e.what());
  }
  const std::size_t n = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  if (depth.size() != n) {
    bad("depth size " + std::to_string(depth.size()) + " != image width*height " + std::to_string(n) + " (" +
        std::to_string(image.width) + "x" + std::to_string(image.height) + ")");
  }
  if (!std::isfinite(k.fx) || !std::isfinite(k.fy) || !std::isfinite(k.cx) || !std::isfinite(k.cy) || k.fx <= 0 ||
      k.fy <= 0) {
    bad("intrinsics must be finite with fx, fy > 0 (fx " + num(k.fx) + ", fy " + num(k.fy) + ", cx " + num(k.cx) +
        ", cy " + num(k.cy) + ")");
  }
  if (model.model_width_px <= 0 || model.model_height_px <= 0 || !(model.size.x() > 0.f)) {
    bad("model '" + model.name + "' is not planar (no model image size)");
  }
  if (!(p.match.ratio > 0 && p.match.ratio <= 1)) bad("bad params: match.ratio " + num(p.match.ratio) + " not in (0, 1]");
  if (p.match.min_inliers < 4) bad("bad params: match.min_inliers " + std::to_string(p.match.min_inliers) + " < 4");
  if (!(p.match.ransac_px > 0) || !std::isfinite(p.match.ransac_px)) {
    bad("bad params: match.ransac_px " + num(p.match.ransac_px) + " not finite and > 0");
  }
  if (p.method != PoseMethod::kRigid3D && p.method != PoseMethod::kPnP) bad("bad params: unknown method");
  if (!(p.ransac_m > 0) || !std::isfinite(p.ransac_m)) bad("bad params: ransac_m " + num(p.ransac_m) + " not finite and > 0");
  if (p.max_iterations < 1) bad("bad params: max_iterations " + std::to_string(p.max_iterations) + " < 1");
  if (!(p.max_depth_step > 0)) bad("bad params: max_depth_step " + num(p.max_depth_step) + " not > 0");
}

bool usable(float d) { return std::isfinite(d) && d > 0.f; }

// The depth of the pixel nearest to (x, y), or false when it has none or its 3x3 neighbourhood
// (the pixels in the image that have a depth, the centre included) spans more than max_step.
bool depth_at(const std::vector<float>& depth, int w, int h, double x, double y, double max_step, double& out) {
  const int u = std::clamp(static_cast<int>(std::lround(x)), 0, w - 1);
  const int v = std::clamp(static_cast<int>(std::lround(y)), 0, h - 1);
  const float d = depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
  if (!usable(d)) return false;
  float lo = d, hi = d;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
      const float dn = depth[static_cast<std::size_t>(vv) * static_cast<std::size_t>(w) + static_cast<std::size_t>(uu)];
      if (!usable(dn)) continue;
      lo = std::min(lo, dn);
      hi = std::max(hi, dn);
    }
  }
  if (static_cast<double>(hi) - static_cast<double>(lo) > max_step) return false;
  out = d;
  return true;
}

// The corners of the model's bounding box in the model frame.
std::array<Eigen::Vector3d, 8> box_corners(const ObjectModel& m) {
  const Eigen::Vector3d s = m.size.cast<double>();
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) c[static_cast<std::size_t>(i)] = Eigen::Vector3d(i & 1 ? s.x() : 0, i & 2 ? s.y() : 0, i & 4 ? s.z() : 0);
  return c;
}

// Finite, proper rotation, every bounding box corner in front of the camera (z > 0), and the face
// seen from its front: the model's z axis (into the object) points away from the camera at the
// face's centre. A SIFT match of a face seen from behind is impossible (it would be mirrored).
bool plausible(const Eigen::Isometry3d& T, const ObjectModel& m) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear();
  if (std::abs(R.determinant() - 1.0) > 1e-6 || !(R.transpose() * R).isIdentity(1e-6)) return false;
  for (const Eigen::Vector3d& c : box_corners(m)) {
    if (!((T * c).z() > 0)) return false;
  }
  const Eigen::Vector3d centre = T * Eigen::Vector3d(m.size.x() / 2.0, m.size.y() / 2.0, 0.0);
  return R.col(2).dot(centre) > 0;
}

// PCL reports "RANSAC found no model" through PCL_ERROR whenever no hypothesis has an inlier,
// the normal outcome on an image without the object. Its console verbosity is a process-global:
// while any estimate_pose is inside PCL's RANSAC it is lowered to L_ALWAYS (errors not printed),
// and the level found before is restored when the last one leaves (reference-counted under a
// mutex). Other PCL users in the process miss their error messages during that time.
class QuietPcl {
 public:
  QuietPcl() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (count()++ == 0) {
      saved() = pcl::console::getVerbosityLevel();
      pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    }
  }
  ~QuietPcl() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (--count() == 0) pcl::console::setVerbosityLevel(saved());
  }
  QuietPcl(const QuietPcl&) = delete;
  QuietPcl& operator=(const QuietPcl&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& count() {
    static int n = 0;
    return n;
  }
  static pcl::console::VERBOSITY_LEVEL& saved() {
    static pcl::console::VERBOSITY_LEVEL l = pcl::console::L_INFO;
    return l;
  }
};

struct Positioned {
  int match = 0;               // index into the matches
  Eigen::Vector3d model;       // feature position (model frame)
  Eigen::Vector3d camera;      // back-projected depth (optical frame)
};

// Umeyama (no scaling) of model -> camera over the given positioned points.
Eigen::Isometry3d umeyama(const std::vector<Positioned>& pts, const std::vector<int>& idx) {
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(idx.size())), dst(3, static_cast<Eigen::Index>(idx.size()));
  for (std::size_t i = 0; i < idx.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = pts[static_cast<std::size_t>(idx[i])].model;
    dst.col(static_cast<Eigen::Index>(i)) = pts[static_cast<std::size_t>(idx[i])].camera;
  }
  Eigen::Isometry3d T;
  T.matrix() = Eigen::umeyama(src, dst, false);
  return T;
}

// Indices of pts within dist of T * model, and the RMS distance over them.
std::vector<int> within(const std::vector<Positioned>& pts, const Eigen::Isometry3d& T, double dist, double& rms) {
  std::vector<int> out;
  double sum = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double e2 = (T * pts[i].model - pts[i].camera).squaredNorm();
    if (e2 < dist * dist) {
      out.push_back(static_cast<int>(i));
      sum += e2;
    }
  }
  rms = out.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(out.size()));
  return out;
}

void rigid_3d(const ObjectModel& model, const std::vector<Positioned>& pts, const PoseParams& p, ObjectPose& pose) {
  if (pts.size() < 3 || static_cast<int>(pts.size()) < p.match.min_inliers) return;
  pcl::PointCloud<pcl::PointXYZ>::Ptr src(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr dst(new pcl::PointCloud<pcl::PointXYZ>);
  src->reserve(pts.size());
  dst->reserve(pts.size());
  for (const Positioned& q : pts) {
    const Eigen::Vector3f a = q.model.cast<float>(), b = q.camera.cast<float>();
    src->push_back(pcl::PointXYZ(a.x(), a.y(), a.z()));
    dst->push_back(pcl::PointXYZ(b.x(), b.y(), b.z()));
  }
  // PCL seeds both the model's sampler (random = false) and RANSAC's generator (its default) with
  // 12345: a call repeats.
  auto reg = std::make_shared<pcl::SampleConsensusModelRegistration<pcl::PointXYZ>>(src, false);
  reg->setInputTarget(dst);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(reg, p.ransac_m);
  ransac.setMaxIterations(p.max_iterations);
  ransac.setNumberOfThreads(-1);
  {
    const QuietPcl quiet;
    if (!ransac.computeModel()) return;
  }
  Eigen::VectorXf c;
  ransac.getModelCoefficients(c);
  if (c.size() != 16) return;
  Eigen::Isometry3d T;
  T.matrix() = Eigen::Map<const Eigen::Matrix<float, 4, 4, Eigen::RowMajor>>(c.data()).cast<double>();
  if (!T.matrix().allFinite()) return;

  double rms = 0;
  std::vector<int> in = within(pts, T, p.ransac_m, rms);
  for (int round = 0; round < kRefineRounds && in.size() >= 3; ++round) {
    const Eigen::Isometry3d refined = umeyama(pts, in);
    if (!refined.matrix().allFinite()) break;
    double rms2 = 0;
    std::vector<int> in2 = within(pts, refined, p.ransac_m, rms2);
    if (in2.size() < in.size()) break;  // the RANSAC (or previous) transform explains more: keep it
    const bool same = in2 == in;
    T = refined;
    in = std::move(in2);
    rms = rms2;
    if (same) break;
  }
  pose.inliers = static_cast<int>(in.size());
  pose.object_in_camera = T;
  pose.rms_m = rms;
  pose.found = pose.inliers >= p.match.min_inliers && plausible(T, model) && rms <= 2 * p.ransac_m;
}

// A PnP candidate pose: its reprojection inliers and the depth check over those that have a depth.
struct PnPCandidate {
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  int depth_checked = 0;      // inliers with a usable depth
  double median_dz = HUGE_VAL;  // median |predicted z - measured depth| over them
  // The shape of the depth residuals: mean of min((e - median e)^2, (5 ransac_m)^2) over them, e the
  // signed residual. Blind to a common offset (PnP's distance is its weakest coordinate, about 1 %
  // of the distance: the same for both planar solutions), truncated against outlier depths.
  double depth_cost = HUGE_VAL;
  double rms = 0;             // RMS 3D distance over them
};

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r);
  }
  return T;
}

// Refines (Levenberg-Marquardt on the given inliers), takes the inliers of the refined pose
// (reprojection error < ransac_px), and scores it against the depth.
PnPCandidate refine_and_score(cv::Mat rvec, cv::Mat tvec, std::vector<int> in, const std::vector<cv::Point3f>& obj,
                              const std::vector<cv::Point2f>& img, const cv::Mat& K, double ransac_px,
                              double ransac_m, const std::vector<Positioned>& pts, const std::vector<int>& pt_of) {
  PnPCandidate c;
  rvec.convertTo(rvec, CV_64F);
  tvec.convertTo(tvec, CV_64F);
  for (int round = 0; round < 2 && in.size() >= 4; ++round) {
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> q;
    for (int i : in) {
      o.push_back(obj[static_cast<std::size_t>(i)]);
      q.push_back(img[static_cast<std::size_t>(i)]);
    }
    cv::solvePnPRefineLM(o, q, K, cv::noArray(), rvec, tvec);
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, rvec, tvec, K, cv::noArray(), proj);
    std::vector<int> in2;
    for (std::size_t i = 0; i < proj.size(); ++i) {
      const cv::Point2f d = proj[i] - img[i];
      if (d.x * d.x + d.y * d.y < ransac_px * ransac_px) in2.push_back(static_cast<int>(i));
    }
    const bool same = in2 == in;
    in = std::move(in2);
    if (same) break;
  }
  c.rvec = rvec;
  c.tvec = tvec;
  c.inliers = std::move(in);
  c.T = to_isometry(rvec, tvec);
  std::vector<double> e, dz;  // signed and absolute predicted - measured depth
  double sum = 0;
  for (int i : c.inliers) {
    const int j = pt_of[static_cast<std::size_t>(i)];
    if (j < 0) continue;
    const Positioned& q = pts[static_cast<std::size_t>(j)];
    const Eigen::Vector3d pred = c.T * q.model;
    e.push_back(pred.z() - q.camera.z());
    dz.push_back(std::abs(e.back()));
    sum += (pred - q.camera).squaredNorm();
  }
  c.depth_checked = static_cast<int>(dz.size());
  if (!dz.empty()) {
    const auto mid = static_cast<std::ptrdiff_t>(dz.size() / 2);
    c.rms = std::sqrt(sum / static_cast<double>(dz.size()));
    std::vector<double> tmp = e;
    std::nth_element(tmp.begin(), tmp.begin() + mid, tmp.end());
    const double offset = tmp[static_cast<std::size_t>(mid)];
    const double cap2 = 25 * ransac_m * ransac_m;
    double cost = 0;
    for (double v : e) cost += std::min((v - offset) * (v - offset), cap2);
    c.depth_cost = cost / static_cast<double>(e.size());
    std::nth_element(dz.begin(), dz.begin() + mid, dz.end());
    c.median_dz = dz[static_cast<std::size_t>(mid)];
  }
  return c;
}

void pnp(const ObjectModel& model, const std::vector<detail::FeatureMatch>& matches,
         const std::vector<Positioned>& pts, const CameraIntrinsics& k, const PoseParams& p, ObjectPose& pose) {
  if (matches.size() < 4 || static_cast<int>(matches.size()) < p.match.min_inliers) return;
  std::vector<cv::Point3f> obj;
  std::vector<cv::Point2f> img;
  obj.reserve(matches.size());
  img.reserve(matches.size());
  for (const detail::FeatureMatch& m : matches) {
    const Eigen::Vector3f& x = model.features[static_cast<std::size_t>(m.feature)].position;
    obj.emplace_back(x.x(), x.y(), x.z());
    img.emplace_back(static_cast<float>(m.pixel.x()), static_cast<float>(m.pixel.y()));
  }
  std::vector<int> pt_of(matches.size(), -1);
  for (std::size_t i = 0; i < pts.size(); ++i) pt_of[static_cast<std::size_t>(pts[i].match)] = static_cast<int>(i);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  std::vector<PnPCandidate> cands;
  try {
    cv::Mat rvec, tvec;
    std::vector<int> in;
    // OpenCV's RANSAC draws its samples from a fixed-seed cv::RNG: a call repeats.
    if (!cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, p.max_iterations,
                            static_cast<float>(p.match.ransac_px), 0.99, in, cv::SOLVEPNP_ITERATIVE) ||
        in.size() < 4) {
      pose.inliers = static_cast<int>(in.size());
      return;
    }
    cands.push_back(refine_and_score(rvec, tvec, in, obj, img, K, p.match.ransac_px, p.ransac_m, pts, pt_of));
    // A planar object's pose has two solutions of nearly the same reprojection error (the face
    // tilted one way or the other, IPPE gives both); the depth tells them apart.
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> q;
    for (int i : cands[0].inliers) {
      o.push_back(obj[static_cast<std::size_t>(i)]);
      q.push_back(img[static_cast<std::size_t>(i)]);
    }
    std::vector<cv::Mat> rvecs, tvecs;
    if (o.size() >= 4) cv::solvePnPGeneric(o, q, K, cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
    for (std::size_t i = 0; i < rvecs.size(); ++i) {
      cands.push_back(refine_and_score(rvecs[i], tvecs[i], cands[0].inliers, obj, img, K, p.match.ransac_px, p.ransac_m,
                                       pts, pt_of));
    }
  } catch (const cv::Exception&) {
    if (cands.empty()) return;  // degenerate input (e.g. all matches at one point): no pose
  }
  // Among the candidates with >= 80 % of the most inliers, the one whose depth residuals have the
  // least spread (depth_cost).
  std::size_t most = 0;
  for (const PnPCandidate& c : cands) most = std::max(most, c.inliers.size());
  const PnPCandidate* best = nullptr;
  for (const PnPCandidate& c : cands) {
    if (c.inliers.size() * 5 < most * 4) continue;
    if (!best || c.depth_cost < best->depth_cost) best = &c;
  }
  pose.inliers = static_cast<int>(best->inliers.size());
  pose.object_in_camera = best->T;
  pose.rms_m = best->rms;
  pose.found = pose.inliers >= p.match.min_inliers && plausible(best->T, model) &&
               best->depth_checked >= kMinDepthChecked && best->median_dz <= 5 * p.ransac_m;
}

}  // namespace

double pose_likelihood(int inliers, int min_inliers) {
  if (inliers < min_inliers || inliers <= kPoseFalseInliers) return 0.0;
  const double l = 1.0 - std::exp(-(inliers - kPoseFalseInliers) / kPoseLikelihoodScale);
  return std::min(l, std::nextafter(1.0, 0.0));
}

ObjectPose estimate_pose(const ObjectModel& model, const Image& image, const std::vector<float>& depth,
                         const CameraIntrinsics& intrinsics, const PoseParams& params) {
  check_inputs(model, image, depth, intrinsics, params);
  ObjectPose pose;
  const std::vector<detail::FeatureMatch> matches = detail::match_model(model, image, params.match.ratio);
  pose.matches = static_cast<int>(matches.size());

  std::vector<Positioned> pts;
  pts.reserve(matches.size());
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const Eigen::Vector2d& px = matches[i].pixel;
    double d = 0;
    if (!depth_at(depth, image.width, image.height, px.x(), px.y(), params.max_depth_step, d)) continue;
    Positioned q;
    q.match = static_cast<int>(i);
    q.model = model.features[static_cast<std::size_t>(matches[i].feature)].position.cast<double>();
    q.camera = Eigen::Vector3d((px.x() - intrinsics.cx) / intrinsics.fx * d, (px.y() - intrinsics.cy) / intrinsics.fy * d, d);
    pts.push_back(q);
  }
  pose.positioned = static_cast<int>(pts.size());

  if (params.method == PoseMethod::kRigid3D) {
    rigid_3d(model, pts, params, pose);
  } else {
    pnp(model, matches, pts, intrinsics, params, pose);
  }
  pose.likelihood = pose.found ? pose_likelihood(pose.inliers, params.match.min_inliers) : 0.0;
  return pose;
}

}  // namespace vsearch::recognition
