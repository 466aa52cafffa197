// The Foxglove WebSocket server against a websocketpp client on loopback: the protocol's first
// messages (serverInfo, advertise), a subscription's binary frames (opcode, subscription id,
// time, payload), the latched messages a late subscription gets first, error statuses for bad
// client messages, and a connection without the subprotocol refused. (Foxglove's own client is
// tests/integration/live_test.sh's.)
#define ASIO_STANDALONE
#include "vsearch/live/foxglove_server.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace vsearch::live {
namespace {

using Client = websocketpp::client<websocketpp::config::asio_client>;
using namespace std::chrono_literals;

struct Frame {
  std::uint32_t subscription = 0;
  std::uint64_t time = 0;
  std::string payload;
};

// A client on its own thread that keeps what it receives.
class TestClient {
 public:
  TestClient(std::uint16_t port, bool with_subprotocol) {
    c_.clear_access_channels(websocketpp::log::alevel::all);
    c_.clear_error_channels(websocketpp::log::elevel::all);
    c_.init_asio();
    c_.set_open_handler([this](websocketpp::connection_hdl) { set([&] { open_ = true; }); });
    c_.set_fail_handler([this](websocketpp::connection_hdl) { set([&] { failed_ = true; }); });
    c_.set_close_handler([this](websocketpp::connection_hdl) { set([&] { closed_ = true; }); });
    c_.set_message_handler([this](websocketpp::connection_hdl, Client::message_ptr m) {
      const std::string& p = m->get_payload();
      set([&] {
        if (m->get_opcode() == websocketpp::frame::opcode::text) {
          texts_.push_back(nlohmann::json::parse(p));
        } else if (p.size() >= 13 && p[0] == 1) {
          Frame f;
          for (int i = 0; i < 4; ++i) f.subscription |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(p[1 + i])) << (8 * i);
          for (int i = 0; i < 8; ++i) f.time |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(p[5 + i])) << (8 * i);
          f.payload = p.substr(13);
          frames_.push_back(f);
        }
      });
    });
    websocketpp::lib::error_code ec;
    auto con = c_.get_connection("ws://127.0.0.1:" + std::to_string(port), ec);
    EXPECT_FALSE(ec) << ec.message();
    if (with_subprotocol) con->add_subprotocol("foxglove.websocket.v1");
    hdl_ = con->get_handle();
    c_.connect(con);
    thread_ = std::thread([this] { c_.run(); });
  }
  ~TestClient() {
    websocketpp::lib::error_code ec;
    if (open_ && !closed_) c_.close(hdl_, websocketpp::close::status::normal, "", ec);
    c_.stop();
    thread_.join();
  }
  void send(const std::string& text) {
    websocketpp::lib::error_code ec;
    c_.send(hdl_, text, websocketpp::frame::opcode::text, ec);
  }
  template <typename Pred>
  bool wait(Pred pred, std::chrono::milliseconds timeout = 5s) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, timeout, [&] { return pred(); });
  }
  // Under the lock (from wait's predicates) or after wait.
  bool open_ = false, failed_ = false, closed_ = false;
  std::vector<nlohmann::json> texts_;
  std::vector<Frame> frames_;

 private:
  template <typename F>
  void set(F f) {
    std::lock_guard<std::mutex> lock(m_);
    f();
    cv_.notify_all();
  }
  Client c_;
  websocketpp::connection_hdl hdl_;
  std::thread thread_;
  std::mutex m_;
  std::condition_variable cv_;
};

