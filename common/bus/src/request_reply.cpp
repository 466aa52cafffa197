// Requester / Replier (see request_reply.hpp).
#include "vsearch/bus/request_reply.hpp"

#include "vsearch/core/log.hpp"

namespace vsearch::bus {

// Correlation ids start at the time of the Requester's making (µs since the epoch), so that a
// requester that restarts under the same name never reuses an id: a Replier answers a repeated
// (requester, id) from its cache, and would give a restarted requester its predecessor's answer.
Requester::Requester(Participant& p, std::string requester_id)
    : id_(std::move(requester_id)),
      next_id_(static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
              .count())) {
  out_ = p.writer<msg::ServiceRequestPubSubType>(kServiceRequest);
  in_ = p.reader<msg::ServiceReplyPubSubType>(kServiceReply,
                                              [this](const msg::ServiceReply& r) { on_reply(r); });
}

std::optional<Reply> Requester::call(const std::string& service, const std::string& operation,
                                     const std::string& body_json, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  // A volatile reader that has not matched yet would miss the request: wait for both paths.
  if (!out_->wait_for_matched(1, timeout) || !in_->wait_for_matched(1, timeout)) return std::nullopt;
  std::uint64_t id;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_id_++;
    pending_[id] = std::nullopt;
  }
  msg::ServiceRequest req;
  req.correlation_id(id);
  req.requester(id_);
  req.service(service);
  req.operation(operation);
  req.body_json(body_json);
  req.header().seq(id);
  std::unique_lock<std::mutex> lock(mutex_);
  auto resend = std::chrono::milliseconds(50);
  while (!pending_[id].has_value() && std::chrono::steady_clock::now() < deadline) {
    lock.unlock();
    out_->write(req);
    lock.lock();
    cv_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + resend),
                   [&] { return pending_[id].has_value(); });
    resend = std::min(resend * 2, std::chrono::milliseconds(1000));
  }
  std::optional<Reply> r = std::move(pending_[id]);
  pending_.erase(id);
  return r;
}

void Requester::on_reply(const msg::ServiceReply& r) {
  if (r.requester() != id_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = pending_.find(r.correlation_id());
  if (it == pending_.end() || it->second.has_value()) return;  // late or duplicate
  it->second = Reply{r.error_code(), r.message(), r.body_json()};
  cv_.notify_all();
}

Replier::Replier(Participant& p, std::string service, Handler handler)
    : service_(std::move(service)), handler_(std::move(handler)) {
  out_ = p.writer<msg::ServiceReplyPubSubType>(kServiceReply);
  in_ = p.reader<msg::ServiceRequestPubSubType>(
      kServiceRequest, [this](const msg::ServiceRequest& r) { on_request(r); });
}

void Replier::on_request(const msg::ServiceRequest& r) {
  if (r.service() != service_) return;
  const auto key = std::make_pair(r.requester(), r.correlation_id());
  msg::ServiceReply out;
  bool repeated = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = answered_.find(key); it != answered_.end()) {
      out = it->second;
      repeated = true;
    }
  }
  if (!repeated) {
    Reply reply;
    try {
      reply = handler_(r.operation(), r.body_json());
    } catch (const std::exception& e) {
      reply = Reply{-1, e.what(), ""};
    }
    out.correlation_id(r.correlation_id());
    out.requester(r.requester());
    out.service(service_);
    out.error_code(reply.error_code);
    out.message(reply.message);
    out.body_json(reply.body_json);
    out.header().seq(r.correlation_id());
    std::lock_guard<std::mutex> lock(mutex_);
    answered_[key] = out;
    answered_order_.push_back(key);
    if (answered_order_.size() > kCacheSize) {
      answered_.erase(answered_order_.front());
      answered_order_.pop_front();
    }
  }
  out_->write(out);
}

}  // namespace vsearch::bus
