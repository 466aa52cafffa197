// The stereo library (see stereo.hpp): OpenCV's StereoSGBM / StereoBM, an ORB check of the
// rectification, the cloud, PNG input and output. The only translation unit with OpenCV headers.
#include "vsearch/stereo/stereo.hpp"

#include "vsearch/core/config.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace vsearch::stereo {

namespace {

const char* kContext = "stereo";

cv::Mat as_mat(const Image& i) {
  return cv::Mat(i.height, i.width, CV_8U, const_cast<std::uint8_t*>(i.grey.data()));
}

bool well_formed(const Image& i) {
  return i.width > 0 && i.height > 0 && i.grey.size() == static_cast<std::size_t>(i.width) * i.height;
}

Result refuse(const std::string& counter, const std::string& why) {
  Result r;
  r.counter = counter;
  r.error = why;
  return r;
}

std::string size_of(const Image& i) { return std::to_string(i.width) + " x " + std::to_string(i.height); }

}  // namespace

void StereoParams::validate() const {
  using core::require;
  require(std::isfinite(baseline) && baseline > 0 && baseline <= 10, kContext, "baseline", baseline,
          "must be in (0, 10] metres");
  require(min_disparity >= -1024 && min_disparity <= 1024, kContext, "min_disparity", min_disparity,
          "must be in -1024..1024 pixels");
  require(
      num_disparities == 0 || (num_disparities >= 16 && num_disparities <= 1024 && num_disparities % 16 == 0),
      kContext, "num_disparities", num_disparities,
      "must be a multiple of 16 in 16..1024 (0: from the pair)");
  require(block_size >= 1 && block_size <= 31 && block_size % 2 == 1, kContext, "block_size", block_size,
          "must be odd, in 1..31 pixels");
  require(p1 >= 0 && p2 >= 0 && (p1 == 0 || p2 == 0 || p2 > p1), kContext, "p2", p2,
          "must be > p1 (0: derived)");
  require(disp12_max_diff >= -1 && disp12_max_diff <= 1024, kContext, "disp12_max_diff", disp12_max_diff,
          "must be in -1..1024 (-1: off)");
  require(pre_filter_cap >= 1 && pre_filter_cap <= 63, kContext, "pre_filter_cap", pre_filter_cap,
          "must be in 1..63");
  require(uniqueness_ratio >= 0 && uniqueness_ratio <= 100, kContext, "uniqueness_ratio", uniqueness_ratio,
          "must be in 0..100 percent");
  require(speckle_window >= 0 && speckle_window <= 100000, kContext, "speckle_window", speckle_window,
          "must be in 0..100000 pixels");
  require(speckle_range >= 0 && speckle_range <= 1024, kContext, "speckle_range", speckle_range,
          "must be in 0..1024");
  if (mode != "sgbm" && mode != "hh" && mode != "sgbm3way")
    throw core::ConfigError(std::string(kContext) + ": mode = '" + mode + "': must be sgbm, hh or sgbm3way");
  require(std::isfinite(min_range) && min_range >= 0, kContext, "min_range", min_range,
          "must be >= 0 metres");
  require(std::isfinite(max_range) && max_range > min_range, kContext, "max_range", max_range,
          "must be > min_range (" + std::to_string(min_range) + ")");
  require(stride >= 1 && stride <= 16, kContext, "stride", stride, "must be in 1..16 pixels");
  require(std::isfinite(max_row_error) && max_row_error > 0, kContext, "max_row_error", max_row_error,
          "must be > 0 pixels");
  require(check_features >= 0 && check_features <= 100000, kContext, "check_features", check_features,
          "must be in 0..100000 (0: no check)");
}

StereoParams StereoParams::from_json(const nlohmann::json& j) {
  StereoParams p;
  core::ConfigReader r(j, kContext);
  r.get("baseline", p.baseline);
  r.get("min_disparity", p.min_disparity);
  r.get("num_disparities", p.num_disparities);
  r.get("block_size", p.block_size);
  r.get("p1", p.p1);
  r.get("p2", p.p2);
  r.get("disp12_max_diff", p.disp12_max_diff);
  r.get("pre_filter_cap", p.pre_filter_cap);
  r.get("uniqueness_ratio", p.uniqueness_ratio);
  r.get("speckle_window", p.speckle_window);
  r.get("speckle_range", p.speckle_range);
  r.get("mode", p.mode);
  r.get("min_range", p.min_range);
  r.get("max_range", p.max_range);
  r.get("stride", p.stride);
  r.get("max_row_error", p.max_row_error);
  r.get("check_features", p.check_features);
  r.finish();
  p.validate();
  return p;
}

nlohmann::json StereoParams::to_json() const {
  return {{"baseline", baseline},
          {"min_disparity", min_disparity},
          {"num_disparities", num_disparities},
          {"block_size", block_size},
          {"p1", p1},
          {"p2", p2},
          {"disp12_max_diff", disp12_max_diff},
          {"pre_filter_cap", pre_filter_cap},
          {"uniqueness_ratio", uniqueness_ratio},
          {"speckle_window", speckle_window},
          {"speckle_range", speckle_range},
          {"mode", mode},
          {"min_range", min_range},
          {"max_range", max_range},
          {"stride", stride},
          {"max_row_error", max_row_error},
          {"check_features", check_features}};
}

