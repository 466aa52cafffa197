// Sensor pose conventions: optical z along the line of sight, x right, zero roll.
#include "vsearch/core/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vsearch::core {
namespace {

TEST(Geometry, SensorPoseLooksAlongPanTilt) {
  const SensorConfiguration c{1.0, 2.0, M_PI / 2, 0.0};
  const Eigen::Isometry3d t = sensor_pose(c, 1.5);
  EXPECT_TRUE(t.translation().isApprox(Eigen::Vector3d(1.0, 2.0, 1.5)));
  // A point 2 m ahead on the optical axis lies 2 m along +y in the world.
  EXPECT_TRUE((t * Eigen::Vector3d(0, 0, 2)).isApprox(Eigen::Vector3d(1.0, 4.0, 1.5)));
  // Optical x (right) is -x in the world when looking along +y; y (down) is -z.
  EXPECT_TRUE(t.linear().col(0).isApprox(Eigen::Vector3d(1, 0, 0) * 1.0));
  EXPECT_TRUE(t.linear().col(1).isApprox(Eigen::Vector3d(0, 0, -1)));
}

TEST(Geometry, TiltUpRaisesLineOfSight) {
  const Eigen::Vector3d d = line_of_sight(0.0, M_PI / 6);
  EXPECT_NEAR(d.z(), 0.5, 1e-12);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  const Eigen::Isometry3d t = sensor_pose({0, 0, 0, M_PI / 6}, 0);
  EXPECT_TRUE(t.linear().col(2).isApprox(d));
  EXPECT_NEAR(t.linear().col(0).z(), 0.0, 1e-12);  // zero roll
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
}

TEST(Geometry, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-M_PI / 2 - 2 * M_PI), -M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(0.25), 0.25, 1e-12);
}

}  // namespace
}  // namespace vsearch::core
