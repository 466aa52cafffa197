# Multi-process tests: real services as processes, real DDS, on private domains
# (bus_test 41, perception loop 42, bad input 43/44, visibility map 45/46, planner 47/48/49,
# explore 50, gateway 51/52/57/58, search 53-55, record 63-67, security 68, multihost 72, survival 73/74,
# real maps 75, live view 76/77, stereo 80/81).
add_library(vsearch_test_harness STATIC harness.cpp)
target_link_libraries(vsearch_test_harness PUBLIC vsearch_process vsearch_bus GTest::gtest)
# The perception tests' measure of a map against the surfaces its views saw.
add_library(vsearch_surface_match STATIC surface_match.cpp)
target_link_libraries(vsearch_surface_match PUBLIC vsearch_test_harness vsearch_sim vsearch_world_model)
vsearch_warnings(vsearch_surface_match)
target_compile_definitions(vsearch_test_harness PRIVATE VSEARCH_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
vsearch_warnings(vsearch_test_harness)

vsearch_test(perception_loop_test LABEL integration TIMEOUT 240
  SOURCES perception_loop_test.cpp DEPS vsearch_surface_match)
vsearch_test(stereo_integration_test LABEL integration TIMEOUT 240
  SOURCES stereo_test.cpp DEPS vsearch_surface_match)
add_dependencies(stereo_integration_test sim_plant map_server stereo vsearch)
set_tests_properties(stereo_integration_test PROPERTIES RUN_SERIAL TRUE)
vsearch_test(bad_input_test LABEL component TIMEOUT 120
  SOURCES bad_input_test.cpp DEPS vsearch_test_harness vsearch_world_model)
vsearch_test(visibility_map_test LABEL integration TIMEOUT 300
  SOURCES visibility_map_test.cpp DEPS vsearch_test_harness vsearch_world_model vsearch_sim)
foreach(t perception_loop_test bad_input_test)
  add_dependencies(${t} sim_plant map_server)
endforeach()
add_dependencies(visibility_map_test sim_plant map_server visibility_map)
vsearch_test(planner_test LABEL integration TIMEOUT 300
  SOURCES planner_test.cpp DEPS vsearch_test_harness)
add_dependencies(planner_test sim_plant map_server visibility_map planner rating_worker)
vsearch_test(explore_test LABEL integration TIMEOUT 240
  SOURCES explore_test.cpp DEPS vsearch_test_harness vsearch_sim vsearch_core)
add_dependencies(explore_test vsearch)
vsearch_test(gateway_test LABEL integration TIMEOUT 240
  SOURCES gateway_test.cpp DEPS vsearch_test_harness)
add_dependencies(gateway_test sim_plant map_server visibility_map planner rating_worker hrp2_gateway)
# All use DDS domains of their own, but the loops are the heavier: run them alone.
set_tests_properties(perception_loop_test visibility_map_test planner_test explore_test PROPERTIES RUN_SERIAL TRUE)
# The search: its services' bad input (recognizer 53, map server's target probability 54) and a
# whole `vsearch search` mission (55).
vsearch_test(search_bad_input_test LABEL component TIMEOUT 120
  SOURCES search_bad_input_test.cpp DEPS vsearch_test_harness vsearch_recognition)
add_dependencies(search_bad_input_test recognizer map_server)
vsearch_test(search_test LABEL integration TIMEOUT 240
  SOURCES search_test.cpp DEPS vsearch_test_harness vsearch_sim vsearch_core)
target_compile_definitions(search_test PRIVATE VSEARCH_DATA_DIR="${VSEARCH_DATA_DIR}")
add_dependencies(search_test vsearch)
set_tests_properties(search_test PROPERTIES RUN_SERIAL TRUE)
# Recording and replay (63-67): vsearch record / replay between processes, and a recorded
# mission's decisions made again from its sensor side.
vsearch_test(record_test LABEL integration TIMEOUT 300
  SOURCES record_test.cpp DEPS vsearch_test_harness vsearch_record)
target_compile_definitions(record_test PRIVATE VSEARCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(record_test vsearch)
set_tests_properties(record_test PROPERTIES RUN_SERIAL TRUE)
# DDS security (68): make_pki.sh's material, permitted / restricted / foreign / plain
# participants (secure missions: tools/experiments/secure_missions.sh).
vsearch_test(security_test LABEL integration TIMEOUT 300
  SOURCES security_test.cpp DEPS vsearch_test_harness vsearch_record)
target_compile_definitions(security_test PRIVATE VSEARCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(security_test vsearch)
set_tests_properties(security_test PROPERTIES RUN_SERIAL TRUE)
# Several hosts (72): services over three network namespaces, a worker's link cut mid-mission.
add_test(NAME multihost_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(multihost_test PROPERTIES LABELS integration TIMEOUT 240 RUN_SERIAL TRUE)
# Survival (73/74): services kill -9'd mid-mission and restarted, SIGINT, the recorder killed.
add_test(NAME survival_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/survival_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
         ${CMAKE_SOURCE_DIR}/deploy/scenes)
set_tests_properties(survival_test PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
# Real maps (75): a variant of fr_079.bt moved down with strays below its floor, a synthetic
# outdoor map in a region, and the refusals (a start in contact, no floor, no room, huge bounds).
add_test(NAME real_map_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/real_map_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
         ${VSEARCH_DATA_DIR} ${CMAKE_SOURCE_DIR}/deploy/scenes)
set_tests_properties(real_map_test PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
# The live view for Foxglove, checked with Foxglove's own client from npm (tests/live/).
add_test(NAME live_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/live_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
         ${CMAKE_SOURCE_DIR}/deploy/scenes ${CMAKE_SOURCE_DIR}/tests/live)
set_tests_properties(live_test PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
