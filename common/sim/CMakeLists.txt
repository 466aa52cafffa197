# vsearch_sim: ground-truth scenes (JSON primitives or an OctoMap .bt) and the simulated
# stereo head (ray-cast depth with stereo-like noise). Scene files: deploy/scenes/README.md.
vsearch_library(vsearch_sim
  SOURCES src/scene.cpp src/depth_camera.cpp src/collision.cpp src/observable.cpp src/target.cpp src/image_camera.cpp src/start.cpp
  DEPS vsearch_core vsearch_world_model Eigen3::Eigen octomap nlohmann_json::nlohmann_json)
if(VSEARCH_BUILD_TESTS)
  file(GLOB SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(sim_test LABEL unit SOURCES ${SIM_TEST_SOURCES} DEPS vsearch_sim)
endif()