TEST(FoxgloveServer, AdvertisesLatchesSubscribesAndRefuses) {
  FoxgloveServer server(0, "test");
  ASSERT_GT(server.port(), 0);
  const auto state = server.add_channel({"map/grid2d", "cdr", "vsearch::msg::Grid2D", "struct Grid2D {};", "omgidl"}, 2);
  const auto stream = server.add_channel({"/vsearch/progress", "json", "vsearch.Progress", "{}", "jsonschema"});
  // Before anyone listens: the state channel keeps its last 2, the stream nothing.
  for (int k = 1; k <= 3; ++k) server.send(state, 100 + k, "state " + std::to_string(k));
  server.send(stream, 50, "lost");

  TestClient client(server.port(), true);
  ASSERT_TRUE(client.wait([&] { return client.texts_.size() >= 2; })) << "no serverInfo and advertise";
  EXPECT_EQ(client.texts_[0].value("op", ""), "serverInfo");
  EXPECT_EQ(client.texts_[0].value("name", ""), "test");
  ASSERT_EQ(client.texts_[1].value("op", ""), "advertise");
  const auto& channels = client.texts_[1]["channels"];
  ASSERT_EQ(channels.size(), 2u);
  EXPECT_EQ(channels[0]["id"], state);
  EXPECT_EQ(channels[0]["topic"], "map/grid2d");
  EXPECT_EQ(channels[0]["schemaEncoding"], "omgidl");
  EXPECT_EQ(channels[1]["encoding"], "json");
  EXPECT_FALSE(server.subscribed(state));

  client.send(nlohmann::json{{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", state}}, {{"id", 8}, {"channelId", stream}}}}}.dump());
  ASSERT_TRUE(client.wait([&] { return client.frames_.size() >= 2; })) << "the latched messages did not come";
  EXPECT_EQ(client.frames_[0].subscription, 7u);
  EXPECT_EQ(client.frames_[0].time, 102u);
  EXPECT_EQ(client.frames_[0].payload, "state 2");
  EXPECT_EQ(client.frames_[1].payload, "state 3");
  EXPECT_TRUE(server.subscribed(state) && server.subscribed(stream));
  EXPECT_EQ(server.clients(), 1u);
  server.send(stream, 60, "{\"view\": 1}");
  ASSERT_TRUE(client.wait([&] { return client.frames_.size() >= 3; }));
  EXPECT_EQ(client.frames_[2].subscription, 8u);
  EXPECT_EQ(client.frames_[2].time, 60u);
  EXPECT_EQ(client.frames_[2].payload, "{\"view\": 1}");

  // Bad messages: each an error status, counted; the subscription goes on.
  const std::size_t texts = client.texts_.size();
  for (const char* bad : {"{not json", "{\"op\": \"fly\"}", "{\"op\": \"subscribe\", \"subscriptions\": [{\"id\": 9, \"channelId\": 999}]}",
                          "{\"op\": \"subscribe\", \"subscriptions\": [{\"id\": 7, \"channelId\": 1}]}"})
    client.send(bad);
  ASSERT_TRUE(client.wait([&] { return client.texts_.size() >= texts + 4; }));
  for (std::size_t i = texts; i < texts + 4; ++i) {
    EXPECT_EQ(client.texts_[i].value("op", ""), "status");
    EXPECT_EQ(client.texts_[i].value("level", -1), 2);
  }
  EXPECT_EQ(server.counters().get("rejected.bad_json"), 1u);
  EXPECT_EQ(server.counters().get("rejected.unsupported_op"), 1u);
  EXPECT_EQ(server.counters().get("rejected.bad_subscription"), 2u);  // no channel 999; id 7 taken
  server.send(stream, 61, "{\"view\": 2}");
  ASSERT_TRUE(client.wait([&] { return client.frames_.size() >= 4; }));
  EXPECT_EQ(client.frames_[3].payload, "{\"view\": 2}");

  // Unsubscribed: nothing more on that channel.
  client.send(nlohmann::json{{"op", "unsubscribe"}, {"subscriptionIds", {8}}}.dump());
  for (int i = 0; i < 100 && server.subscribed(stream); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(server.subscribed(stream));
  EXPECT_TRUE(server.subscribed(state));
}

TEST(FoxgloveServer, RefusesAConnectionWithoutTheSubprotocol) {
  FoxgloveServer server(0, "test");
  TestClient client(server.port(), false);
  EXPECT_TRUE(client.wait([&] { return client.failed_ || client.closed_; })) << "the connection was not refused";
  EXPECT_FALSE(client.open_);
  EXPECT_EQ(server.counters().get("rejected.no_subprotocol"), 1u);
  EXPECT_EQ(server.clients(), 0u);
}

}  // namespace
}  // namespace vsearch::live
