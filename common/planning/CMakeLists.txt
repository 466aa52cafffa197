# vsearch_planning: the planner's decisions as plain data (paper §III-C, §III-G): the next-view
# strategies behind one interface (ours, the baselines and the references, chosen by name once),
# the geometry of the views the mission adds to the candidates (repeats, confirm views of a
# detection, looks around where the robot stands), the mission's state machine (views, repeats,
# stalls, wide / deep / sweep, found, the end), its ways on the 2D map and the wide search's order over
# places (tour.hpp). The planner service
# wires them to DDS.
vsearch_library(vsearch_planning
  SOURCES src/strategy.cpp src/views.cpp src/mission.cpp src/ways.cpp src/tour.cpp
  DEPS vsearch_core vsearch_navigation)
if(VSEARCH_BUILD_TESTS)
  file(GLOB PLANNING_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(planning_test LABEL unit SOURCES ${PLANNING_TESTS} DEPS vsearch_planning)
endif()
