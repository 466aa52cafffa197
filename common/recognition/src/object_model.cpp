// Object models (see object_model.hpp): image checks and loading, the planar model's SIFT
// features and recognition range, and the checked binary file format. Also the OpenCV helpers
// (image -> grey cv::Mat, SIFT extraction) that detect.cpp shares, in namespace detail.
#include "vsearch/recognition/object_model.hpp"

#include "match.hpp"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <type_traits>

namespace vsearch::recognition {

namespace detail {

// A grey cv::Mat of img (copied; img is checked first).
cv::Mat to_gray(const Image& img) {
  check_image(img);
  if (img.encoding == "mono8") {
    return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data.data())).clone();
  }
  const cv::Mat color(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
  cv::Mat gray;
  cv::cvtColor(color, gray, img.encoding == "rgb8" ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

// SIFT (OpenCV defaults) keypoints and CV_32F descriptors (one row each) of a grey image.
void sift(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  keypoints.clear();
  descriptors.release();
  cv::SIFT::create()->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  if (!descriptors.empty() && descriptors.type() != CV_32F) descriptors.convertTo(descriptors, CV_32F);
}

}  // namespace detail

namespace {

int channels_of(const std::string& encoding) {
  if (encoding == "mono8") return 1;
  if (encoding == "rgb8" || encoding == "bgr8") return 3;
  return 0;
}

bool positive_finite(double v) { return std::isfinite(v) && v > 0; }

constexpr char kMagic[8] = {'V', 'S', 'O', 'B', 'J', 'M', 'D', 'L'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kFeatureBytes = (3 + 1 + 128) * sizeof(float);

class Writer {
 public:
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const char*>(p);
    buf_.insert(buf_.end(), b, b + n);
  }
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    raw(&v, sizeof v);
  }
  const std::vector<char>& bytes() const { return buf_; }

 private:
  std::vector<char> buf_;
};

class Reader {
 public:
  Reader(std::vector<char> bytes, std::string path) : buf_(std::move(bytes)), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("load_model: " + path_ + ": " + what);
  }
  std::size_t remaining() const { return buf_.size() - pos_; }
  void raw(void* p, std::size_t n, const char* field) {
    if (remaining() < n) {
      fail(std::string("truncated file (reading ") + field + " at byte " + std::to_string(pos_) + " of " +
           std::to_string(buf_.size()) + ")");
    }
    std::memcpy(p, buf_.data() + pos_, n);
    pos_ += n;
  }
  template <class T>
  T get(const char* field) {
    T v{};
    raw(&v, sizeof v, field);
    return v;
  }
  float get_finite_float(const char* field) {
    const auto v = get<float>(field);
    if (!std::isfinite(v)) fail(std::string("non-finite value in ") + field);
    return v;
  }
  double get_finite_double(const char* field) {
    const auto v = get<double>(field);
    if (!std::isfinite(v)) fail(std::string("non-finite value in ") + field);
    return v;
  }

 private:
  std::vector<char> buf_;
  std::string path_;
  std::size_t pos_ = 0;
};

}  // namespace

void check_image(const Image& img) {
  const int ch = channels_of(img.encoding);
  if (ch == 0) {
    throw std::invalid_argument("image: unknown encoding '" + img.encoding + "' (expected mono8, rgb8 or bgr8)");
  }
  if (img.width <= 0 || img.height <= 0 || img.width > kMaxImageSide || img.height > kMaxImageSide) {
    throw std::invalid_argument("image: width/height " + std::to_string(img.width) + "x" +
                                std::to_string(img.height) + " out of range (1.." +
                                std::to_string(kMaxImageSide) + ")");
  }
  const std::size_t expected = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) *
                               static_cast<std::size_t>(ch);
  if (img.data.size() != expected) {
    throw std::invalid_argument("image: data size " + std::to_string(img.data.size()) + " != width*height*channels " +
                                std::to_string(expected) + " for " + img.encoding);
  }
}

Image load_image(const std::string& path) {
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("load_image: " + path + ": " + e.what());
  }
  if (m.empty()) throw std::runtime_error("load_image: " + path + ": cannot read or decode the file");
  if (m.cols > kMaxImageSide || m.rows > kMaxImageSide) {
    throw std::runtime_error("load_image: " + path + ": image larger than " + std::to_string(kMaxImageSide));
  }
  if (!m.isContinuous()) m = m.clone();
  Image img;
  img.width = m.cols;
  img.height = m.rows;
  img.encoding = "mono8";
  img.data.assign(m.data, m.data + m.total());
  return img;
}

