# vsearch_probability: the target presence probability p(v, t) over voxels and its Bayesian update
# after a view (paper §III-H, after Ye & Tsotsos): a detection raises p around the detected pose in
# proportion to its likelihood, a view without detection lowers p where the detector would have
# seen the target; then sum p = 1; the belief view by view with occlusion by the map
# (target_belief.hpp). Plain data, no DDS.
vsearch_library(vsearch_probability
  SOURCES src/target_probability.cpp src/target_belief.cpp
  DEPS vsearch_core vsearch_world_model Eigen3::Eigen)
if(VSEARCH_BUILD_TESTS)
  file(GLOB PROBABILITY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  if(PROBABILITY_TESTS)
    vsearch_test(probability_test LABEL unit SOURCES ${PROBABILITY_TESTS} DEPS vsearch_probability)
  endif()
endif()
