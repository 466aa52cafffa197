// Every topic of the system and the QoS profile (deploy/qos/vsearch_profiles.xml) it uses, in
// one place. Profiles: "state" (reliable, transient-local, keep-last 1: late joiners get the
// latest), "stream" (reliable, volatile, keep-all: every sample matters), "large_state" (as
// state, for multi-MB samples), "status" (as state; readers keep 64 so every service's latest
// status survives on the one shared topic), "delta" (transient-local, keep-last kDeltaHistory:
// a late joiner gets the latest snapshot and every delta after it).
#pragma once

namespace vsearch::bus {

struct TopicSpec {
  const char* name;
  const char* qos;  // data_writer / data_reader profile name
};

inline constexpr TopicSpec kRobotState{"robot/state", "state"};
inline constexpr TopicSpec kRobotCommand{"robot/command", "stream"};
inline constexpr TopicSpec kCommandResult{"robot/command_result", "stream"};
inline constexpr TopicSpec kCaptureRequest{"sensor/capture", "stream"};
inline constexpr TopicSpec kSensorCloud{"sensor/cloud", "stream"};
inline constexpr TopicSpec kSensorImage{"sensor/image", "stream"};
inline constexpr TopicSpec kSensorStereo{"sensor/stereo", "stream"};  // the stereo head's pair (issue 18)
inline constexpr TopicSpec kMapDelta{"map/delta", "delta"};
// The delta profile keeps this many versions for late joiners; snapshots come at least as often.
inline constexpr int kDeltaHistory = 32;
inline constexpr TopicSpec kMapSnapshot{"map/snapshot", "large_state"};
inline constexpr TopicSpec kMapGrid2D{"map/grid2d", "state"};
inline constexpr TopicSpec kMapInfo{"map/info", "stream"};
inline constexpr TopicSpec kTargetProbability{"map/target_probability", "large_state"};
inline constexpr TopicSpec kTargetBelief{"map/target_belief", "stream"};
inline constexpr TopicSpec kCandidates{"vismap/candidates", "state"};
inline constexpr TopicSpec kVisibilityHeat{"vismap/heat", "state"};
inline constexpr TopicSpec kRatingResult{"rating/result", "stream"};
inline constexpr TopicSpec kRatingHeartbeat{"rating/heartbeat", "stream"};
inline constexpr TopicSpec kNextView{"planner/next_view", "stream"};
inline constexpr TopicSpec kViewReached{"gateway/view_reached", "stream"};
inline constexpr TopicSpec kDetections{"recognizer/detections", "stream"};
// "delta": a launcher that matches a restarted planner late still gets its views' progress.
inline constexpr TopicSpec kMissionProgress{"mission/progress", "delta"};
inline constexpr TopicSpec kServiceStatus{"vsearch/status", "status"};
inline constexpr TopicSpec kServiceRequest{"vsearch/request", "stream"};
inline constexpr TopicSpec kServiceReply{"vsearch/reply", "stream"};
// Every fixed topic above (the recorder's and replayer's table of QoS).
inline constexpr TopicSpec kAllTopics[] = {
    kRobotState,   kRobotCommand, kCommandResult,   kCaptureRequest, kSensorCloud,     kSensorImage,
    kSensorStereo, kMapDelta,     kMapSnapshot,     kMapGrid2D,      kMapInfo,         kTargetProbability,
    kTargetBelief, kCandidates,   kVisibilityHeat,  kRatingResult,   kRatingHeartbeat, kNextView,
    kViewReached,  kDetections,   kMissionProgress, kServiceStatus,  kServiceRequest,  kServiceReply};
// Rating jobs go to one topic per worker: rating/job/<worker id>.
inline constexpr const char* kRatingJobPrefix = "rating/job/";
inline constexpr const char* kRatingJobQos = "stream";

}  // namespace vsearch::bus
