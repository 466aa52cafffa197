// The Foxglove WebSocket server (see foxglove_server.hpp): websocketpp's asio server, the
// protocol's JSON operations (serverInfo, advertise, subscribe, unsubscribe, status) and its
// binary message frames (opcode 1, subscription id u32, time u64, payload; little-endian).
#define ASIO_STANDALONE
#include "vsearch/live/foxglove_server.hpp"

#include "vsearch/core/log.hpp"

#include <nlohmann/json.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace vsearch::live {

namespace {
using Server = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;
constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::size_t kMaxClientMessage = 64 * 1024;
// A client whose unsent frames pass this loses what comes until it catches up.
constexpr std::size_t kMaxBuffered = 32u << 20;

enum StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
}  // namespace

struct FoxgloveServer::Impl {
  std::string name;
  Server server;
  std::thread thread;
  core::Counters counters;

  mutable std::mutex mutex;  // guards channels, latched, clients, stopped
  std::map<std::uint32_t, LiveChannel> channels;
  // A channel's last messages (time, payload), sent to each new subscription: a client that
  // comes mid-mission sees the map, the scene and the progress so far at once.
  struct Latch {
    std::size_t depth = 0;
    std::deque<std::pair<std::uint64_t, std::string>> messages;
  };
  std::map<std::uint32_t, Latch> latched;
  std::uint32_t next_channel = 1;
  struct Client {
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
    std::string address;
  };
  std::map<Handle, Client, std::owner_less<Handle>> clients;
  bool stopped = false;
  std::uint16_t port = 0;

  static nlohmann::json channel_json(std::uint32_t id, const LiveChannel& c) {
    return {{"id", id},
            {"topic", c.topic},
            {"encoding", c.encoding},
            {"schemaName", c.schema_name},
            {"schema", c.schema},
            {"schemaEncoding", c.schema_encoding}};
  }

  void send_text(Handle h, const nlohmann::json& j) {
    websocketpp::lib::error_code ec;
    server.send(h, j.dump(), websocketpp::frame::opcode::text, ec);
  }

  void status(Handle h, int level, const std::string& message) {
    send_text(h, {{"op", "status"}, {"level", level}, {"message", message}});
  }

