// The wide search's order over places: a cluster of places beyond a single nearer one is taken
// first when the cluster's gain outweighs the walk back; one stop is the gain-per-cost rule; the
// stops are distinct and good enough; bad inputs are refused by name.
#include "vsearch/planning/tour.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace vsearch::planning {
namespace {

// Places on a line: the robot at 0, positions xs; walks are straight.
struct Line {
  std::vector<double> from_robot;
  std::vector<std::vector<double>> between;
  explicit Line(const std::vector<double>& xs) {
    for (double a : xs) {
      from_robot.push_back(std::abs(a));
      between.emplace_back();
      for (double b : xs) between.back().push_back(std::abs(a - b));
    }
  }
};

TEST(Tour, AClusterBeyondIsTakenBeforeTheLonePlaceOnTheOtherSide) {
  // A lone place 2 m west (gain 1) and three 3 m east, 0.3 m apart (0.9 each), a view costing 5 m:
  // the gain per cost from here prefers the lone one (1 / 7 against 0.9 / 8), and walks back
  // across; the order takes the cluster first.
  const Line l({-2.0, 3.0, 3.3, 3.6});
  const Tour t = order_stops({1.0, 0.9, 0.9, 0.9}, l.from_robot, l.between, 5.0);
  ASSERT_EQ(t.order.size(), 4u);
  EXPECT_EQ(t.order.front(), 1u);
  EXPECT_EQ(t.order.back(), 0u);
  EXPECT_LT(t.cost, t.greedy_cost);
  // 0.9 (8 + 13.3 + 18.6) + 1 (18.6 + 5 + 5.6)
  EXPECT_NEAR(t.cost, 0.9 * (8 + 13.3 + 18.6) + 28.6 + 0.6, 1e-9);
}

TEST(Tour, OneStopAndStopsOnTheWayKeepTheGainPerCostRule) {
  const Line one({4.0});
  const Tour t = order_stops({2.0}, one.from_robot, one.between, 5.0);
  ASSERT_EQ(t.order.size(), 1u);
  EXPECT_NEAR(t.cost, 2.0 * 9.0, 1e-12);
  // Two places on the same side: the nearer first, as the greedy rule would.
  const Line two({1.0, 4.0});
  const Tour u = order_stops({1.0, 1.0}, two.from_robot, two.between, 5.0);
  EXPECT_EQ(u.order.front(), 0u);
  EXPECT_DOUBLE_EQ(u.cost, u.greedy_cost);
  // No way from stop 0 to the others: an order through it last.
  const Line three({1.0, 4.0, 5.0});
  auto between = three.between;
  for (std::size_t j = 1; j < 3; ++j) between[0][j] = std::numeric_limits<double>::infinity();
  const Tour w = order_stops({1.0, 1.0, 1.0}, three.from_robot, between, 5.0);
  EXPECT_EQ(w.order.back(), 0u);
  EXPECT_TRUE(std::isfinite(w.cost));
}

TEST(Tour, BadInputIsRefusedByName) {
  const Line l({1.0, 2.0});
  EXPECT_THROW(order_stops({1.0}, l.from_robot, l.between, 5.0), std::invalid_argument);
  EXPECT_THROW(order_stops({1.0, std::nan("")}, l.from_robot, l.between, 5.0), std::invalid_argument);
  EXPECT_THROW(order_stops({1.0, -1.0}, l.from_robot, l.between, 5.0), std::invalid_argument);
  EXPECT_THROW(order_stops({1.0, 1.0}, l.from_robot, l.between, 0.0), std::invalid_argument);
  const Line many({1, 2, 3, 4, 5, 6, 7, 8});
  EXPECT_THROW(order_stops(std::vector<double>(8, 1.0), many.from_robot, many.between, 5.0),
               std::invalid_argument);
  try {
    order_stops({1.0}, l.from_robot, l.between, 5.0);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1 gains, 2 distances"), std::string::npos) << e.what();
  }
}

Option option(double x, double y, double rf) {
  Option o;
  o.view.x = x;
  o.view.y = y;
  o.rf = rf;
  o.rated = true;
  return o;
}

TEST(Tour, StopsAreApartAndGoodEnough) {
  // Sorted best first: a second view 0.5 m from the best is the same place; one at a tenth of the
  // best's rating is not worth a stop; NaN positions are skipped.
  const std::vector<Option> options{option(0, 0, 10),           option(0.5, 0, 9), option(2, 0, 8),
                                    option(std::nan(""), 0, 7), option(0, 3, 5),   option(5, 5, 0.9)};
  const auto s = tour_stops(options, 1.0, 6, 0.25);
  EXPECT_EQ(s, (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(tour_stops(options, 1.0, 2, 0.25), (std::vector<std::size_t>{0, 2}));
  EXPECT_TRUE(tour_stops({}, 1.0, 6, 0.25).empty());
  EXPECT_TRUE(tour_stops({option(0, 0, 0)}, 1.0, 6, 0.25).empty());  // nothing worth a view
}

}  // namespace
}  // namespace vsearch::planning
