// The next-view strategies (see strategy.hpp).
#include "vsearch/planning/strategy.hpp"

#include <cmath>
#include <stdexcept>

namespace vsearch::planning {
namespace {

class Visibility : public Strategy {
 public:
  const char* name() const override { return "visibility"; }
  bool aims_at_places() const override { return true; }
  bool orders_places() const override { return true; }
  double gain(const RatedView& v, const Weights& w) const override {
    return detection_gain(v, w) + w.lambda_ni * v.ni;
  }
  double detection_gain(const RatedView& v, const Weights& w) const override { return w.lambda_dp * v.dp; }
  double rate(const RatedView& v, const Weights& w) override {
    const double g = gain(v, w);
    if (w.wide && w.cost_length_m > 0) return g / (1.0 + v.nf / w.cost_length_m);
    return g - w.lambda_mc * v.mc;
  }
};

class Explore : public Visibility {
 public:
  const char* name() const override { return "explore"; }
  bool aims_at_places() const override { return false; }
  double wide_lambda_dp(double) const override { return 0.0; }
};

class Random : public Strategy {
 public:
  explicit Random(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 1) {}
  const char* name() const override { return "random"; }
  double rate(const RatedView&, const Weights&) override {
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state_ >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

class NearestFrontier : public Strategy {
 public:
  const char* name() const override { return "nearest_frontier"; }
  double rate(const RatedView& v, const Weights&) override { return -v.nf; }
};

class Imax : public Strategy {
 public:
  const char* name() const override { return "imax"; }
  double rate(const RatedView& v, const Weights& w) override { return w.lambda_ni_explore * v.i_max - w.lambda_mc * v.mc; }
};

class Oracle : public Strategy {
 public:
  explicit Oracle(const Eigen::Vector3d& target) : target_(target) {}
  const char* name() const override { return "oracle"; }
  double rate(const RatedView& v, const Weights&) override { return -std::hypot(v.x - target_.x(), v.y - target_.y()); }
  std::optional<Eigen::Vector3d> known_target() const override { return target_; }
  bool worth_looking_first(double beyond, double reachable, double) const override { return beyond > reachable + 0.5; }

 private:
  Eigen::Vector3d target_;
};

}  // namespace

const std::vector<std::string>& strategy_names() {
  static const std::vector<std::string> names{"visibility", "random", "nearest_frontier", "imax", "oracle", "explore"};
  return names;
}

std::unique_ptr<Strategy> make_strategy(const std::string& name, const StrategyParams& params) {
  if (name == "visibility") return std::make_unique<Visibility>();
  if (name == "explore") return std::make_unique<Explore>();
  if (name == "random") return std::make_unique<Random>(params.seed);
  if (name == "nearest_frontier") return std::make_unique<NearestFrontier>();
  if (name == "imax") return std::make_unique<Imax>();
  if (name == "oracle") {
    if (!params.target || !params.target->allFinite())
      throw std::invalid_argument("strategy 'oracle' needs the target's true position (finite x, y, z)");
    return std::make_unique<Oracle>(*params.target);
  }
  std::string known;
  for (const auto& n : strategy_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("strategy '" + name + "' is not one of " + known);
}

}  // namespace vsearch::planning