namespace {

// Features matched left to right: their row differences and disparities (pixels).
struct Matches {
  std::vector<double> dy, dx;
};

Matches orb_matches(const Image& left, const Image& right, int features) {
  Matches out;
  if (!well_formed(left) || !well_formed(right) || features <= 0) return out;
  // Keypoints of ORB's two finest pyramid levels only (coarser ones sit on a grid of 1.2^level
  // pixels), matched both ways with Lowe's ratio test: in repetitive texture a lone nearest
  // neighbour is often the wrong copy, and its row says nothing about the rig.
  auto orb = cv::ORB::create(features, 1.2f, 4);
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  orb->detectAndCompute(as_mat(left), cv::noArray(), kl, dl);
  orb->detectAndCompute(as_mat(right), cv::noArray(), kr, dr);
  if (dl.rows < 2 || dr.rows < 2) return out;
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> lr, rl;
  matcher.knnMatch(dl, dr, lr, 2);
  matcher.knnMatch(dr, dl, rl, 2);
  for (const auto& m : lr) {
    if (m.size() < 2 || m[0].distance > 0.8f * m[1].distance) continue;
    const auto& back = rl[static_cast<std::size_t>(m[0].trainIdx)];
    if (back.empty() || back[0].trainIdx != m[0].queryIdx) continue;  // not each other's best
    const cv::KeyPoint& a = kl[static_cast<std::size_t>(m[0].queryIdx)];
    const cv::KeyPoint& b = kr[static_cast<std::size_t>(m[0].trainIdx)];
    if (a.octave > 1 || b.octave > 1) continue;
    out.dy.push_back(std::fabs(a.pt.y - b.pt.y));
    out.dx.push_back(a.pt.x - b.pt.x);
  }
  return out;
}

constexpr std::size_t kMinMatches = 12;

double median_row_error(std::vector<double> dy) {
  if (dy.size() < kMinMatches) return -1.0;
  std::nth_element(dy.begin(), dy.begin() + static_cast<std::ptrdiff_t>(dy.size() / 2), dy.end());
  return dy[dy.size() / 2];
}

}  // namespace

double row_error(const Image& left, const Image& right, int features) {
  return median_row_error(orb_matches(left, right, features).dy);
}

int disparities_from_matches(std::vector<double> d, int width) {
  const int most = std::max(16, std::min(1024, width / 2 / 16 * 16));
  int n = width / 4 / 16 * 16;
  if (d.size() >= kMinMatches) {
    const auto k = static_cast<std::ptrdiff_t>(std::floor(0.98 * static_cast<double>(d.size() - 1)));
    std::nth_element(d.begin(), d.begin() + k, d.end());
    const double largest = std::max(0.0, d[static_cast<std::size_t>(k)]);
    n = static_cast<int>(std::ceil((1.25 * largest + 16.0) / 16.0)) * 16;
  }
  return std::clamp(n, 16, most);
}

