# vsearch_core: geometry of sensor configurations, logging, config loading, counters, base64.
vsearch_library(vsearch_core
  SOURCES src/geometry.cpp src/log.cpp src/config.cpp src/counters.cpp src/signals.cpp src/cli.cpp
          src/robot_description.cpp src/base64.cpp
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS OpenSSL::Crypto)
if(VSEARCH_BUILD_TESTS)
  vsearch_test(core_test LABEL unit SOURCES test/geometry_test.cpp test/config_test.cpp test/robot_description_test.cpp
    DEPS vsearch_core)
endif()
