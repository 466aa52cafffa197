# One executable per service, a thin main over a node that wires topics to library calls.
# Services find the robot description and the QoS profiles under deploy/ by default.
add_compile_definitions(VSEARCH_DEPLOY_DIR="${VSEARCH_DEPLOY_DIR}")
foreach(svc sim_plant map_server visibility_map rating_worker planner hrp2_gateway recognizer stereo)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${svc}/CMakeLists.txt)
    add_subdirectory(${svc})
  endif()
endforeach()
