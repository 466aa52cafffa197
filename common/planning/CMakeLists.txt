# vsearch_planning: the planner's decisions as plain data (paper §III-C, §III-G): the next-view
# strategies behind one interface (ours, the baselines and the references, chosen by name once)
# and the geometry of the views the mission adds to the candidates (repeats, confirm views of a
# detection, looks around where the robot stands). The planner service wires them to DDS.
vsearch_library(vsearch_planning
  SOURCES src/strategy.cpp src/views.cpp
  DEPS vsearch_core)
if(VSEARCH_BUILD_TESTS)
  file(GLOB PLANNING_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(planning_test LABEL unit SOURCES ${PLANNING_TESTS} DEPS vsearch_planning)
endif()
