// Participant construction from XML profiles, topic registry, helpers (see participant.hpp).
#include "vsearch/bus/participant.hpp"

#include "vsearch/core/log.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#ifndef VSEARCH_DEPLOY_DIR
#error "VSEARCH_DEPLOY_DIR must be defined by the build"
#endif

namespace vsearch::bus {

void validate_domain(int domain_id) {
  if (domain_id < 0 || domain_id > 232)
    throw BusError("DDS domain id " + std::to_string(domain_id) + " out of range 0..232");
}

BusOptions BusOptions::from(int domain, const std::string& name) {
  BusOptions o;
  o.name = name;
  if (domain >= 0) {
    o.domain_id = domain;
  } else if (const char* env = std::getenv("VSEARCH_DOMAIN_ID"); env && *env) {
    char* end = nullptr;
    const long d = std::strtol(env, &end, 10);
    if (*end != '\0') throw BusError(std::string("VSEARCH_DOMAIN_ID='") + env + "' is not a number");
    o.domain_id = static_cast<int>(d);
  }
  validate_domain(o.domain_id);
  if (const char* env = std::getenv("VSEARCH_QOS_PROFILES"); env && *env) {
    o.profiles_file = env;
  } else {
    o.profiles_file = std::string(VSEARCH_DEPLOY_DIR) + "/qos/vsearch_profiles.xml";
  }
  if (const char* env = std::getenv("VSEARCH_PARTICIPANT_PROFILE"); env && *env) o.participant_profile = env;
  if (const char* env = std::getenv("VSEARCH_SECURITY_DIR"); env && *env) o.security_dir = env;
  if (const char* env = std::getenv("VSEARCH_SECURITY_IDENTITY"); env && *env) o.identity = env;
  if (const char* env = std::getenv("VSEARCH_DROP_PERCENT"); env && *env) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (*end != '\0' || v < 0 || v > 90)
      throw BusError(std::string("VSEARCH_DROP_PERCENT='") + env + "' must be a whole number in 0..90");
    o.drop_percent = static_cast<int>(v);
  }
  return o;
}

namespace {
// Profiles are process-wide in Fast DDS: load each file once. profiles_file may list several
// files separated by ':' (loaded in order: a later file adds profiles, e.g. a discovery client's).
void load_profiles_once(const std::string& files) {
  static std::mutex m;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(m);
  std::size_t start = 0;
  while (start <= files.size()) {
    const std::size_t end = std::min(files.find(':', start), files.size());
    const std::string file = files.substr(start, end - start);
    start = end + 1;
    if (file.empty() || loaded.count(file)) continue;
    if (!std::filesystem::exists(file)) throw BusError("QoS profiles file '" + file + "' not found");
    if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK)
      throw BusError("cannot load QoS profiles from '" + file + "'");
    loaded.insert(file);
  }
}
// The DDS Security 1.1 builtin plugins with the deployment's files (make_pki.sh's layout).
void add_security(fdds::DomainParticipantQos& qos, const BusOptions& o) {
  namespace fs = std::filesystem;
  std::string identity = o.identity;
  if (identity.empty()) identity = o.name.substr(0, o.name.find('-'));
  if (identity.empty()) identity = "vsearch";
  const fs::path dir = fs::absolute(o.security_dir);
  const fs::path files[] = {dir / "ca.cert.pem", dir / (identity + ".cert.pem"), dir / (identity + ".key.pem"),
                            dir / "governance.p7s", dir / "permissions" / (identity + ".p7s")};
  for (const auto& f : files)
    if (!fs::exists(f))
      throw BusError("DDS security: '" + f.string() + "' not found (identity '" + identity +
                     "'; make it with tools/security/make_pki.sh " + dir.string() + " " + identity + ")");
  auto& props = qos.properties().properties();
  auto set = [&](const std::string& k, const std::string& v) { props.emplace_back(k, v); };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + files[0].string());
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + files[1].string());
  set("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + files[2].string());
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + files[0].string());
  set("dds.sec.access.builtin.Access-Permissions.governance", "file://" + files[3].string());
  set("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + files[4].string());
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

Participant::Participant(const BusOptions& options) : options_(options) {
  validate_domain(options_.domain_id);
  load_profiles_once(options_.profiles_file);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options_.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK)
    throw BusError("no participant profile '" + options_.participant_profile + "' in '" +
                   options_.profiles_file + "'");
  qos.name(options_.name.empty() ? "vsearch" : options_.name);
  if (!options_.security_dir.empty()) add_security(qos, options_);
  if (options_.drop_percent > 0) {
    // A lossy network: Fast DDS's test transport (UDPv4) alone, dropping that share of the DATA
    // and DATA_FRAG messages; reliable topics must recover what it drops.
    auto lossy = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
    lossy->dropDataMessagesPercentage = static_cast<std::uint8_t>(options_.drop_percent);
    lossy->dropDataFragMessagesPercentage = static_cast<std::uint8_t>(options_.drop_percent);
    lossy->sendBufferSize = lossy->receiveBufferSize = 4 * 1024 * 1024;  // as the profile's UDP transport
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    qos.transport().user_transports.push_back(lossy);
  }
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options_.domain_id), qos, options_.listener,
                                             options_.listener ? fdds::StatusMask::none() : fdds::StatusMask::all());
  if (!participant_)
    throw BusError("cannot create a DDS participant on domain " + std::to_string(options_.domain_id) +
                   (options_.security_dir.empty() ? std::string()
                                                  : " (DDS security from '" + options_.security_dir +
                                                        "': a certificate, key or signed document did not verify)"));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw BusError("cannot create a publisher/subscriber");
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TopicDataType* type_if_new) {
  std::unique_ptr<fdds::TopicDataType> owned(type_if_new);
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) {
    if (it->second->get_type_name() != owned->getName())
      throw BusError("topic '" + name + "' already has type '" + it->second->get_type_name() + "'");
    return it->second;
  }
  const std::string type_name = owned->getName();
  if (!participant_->find_type(type_name).empty()) {
    owned.reset();
  } else {
    fdds::TypeSupport ts(owned.release());
    if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw BusError("cannot register type '" + type_name + "'");
  }
  fdds::Topic* t = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw BusError("cannot create topic '" + name + "'");
  topics_[name] = t;
  return t;
}

namespace detail {
bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}
void log_callback_error(const std::string& topic, const char* what) {
  core::log_error("on topic '", topic, "': ", what);
}
void log_malformed(const std::string& type, const char* what, std::uint64_t nth) {
  if (nth <= 5 || nth % 1000 == 0)
    core::log_warn("a malformed ", type, " sample was refused (", what, "); ", nth, " so far");
}
}  // namespace detail

}  // namespace vsearch::bus
