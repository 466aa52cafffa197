# vsearch_world_model: the occupancy octree (OctoMap), dense views, boundary voxels, the 2D
# projection, deltas between map versions, and the PCL cloud filter (PCL stays private: its
# headers are only included by src/cloud_filter.cpp).
vsearch_library(vsearch_world_model
  SOURCES src/occupancy_map.cpp src/bt_io.cpp src/dense_view.cpp src/projection.cpp
          src/cloud_filter.cpp src/coverage.cpp src/ground.cpp
  DEPS ${OCTOMAP_LIBRARIES} Eigen3::Eigen
  PRIVATE_DEPS ${PCL_LIBRARIES})
target_include_directories(vsearch_world_model SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
if(VSEARCH_SANITIZE)
  # Eigen picks its aligned allocator by __SANITIZE_ADDRESS__: with ASan here and not in the
  # PCL libraries, clouds PCL allocates would be freed the other way. UBSan stays on.
  set_source_files_properties(src/cloud_filter.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=address")
endif()

if(VSEARCH_BUILD_TESTS)
  file(GLOB WORLD_MODEL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(world_model_test LABEL unit SOURCES ${WORLD_MODEL_TESTS} DEPS vsearch_world_model)
endif()
