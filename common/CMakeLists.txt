# Libraries: every algorithm lives here as plain-data functions, testable without DDS.
#   core         geometry of sensor configurations, logging, config, counters
#   world_model  occupancy octree (OctoMap), dense views, boundary voxels, 2D projection, deltas
#   sim          ground-truth scenes and the simulated stereo head
#   process      the process supervisor (launcher, multi-process tests)
#   visibility   the visibility map (paper §II-C), reachable area, local maxima (§II-D)
#   navigation   inflated obstacles, navigation function NF, A*, motion cost (§III-F)
#   rating       rating a configuration (§III-C..E): field of view by ray casting, DP, NI
#   planning     next-view strategies behind one interface, the mission's own views (repeats, confirm, look around)
#   robot        the robot's motion: view goals within limits, time-parametrised walk + head motion
#   report       the mission report's pictures (map top view with path and frustums, progress plots)
#   stereo       depth from the stereo head's rectified pair (StereoSGBM), its cloud
#   recognition  object models (SIFT features, Rmin / Rmax) and their detection with RANSAC
#   probability  the target probability p(v, t) and its Bayesian update after a view (§III-H)
#   bus          DDS plumbing: participants, QoS profiles, typed endpoints, request/reply
#   record       MCAP files; the recorder and replayer of the bus (raw CDR, IDL schemas), the topic tap
#   live         the live view for Foxglove: a Foxglove WebSocket server and the channels it serves
foreach(lib core world_model sim visibility navigation rating planning robot report stereo recognition probability process bus record live)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt)
    add_subdirectory(${lib})
  endif()
endforeach()