  void reject(Handle h, const std::string& counter, const std::string& why) {
    counters.add(counter);
    std::string address;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (auto it = clients.find(h); it != clients.end()) address = it->second.address;
    }
    // The first few per kind in the log; the count says the rest.
    if (counters.get(counter) <= 5) core::log_warn("live client ", address, ": ", why);
    status(h, kError, why);
  }

  void on_open(Handle h) {
    nlohmann::json advertise = {{"op", "advertise"}, {"channels", nlohmann::json::array()}};
    std::string address;
    {
      websocketpp::lib::error_code ec;
      auto con = server.get_con_from_hdl(h, ec);
      if (!ec) address = con->get_remote_endpoint();
      std::lock_guard<std::mutex> lock(mutex);
      clients[h].address = address;
      for (const auto& [id, c] : channels) advertise["channels"].push_back(channel_json(id, c));
    }
    counters.add("connections");
    core::log_info("live client ", address, " connected");
    send_text(h, {{"op", "serverInfo"},
                  {"name", name},
                  {"capabilities", nlohmann::json::array()},
                  {"supportedEncodings", nlohmann::json::array()},
                  {"metadata", nlohmann::json::object()},
                  {"sessionId", std::to_string(std::chrono::system_clock::now().time_since_epoch().count())}});
    send_text(h, advertise);
  }

  void on_close(Handle h) {
    websocketpp::lib::error_code ec;
    if (auto con = server.get_con_from_hdl(h, ec); !ec && con->get_local_close_code() == websocketpp::close::status::message_too_big) {
      counters.add("rejected.oversized_message");
      core::log_warn("live: closed a connection that sent a message over ", kMaxClientMessage, " bytes");
    }
    std::string address;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (auto it = clients.find(h); it != clients.end()) {
        address = it->second.address;
        clients.erase(it);
      }
    }
    counters.add("disconnections");
    core::log_info("live client ", address, " disconnected");
  }

  void on_message(Handle h, Server::message_ptr m) {
    if (m->get_opcode() != websocketpp::frame::opcode::text)
      return reject(h, "rejected.binary_message", "binary client messages are not supported (no clientPublish)");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(m->get_payload());
    } catch (const std::exception& e) {
      return reject(h, "rejected.bad_json", std::string("not JSON: ") + e.what());
    }
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string())
      return reject(h, "rejected.no_op", "a client message is a JSON object with a string \"op\"");
    const std::string op = j["op"];
    try {
      if (op == "subscribe") return subscribe(h, j.at("subscriptions"));
      if (op == "unsubscribe") return unsubscribe(h, j.at("subscriptionIds"));
    } catch (const std::exception& e) {
      return reject(h, "rejected.bad_" + op, "'" + op + "': " + e.what());
    }
    reject(h, "rejected.unsupported_op", "operation '" + op + "' is not supported");
  }

  void subscribe(Handle h, const nlohmann::json& subs) {
    if (!subs.is_array()) throw std::invalid_argument("\"subscriptions\" is not an array");
    std::vector<std::string> refused;
    std::vector<std::pair<std::uint32_t, std::deque<std::pair<std::uint64_t, std::string>>>> backlog;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto it = clients.find(h);
      if (it == clients.end()) return;
      for (const auto& s : subs) {
        if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !s["id"].is_number_unsigned() ||
            !s["channelId"].is_number_unsigned()) {
          refused.push_back("a subscription is {\"id\": uint32, \"channelId\": uint32}: " + s.dump());
          continue;
        }
        const auto id = s["id"].get<std::uint32_t>(), channel = s["channelId"].get<std::uint32_t>();
        if (!channels.count(channel)) {
          refused.push_back("no channel " + std::to_string(channel));
        } else if (it->second.subscriptions.count(id)) {
          refused.push_back("subscription id " + std::to_string(id) + " is taken");
        } else {
          it->second.subscriptions[id] = channel;
          counters.add("subscriptions");
          if (auto l = latched.find(channel); l != latched.end() && !l->second.messages.empty())
            backlog.emplace_back(id, l->second.messages);
        }
      }
    }
    for (const auto& r : refused) reject(h, "rejected.bad_subscription", r);
    for (const auto& [id, messages] : backlog)
      for (const auto& [t, payload] : messages) send_frame(h, id, t, payload.data(), payload.size());
  }

  void send_frame(Handle h, std::uint32_t sub, std::uint64_t time_ns, const void* data, std::size_t size) {
    websocketpp::lib::error_code ec;
    auto con = server.get_con_from_hdl(h, ec);
    if (ec) return;
    if (con->get_buffered_amount() > kMaxBuffered) {
      counters.add("dropped.slow_client");
      return;
    }
    std::string frame;
    frame.reserve(13 + size);
    frame.push_back(1);  // messageData
    put_le(frame, sub, 4);
    put_le(frame, time_ns, 8);
    frame.append(static_cast<const char*>(data), size);
    con->send(frame, websocketpp::frame::opcode::binary);
    counters.add("messages_sent");
    counters.add("bytes_sent", frame.size());
  }

  void unsubscribe(Handle h, const nlohmann::json& ids) {
    if (!ids.is_array()) throw std::invalid_argument("\"subscriptionIds\" is not an array");
    std::lock_guard<std::mutex> lock(mutex);
    auto it = clients.find(h);
    if (it == clients.end()) return;
    for (const auto& id : ids)
      if (id.is_number_unsigned()) it->second.subscriptions.erase(id.get<std::uint32_t>());
  }
};

