# vsearch_robot: the robot's motion as the HRP-2 gateway plans it: a view's body goal and head
# angles within the robot's limits, and the time-parametrised walk (turn, walk, turn) then head
# motion, with its distance, turning, head rotation and duration. Plain data, no DDS.
vsearch_library(vsearch_robot
  SOURCES src/motion.cpp
  DEPS vsearch_core Eigen3::Eigen)
if(VSEARCH_BUILD_TESTS)
  file(GLOB ROBOT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  if(ROBOT_TESTS)
    vsearch_test(robot_test LABEL unit SOURCES ${ROBOT_TESTS} DEPS vsearch_robot)
  endif()
endif()