ObjectModel build_planar_model(const Image& face, double width_m, const std::string& name, double focal_px,
                               int image_px, double min_feature_px) {
  check_image(face);
  if (!positive_finite(width_m)) throw std::invalid_argument("build_planar_model: width_m must be finite and > 0");
  if (!positive_finite(focal_px)) throw std::invalid_argument("build_planar_model: focal_px must be finite and > 0");
  if (image_px <= 0) throw std::invalid_argument("build_planar_model: image_px must be > 0");
  if (!positive_finite(min_feature_px)) {
    throw std::invalid_argument("build_planar_model: min_feature_px must be finite and > 0");
  }
  const cv::Mat gray = detail::to_gray(face);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detail::sift(gray, kps, desc);
  if (kps.empty()) throw std::runtime_error("build_planar_model: no SIFT feature in the image of '" + name + "'");

  const double s = width_m / face.width;
  ObjectModel m;
  m.name = name;
  m.size = Eigen::Vector3f(static_cast<float>(width_m), static_cast<float>(s * face.height), 0.f);
  m.focal_px = focal_px;
  m.model_width_px = face.width;
  m.model_height_px = face.height;
  m.features.reserve(kps.size());
  std::vector<double> metric;
  metric.reserve(kps.size());
  for (std::size_t i = 0; i < kps.size(); ++i) {
    Feature f;
    f.position = Eigen::Vector3f(static_cast<float>(kps[i].pt.x * s), static_cast<float>(kps[i].pt.y * s), 0.f);
    f.scale = kps[i].size;
    const float* row = desc.ptr<float>(static_cast<int>(i));
    std::copy(row, row + 128, f.descriptor.begin());
    m.features.push_back(f);
    metric.push_back(kps[i].size * s);
  }
  const double largest = std::max(m.size.x(), m.size.y());
  m.rmin = focal_px * largest / image_px;
  // Usable features: imaged at >= min_feature_px pixels at rmin (see the header).
  std::sort(metric.begin(), metric.end());
  std::vector<double> usable;
  for (double v : metric) {
    if (v * focal_px / m.rmin >= min_feature_px) usable.push_back(v);
  }
  const double m10 = usable.empty()
                         ? metric.back()
                         : usable[static_cast<std::size_t>(std::floor(0.1 * static_cast<double>(usable.size() - 1)))];
  m.rmax = focal_px * m10 / min_feature_px;
  return m;
}

void save_model(const ObjectModel& m, const std::string& path) {
  const auto finite3 = [](const Eigen::Vector3f& v) { return v.allFinite(); };
  if (!finite3(m.size) || !std::isfinite(m.rmin) || !std::isfinite(m.rmax) || !std::isfinite(m.focal_px)) {
    throw std::invalid_argument("save_model: non-finite size, range or focal in model '" + m.name + "'");
  }
  Writer w;
  w.raw(kMagic, sizeof kMagic);
  w.put<std::uint32_t>(kVersion);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(m.name.size()));
  w.raw(m.name.data(), m.name.size());
  for (int i = 0; i < 3; ++i) w.put<float>(m.size[i]);
  w.put<double>(m.rmin);
  w.put<double>(m.rmax);
  w.put<double>(m.focal_px);
  w.put<std::int32_t>(m.model_width_px);
  w.put<std::int32_t>(m.model_height_px);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(m.features.size()));
  for (const Feature& f : m.features) {
    if (!finite3(f.position) || !std::isfinite(f.scale) ||
        !std::all_of(f.descriptor.begin(), f.descriptor.end(), [](float v) { return std::isfinite(v); })) {
      throw std::invalid_argument("save_model: non-finite feature in model '" + m.name + "'");
    }
    for (int i = 0; i < 3; ++i) w.put<float>(f.position[i]);
    w.put<float>(f.scale);
    w.raw(f.descriptor.data(), f.descriptor.size() * sizeof(float));
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("save_model: " + path + ": cannot open for writing");
  out.write(w.bytes().data(), static_cast<std::streamsize>(w.bytes().size()));
  out.close();
  if (!out) throw std::runtime_error("save_model: " + path + ": write failed");
}

ObjectModel load_model(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("load_model: " + path + ": cannot open");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error("load_model: " + path + ": read error");
  Reader r(std::move(bytes), path);

  char magic[8];
  r.raw(magic, sizeof magic, "magic");
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0) r.fail("bad magic (not a VSOBJMDL object model)");
  const auto version = r.get<std::uint32_t>("version");
  if (version != kVersion) {
    r.fail("unsupported version " + std::to_string(version) + " (expected " + std::to_string(kVersion) + ")");
  }
  ObjectModel m;
  const auto name_len = r.get<std::uint32_t>("name length");
  if (name_len > r.remaining()) {
    r.fail("name length " + std::to_string(name_len) + " beyond the file size");
  }
  m.name.resize(name_len);
  r.raw(m.name.data(), name_len, "name");
  for (int i = 0; i < 3; ++i) m.size[i] = r.get_finite_float("size");
  if ((m.size.array() < 0.f).any()) r.fail("negative size");
  m.rmin = r.get_finite_double("rmin");
  m.rmax = r.get_finite_double("rmax");
  m.focal_px = r.get_finite_double("focal_px");
  if (m.rmin < 0 || m.rmax < 0 || m.focal_px < 0) r.fail("negative rmin, rmax or focal_px");
  m.model_width_px = r.get<std::int32_t>("model_width_px");
  m.model_height_px = r.get<std::int32_t>("model_height_px");
  if (m.model_width_px < 0 || m.model_height_px < 0 || m.model_width_px > kMaxImageSide ||
      m.model_height_px > kMaxImageSide) {
    r.fail("model image size out of range");
  }
  const auto count = r.get<std::uint32_t>("feature count");
  if (count > r.remaining() / kFeatureBytes) {
    r.fail("feature count " + std::to_string(count) + " beyond the file size (room for " +
           std::to_string(r.remaining() / kFeatureBytes) + ")");
  }
  m.features.resize(count);
  for (Feature& f : m.features) {
    for (int i = 0; i < 3; ++i) f.position[i] = r.get_finite_float("feature position");
    f.scale = r.get_finite_float("feature scale");
    if (f.scale < 0) r.fail("negative feature scale");
    for (float& d : f.descriptor) d = r.get_finite_float("feature descriptor");
  }
  if (r.remaining() != 0) r.fail(std::to_string(r.remaining()) + " unexpected bytes after the last feature");
  return m;
}

}  // namespace vsearch::recognition
