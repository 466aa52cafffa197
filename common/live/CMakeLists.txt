# vsearch_live: the live view of a mission for Foxglove: a server of the Foxglove WebSocket
# protocol (websocketpp + standalone asio, Debian's libwebsocketpp-dev and libasio-dev) and what
# it serves (every topic as CDR with its IDL, derived channels in Foxglove's JSON schemas).
# websocketpp, asio and OpenCV stay private to src/.
vsearch_library(vsearch_live
  SOURCES src/foxglove_server.cpp src/live_view.cpp
  DEPS vsearch_record vsearch_report vsearch_bus vsearch_core
  PRIVATE_DEPS opencv_core opencv_imgproc Threads::Threads)
target_include_directories(vsearch_live SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  vsearch_test(live_server_test LABEL unit SOURCES test/foxglove_server_test.cpp DEPS vsearch_live Threads::Threads)
endif()
