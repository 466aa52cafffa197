# vsearch_rating: rating a sensor configuration (paper §III-C..E): the field of view Psi by ray
# casting through a dense view of the octree (a DDA that visits the same voxels as OctoMap's
# computeRayKeys), the detection probability DP and the new information NI with Imin / Imax;
# and the OctoMap baseline (computeRayKeys + search per voxel) it is held to.
vsearch_library(vsearch_rating
  SOURCES src/rating.cpp src/ray_template.cpp
  DEPS vsearch_core vsearch_world_model)
# Rater and the OctoMap baseline must round alike (their terms are compared exactly): no fused
# multiply-adds, whatever -march a build adds.
target_compile_options(vsearch_rating PRIVATE -ffp-contract=off)
if(VSEARCH_BUILD_TESTS)
  file(GLOB RATING_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(rating_test LABEL unit SOURCES ${RATING_TESTS} DEPS vsearch_rating)
endif()