Result disparity(const Image& left, const Image& right, const StereoParams& p, Matcher matcher) {
  if (!well_formed(left) || !well_formed(right)) {
    const Image& bad = well_formed(left) ? right : left;
    if (bad.width <= 0 || bad.height <= 0 || bad.grey.empty())
      return refuse("rejected.empty", std::string(&bad == &left ? "the left" : "the right") +
                                          " image is missing or empty (" + size_of(bad) + ")");
    return refuse("rejected.truncated", std::string(&bad == &left ? "the left" : "the right") +
                                            " image has " + std::to_string(bad.grey.size()) + " bytes for " +
                                            size_of(bad) + " pixels");
  }
  if (left.width != right.width || left.height != right.height)
    return refuse("rejected.size_mismatch", "the left image is " + size_of(left) + ", the right one " +
                                                size_of(right) + ": a pair has one size");
  if (left.width < std::max(16, p.num_disparities) + p.block_size)
    return refuse("rejected.too_small",
                  "the images are " + size_of(left) + ": narrower than num_disparities (" +
                      std::to_string(std::max(16, p.num_disparities)) + ") plus the block");
  Result r;
  Matches matches;
  if (p.check_features > 0 || p.num_disparities == 0)
    matches = orb_matches(left, right, p.check_features > 0 ? p.check_features : 500);
  if (p.num_disparities > 0) {
    r.num_disparities = p.num_disparities;
  } else {  // from the matches on one row (a wrong match rarely keeps the row)
    std::vector<double> on_row;
    for (std::size_t i = 0; i < matches.dx.size(); ++i)
      if (matches.dy[i] <= std::max(2.0, p.max_row_error)) on_row.push_back(matches.dx[i]);
    r.num_disparities = disparities_from_matches(std::move(on_row), left.width);
  }
  r.num_disparities = std::min(r.num_disparities, (left.width - p.block_size) / 16 * 16);
  if (p.check_features > 0) {
    r.row_error = median_row_error(matches.dy);
    if (r.row_error > p.max_row_error) {
      Result bad =
          refuse("rejected.unrectified", "the pair is not rectified: matched features differ by " +
                                             std::to_string(r.row_error) + " rows (median), more than " +
                                             std::to_string(p.max_row_error));
      bad.row_error = r.row_error;
      return bad;
    }
  }
  cv::Mat disp;
  if (matcher == Matcher::kSgbm) {
    const int area = p.block_size * p.block_size;
    const int mode = p.mode == "hh"         ? cv::StereoSGBM::MODE_HH
                     : p.mode == "sgbm3way" ? cv::StereoSGBM::MODE_SGBM_3WAY
                                            : cv::StereoSGBM::MODE_SGBM;
    auto sgbm =
        cv::StereoSGBM::create(p.min_disparity, r.num_disparities, p.block_size, p.p1 > 0 ? p.p1 : 8 * area,
                               p.p2 > 0 ? p.p2 : 32 * area, p.disp12_max_diff, p.pre_filter_cap,
                               p.uniqueness_ratio, p.speckle_window, p.speckle_range, mode);
    sgbm->compute(as_mat(left), as_mat(right), disp);
  } else {
    // StereoBM's own window: at least 15 pixels (a 5-pixel block matches too little texture to
    // pass its uniqueness test), as its users set it.
    auto bm = cv::StereoBM::create(r.num_disparities, std::max(15, p.block_size | 1));
    bm->setMinDisparity(p.min_disparity);
    bm->setUniquenessRatio(p.uniqueness_ratio);
    bm->setSpeckleWindowSize(p.speckle_window);
    bm->setSpeckleRange(p.speckle_range);
    bm->setDisp12MaxDiff(p.disp12_max_diff);
    bm->setPreFilterCap(p.pre_filter_cap);
    bm->compute(as_mat(left), as_mat(right), disp);
  }
  r.ok = true;
  r.disparity.width = disp.cols;
  r.disparity.height = disp.rows;
  r.disparity.value.assign(disp.ptr<std::int16_t>(0), disp.ptr<std::int16_t>(0) + disp.total());
  const int invalid_below = p.min_disparity * 16;
  std::size_t valid = 0;
  for (std::int16_t v : r.disparity.value) valid += v >= invalid_below;
  r.disparity.valid_fraction =
      static_cast<double>(valid) / static_cast<double>(std::max<std::size_t>(1, disp.total()));
  return r;
}

std::vector<Eigen::Vector3f> to_cloud(const Disparity& d, const Intrinsics& k, const StereoParams& p) {
  std::vector<Eigen::Vector3f> out;
  const double lowest = std::max(1.0, p.min_disparity + 1.0);  // pixels
  for (int v = 0; v < d.height; v += p.stride)
    for (int u = 0; u < d.width; u += p.stride) {
      const double disp = d.value[static_cast<std::size_t>(v) * d.width + u] / 16.0;
      if (!(disp >= lowest)) continue;
      const double z = depth_of(disp, k, p);
      if (z < p.min_range || z > p.max_range) continue;
      out.emplace_back(static_cast<float>((u - k.cx) * z / k.fx), static_cast<float>((v - k.cy) * z / k.fy),
                       static_cast<float>(z));
    }
  return out;
}

namespace {
bool write_mat(const std::string& path, const cv::Mat& m, std::string& why) {
  try {
    if (cv::imwrite(path, m)) return true;
    why = "cannot write " + path;
  } catch (const cv::Exception& e) {
    why = "cannot write " + path + ": " + e.what();
  }
  return false;
}
}  // namespace

bool write_png16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& values,
                 std::string& why) {
  if (width <= 0 || height <= 0 || values.size() != static_cast<std::size_t>(width) * height) {
    why = "cannot write " + path + ": " + std::to_string(values.size()) + " values for " +
          std::to_string(width) + " x " + std::to_string(height);
    return false;
  }
  return write_mat(path, cv::Mat(height, width, CV_16U, const_cast<std::uint16_t*>(values.data())), why);
}

bool write_grey_png(const std::string& path, const Image& image, std::string& why) {
  if (!well_formed(image)) {
    why = "cannot write " + path + ": the image is empty or truncated";
    return false;
  }
  return write_mat(path, as_mat(image), why);
}

bool write_disparity_png(const std::string& path, const Disparity& d, std::string& why) {
  std::vector<std::uint16_t> v(d.value.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>(std::max<int>(0, d.value[i]));
  return write_png16(path, d.width, d.height, v, why);
}

bool read_grey_png(const std::string& path, Image& out, std::string& why) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    why = path + ": missing (no such file)";
    return false;
  }
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    why = path + ": " + e.what();
    return false;
  }
  if (m.empty()) {
    why = path + ": missing or not an image";
    return false;
  }
  out.width = m.cols;
  out.height = m.rows;
  out.grey.assign(m.datastart, m.dataend);
  if (!m.isContinuous()) {
    out.grey.clear();
    for (int r = 0; r < m.rows; ++r)
      out.grey.insert(out.grey.end(), m.ptr<std::uint8_t>(r), m.ptr<std::uint8_t>(r) + m.cols);
  }
  return true;
}

}  // namespace vsearch::stereo