FoxgloveServer::FoxgloveServer(std::uint16_t port, std::string name) : impl_(std::make_unique<Impl>()) {
  auto& s = impl_->server;
  impl_->name = std::move(name);
  s.clear_access_channels(websocketpp::log::alevel::all);
  s.clear_error_channels(websocketpp::log::elevel::all);
  s.set_error_channels(websocketpp::log::elevel::fatal);
  s.init_asio();
  s.set_reuse_addr(true);
  s.set_max_message_size(kMaxClientMessage);
  Impl* impl = impl_.get();
  // The protocol is chosen by its subprotocol: a client that does not offer it is refused.
  s.set_validate_handler([impl](Handle h) {
    auto con = impl->server.get_con_from_hdl(h);
    for (const auto& p : con->get_requested_subprotocols())
      if (p == kSubprotocol) {
        con->select_subprotocol(kSubprotocol);
        return true;
      }
    impl->counters.add("rejected.no_subprotocol");
    core::log_warn("live: refused a connection from ", con->get_remote_endpoint(), " that does not offer ", kSubprotocol);
    return false;
  });
  s.set_open_handler([impl](Handle h) { impl->on_open(h); });
  s.set_close_handler([impl](Handle h) { impl->on_close(h); });
  s.set_fail_handler([impl](Handle h) {
    {
      std::lock_guard<std::mutex> lock(impl->mutex);
      if (impl->stopped) return;  // the acceptor closing
    }
    impl->counters.add("failed_connections");
    websocketpp::lib::error_code ec;
    if (auto con = impl->server.get_con_from_hdl(h, ec); !ec && impl->counters.get("failed_connections") <= 5)
      core::log_warn("live: a connection from ", con->get_remote_endpoint(), " failed: ", con->get_ec().message());
  });
  s.set_message_handler([impl](Handle h, Server::message_ptr m) { impl->on_message(h, m); });
  websocketpp::lib::error_code ec;
  s.listen(asio::ip::tcp::v4(), port, ec);
  if (ec) throw std::runtime_error("live: cannot listen on port " + std::to_string(port) + ": " + ec.message());
  s.start_accept(ec);
  if (ec) throw std::runtime_error("live: cannot accept on port " + std::to_string(port) + ": " + ec.message());
  impl_->port = s.get_local_endpoint(ec).port();
  impl_->thread = std::thread([impl] {
    try {
      impl->server.run();
    } catch (const std::exception& e) {
      core::log_error("live: the server stopped: ", e.what());
    }
  });
}

FoxgloveServer::~FoxgloveServer() { stop(); }

std::uint16_t FoxgloveServer::port() const { return impl_->port; }

std::uint32_t FoxgloveServer::add_channel(const LiveChannel& channel, std::size_t latch) {
  std::vector<Handle> to;
  std::uint32_t id = 0;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    id = impl_->next_channel++;
    impl_->channels[id] = channel;
    if (latch > 0) impl_->latched[id].depth = latch;
    for (const auto& [h, c] : impl_->clients) to.push_back(h);
  }
  const nlohmann::json a = {{"op", "advertise"}, {"channels", {Impl::channel_json(id, channel)}}};
  for (const auto& h : to) impl_->send_text(h, a);
  return id;
}

void FoxgloveServer::send(std::uint32_t channel, std::uint64_t time_ns, const void* data, std::size_t size) {
  std::vector<std::pair<Handle, std::uint32_t>> to;
  {
    // Kept and addressed in one step: a new subscription gets a message either from the latch
    // or from here, never both, never neither.
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->stopped) return;
    if (auto l = impl_->latched.find(channel); l != impl_->latched.end()) {
      l->second.messages.emplace_back(time_ns, std::string(static_cast<const char*>(data), size));
      while (l->second.messages.size() > l->second.depth) l->second.messages.pop_front();
    }
    for (const auto& [h, c] : impl_->clients)
      for (const auto& [sub, ch] : c.subscriptions)
        if (ch == channel) to.emplace_back(h, sub);
  }
  for (const auto& [h, sub] : to) impl_->send_frame(h, sub, time_ns, data, size);
}

bool FoxgloveServer::subscribed(std::uint32_t channel) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (const auto& [h, c] : impl_->clients)
    for (const auto& [sub, ch] : c.subscriptions)
      if (ch == channel) return true;
  return false;
}

std::size_t FoxgloveServer::clients() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->clients.size();
}

core::Counters& FoxgloveServer::counters() { return impl_->counters; }

void FoxgloveServer::stop() {
  std::vector<Handle> open;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->stopped) return;
    impl_->stopped = true;
    for (const auto& [h, c] : impl_->clients) open.push_back(h);
  }
  websocketpp::lib::error_code ec;
  for (const auto& h : open) impl_->server.close(h, websocketpp::close::status::going_away, "server stopping", ec);
  // The closes go out from the server's thread; then it stops. (Listening stops last: once the
  // acceptor is closed, websocketpp 0.8 retries its accept in a loop, a failure each time.)
  for (int i = 0; i < 50 && clients() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  impl_->server.stop_listening(ec);
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace vsearch::live
