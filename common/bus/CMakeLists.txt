# vsearch_bus: DDS plumbing over Fast DDS (participant from XML profiles, typed endpoints,
# request/reply, service status). The only library that links the generated IDL types.
vsearch_library(vsearch_bus
  SOURCES src/participant.cpp src/request_reply.cpp src/status_reporter.cpp src/convert.cpp src/convert_map.cpp src/robot_client.cpp src/map_replica.cpp
          src/convert_robot.cpp src/convert_target.cpp src/convert_json.cpp
  DEPS vsearch_msgs vsearch_core vsearch_world_model vsearch_robot vsearch_probability fastrtps fastcdr Eigen3::Eigen)
target_compile_definitions(vsearch_bus PRIVATE VSEARCH_DEPLOY_DIR="${VSEARCH_DEPLOY_DIR}")
if(VSEARCH_BUILD_TESTS)
  vsearch_test(bus_test LABEL component SOURCES test/bus_test.cpp DEPS vsearch_bus vsearch_record)
endif()
