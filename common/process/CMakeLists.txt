# vsearch_process: the process supervisor (launcher, multi-process tests) and the restart policy
# (backoff, restarts per window). POSIX/Linux only.
vsearch_library(vsearch_process
  SOURCES src/supervisor.cpp src/restart_policy.cpp
  DEPS vsearch_core Threads::Threads)
if(VSEARCH_BUILD_TESTS)
  vsearch_test(process_test LABEL unit SOURCES test/supervisor_test.cpp test/restart_policy_test.cpp DEPS vsearch_process)
endif()
