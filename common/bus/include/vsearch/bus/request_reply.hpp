// Request/reply over two topics (fastddsgen 2.3 generates no RPC): a Requester sends a
// ServiceRequest with a fresh correlation id and waits for the ServiceReply that carries it;
// a Replier answers the requests addressed to its service name. Both topics are volatile, and
// a reader that has not matched yet misses a sample even when the writer already sees it, so
// the Requester resends the request (same correlation id) until the reply comes; the Replier
// answers a repeated request with its cached reply instead of running the handler again.
// Replies to other requesters and duplicate replies are ignored.
#pragma once

#include "vsearch/bus/participant.hpp"

#include <vsearch/msg/commonPubSubTypes.h>

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace vsearch::bus {

struct Reply {
  int error_code = 0;  // 0: success
  std::string message;
  std::string body_json;
};

class Requester {
 public:
  Requester(Participant& p, std::string requester_id);
  // Sends and waits for the reply; nullopt when none came within timeout (including the
  // time to discover the service).
  std::optional<Reply> call(const std::string& service, const std::string& operation,
                            const std::string& body_json, std::chrono::milliseconds timeout);

 private:
  void on_reply(const msg::ServiceReply& r);
  std::string id_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t next_id_ = 1;
  std::map<std::uint64_t, std::optional<Reply>> pending_;
  std::unique_ptr<Writer<msg::ServiceRequestPubSubType>> out_;
  std::unique_ptr<Reader<msg::ServiceReplyPubSubType>> in_;
};

class Replier {
 public:
  // The handler runs on the DDS receive thread; an exception becomes error_code -1 with its
  // message.
  using Handler = std::function<Reply(const std::string& operation, const std::string& body_json)>;
  Replier(Participant& p, std::string service, Handler handler);

 private:
  void on_request(const msg::ServiceRequest& r);
  std::string service_;
  Handler handler_;
  std::mutex mutex_;
  std::map<std::pair<std::string, std::uint64_t>, msg::ServiceReply> answered_;  // the latest kCacheSize
  std::deque<std::pair<std::string, std::uint64_t>> answered_order_;
  static constexpr std::size_t kCacheSize = 256;
  std::unique_ptr<Writer<msg::ServiceReplyPubSubType>> out_;
  std::unique_ptr<Reader<msg::ServiceRequestPubSubType>> in_;
};

}  // namespace vsearch::bus
