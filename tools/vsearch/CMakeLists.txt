# build/bin/vsearch: the launcher and its subcommands.
add_executable(vsearch main.cpp services.cpp mission_files.cpp supervision.cpp lookaround.cpp mission.cpp record.cpp replay.cpp
               target_pictures.cpp replay_pictures.cpp live.cpp)
target_link_libraries(vsearch PRIVATE OpenSSL::Crypto vsearch_live vsearch_record vsearch_process vsearch_report vsearch_recognition vsearch_sim vsearch_bus vsearch_core)
target_compile_definitions(vsearch PRIVATE VSEARCH_DEPLOY_DIR="${VSEARCH_DEPLOY_DIR}" VSEARCH_DATA_DIR="${VSEARCH_DATA_DIR}")
vsearch_warnings(vsearch)
# The launcher starts the services: build them with it.
add_dependencies(vsearch sim_plant map_server visibility_map planner rating_worker hrp2_gateway recognizer)
