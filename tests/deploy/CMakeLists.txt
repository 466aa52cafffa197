# Deployment tests (deploy/, deploy/README.md): the discovery-server variant run for real on this
# machine (a fast-discovery-server on 127.0.0.1, every participant its client; DDS domain 56), and
# the container files parsed with docker-compose (no Docker engine needed).
add_test(NAME discovery_server_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/discovery_server_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(discovery_server_test PROPERTIES LABELS integration TIMEOUT 240 RUN_SERIAL TRUE)
add_test(NAME compose_config_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_config_test.sh)
set_tests_properties(compose_config_test PROPERTIES LABELS unit TIMEOUT 60)
