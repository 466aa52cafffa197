// A server of the Foxglove WebSocket protocol (foxglove.websocket.v1, the one foxglove_bridge
// speaks; spec: github.com/foxglove/ws-protocol docs/spec.md) on websocketpp + asio: Foxglove
// (or any client of the protocol) connects to ws://host:PORT, is told the channels
// (advertise), subscribes, and gets each message of its subscriptions as a binary frame.
//
//   live::FoxgloveServer server(8765, "vsearch");
//   const auto id = server.add_channel({"robot/state", "cdr", "vsearch::msg::RobotState", idl, "omgidl"});
//   server.send(id, t_ns, bytes.data(), bytes.size());   // from any thread
//
// A client can change nothing for the rest: what it sends that is not a well-formed subscribe or
// unsubscribe is answered by a status message and counted ("rejected.*"), a message larger
// than 64 KiB closes its connection, a client that does not keep up loses messages (counted
// "dropped.slow_client") instead of holding memory or the sender.
#pragma once

#include "vsearch/core/counters.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace vsearch::live {

struct LiveChannel {
  std::string topic;
  std::string encoding;         // "cdr", "json"
  std::string schema_name;      // "vsearch::msg::RobotState", "foxglove.Grid"
  std::string schema;           // the IDL text, a JSON schema
  std::string schema_encoding;  // "omgidl", "jsonschema"
};

class FoxgloveServer {
 public:
  // Listens on all interfaces at port (0: a free one) and serves from its own thread; throws
  // std::runtime_error when it cannot listen.
  FoxgloveServer(std::uint16_t port, std::string name);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  std::uint16_t port() const;
  // A new channel, advertised to the clients connected and to each one that comes. Its id. With
  // latch > 0 its last latch messages go to each new subscription first (DDS's transient-local
  // state: the map, the scene, the progress so far).
  std::uint32_t add_channel(const LiveChannel& channel, std::size_t latch = 0);
  // To every client subscribed to the channel (time: the message's, ns since the epoch).
  void send(std::uint32_t channel, std::uint64_t time_ns, const void* data, std::size_t size);
  void send(std::uint32_t channel, std::uint64_t time_ns, const std::string& data) {
    send(channel, time_ns, data.data(), data.size());
  }
  // Whether any client is subscribed to the channel.
  bool subscribed(std::uint32_t channel) const;
  std::size_t clients() const;
  // "connections", "messages_sent", "bytes_sent", "dropped.slow_client", "rejected.*", ...
  core::Counters& counters();
  // Closes every connection and stops serving. Idempotent.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsearch::live
