#include "services/dds/dds.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include <fastdds/dds/core/status/SampleRejectedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <spdlog/spdlog.h>


namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

std::mutex& QosMutex() {
  static std::mutex mutex;
  return mutex;
}

std::string& QosInUse() {
  static std::string in_use;
  return in_use;
}

}  // namespace

std::string LoadQosProfilesFile(const std::string& default_file) {
  const std::lock_guard<std::mutex> lock(QosMutex());
  std::string& in_use = QosInUse();
  if (!in_use.empty()) return in_use;
  const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (env != nullptr && *env != '\0') {
    // Fast DDS loads it when the factory starts; make sure it exists.
    if (!std::filesystem::exists(env)) {
      throw std::runtime_error(std::string("FASTRTPS_DEFAULT_PROFILES_FILE='") + env + "' does not exist");
    }
    // Fast DDS reads it when the factory first loads its profiles, which
    // a profile lookup alone does not trigger: load them now, or the
    // participant profile would not apply.
    if (dds::DomainParticipantFactory::get_instance()->load_profiles() != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error(std::string("cannot load the QoS profiles file FASTRTPS_DEFAULT_PROFILES_FILE='") +
                               env + "'");
    }
    in_use = env;
    return in_use;
  }
  if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(default_file) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load the QoS profiles file '" + default_file + "'");
  }
  in_use = default_file;
  return in_use;
}

std::string QosProfilesInUse() {
  const std::lock_guard<std::mutex> lock(QosMutex());
  return QosInUse();
}

namespace {

// Fast DDS's log entries as one plain line each on stderr.
class PlainLogLine : public eprosima::fastdds::dds::LogConsumer {
 public:
  void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override {
    using Kind = eprosima::fastdds::dds::Log::Kind;
    const char* kind = entry.kind == Kind::Error ? "error" : entry.kind == Kind::Warning ? "warning" : "info";
    std::string message = entry.message;
    std::replace(message.begin(), message.end(), '\n', ' ');
    while (!message.empty() && message.back() == ' ') message.pop_back();
    std::fprintf(stderr, "Fast DDS %s [%s]: %s\n", kind, entry.context.category ? entry.context.category : "",
                 message.c_str());
  }
};

}  // namespace

void ShowFastDdsLog(bool shown) {
  using eprosima::fastdds::dds::Log;
  Log::ClearConsumers();
  if (shown) Log::RegisterConsumer(std::make_unique<PlainLogLine>());
}

// Discovery's word on every other participant of the domain: who is
// there, by name, and (secured) who failed to authenticate. Called on
// Fast DDS's threads.
class PeerListener : public dds::DomainParticipantListener {
 public:
  void on_participant_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const auto prefix = info.info.m_guid.guidPrefix;
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT || info.status == Status::CHANGED_QOS_PARTICIPANT) {
      names_[prefix] = info.info.m_participantName.to_string();
    } else {
      names_.erase(prefix);
      talking_.erase(prefix);
    }
  }
  // A participant whose writers discovery shows talks to this one: one
  // seen without (open against secured, say) does not.
  void on_publisher_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard<std::mutex> lock(mutex_);
    talking_.insert(info.info.guid().guidPrefix);
  }
#if HAVE_SECURITY
  void onParticipantAuthentication(dds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      std::lock_guard<std::mutex> lock(mutex_);
      unauthenticated_.insert(info.guid.guidPrefix);
    }
  }
#endif

  Peers Count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    int silent = 0;
    for (const auto& [prefix, name] : names_) silent += talking_.count(prefix) == 0 ? 1 : 0;
    return {static_cast<int>(names_.size()), silent, static_cast<int>(unauthenticated_.size())};
  }
  int Named(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(std::count_if(names_.begin(), names_.end(), [&](const auto& n) { return n.second == name; }));
  }
  std::string Name(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto found = names_.find(prefix);
    return found == names_.end() ? std::string() : found->second;
  }

 private:
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> names_;
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> unauthenticated_;
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> talking_;
};

DdsParticipant::DdsParticipant(int domain, const std::string& name, ParticipantOptions options)
    : domain_(domain), options_(std::move(options)), peer_listener_(std::make_unique<PeerListener>()) {
  if (domain < 0 || domain > 232) {
    throw std::invalid_argument("--domain " + std::to_string(domain) + ": a DDS domain id is 0 to 232");
  }
  const std::string qos_file = LoadQosProfilesFile(options_.qos_file);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (!options_.participant_profile.empty() &&
      factory->get_participant_qos_from_profile(options_.participant_profile, qos) != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("QoS profiles '{}' have no participant profile '{}': Fast DDS's defaults", qos_file,
                 options_.participant_profile);
  }
  qos.name(name);
  const Transport transport = TransportFromEnvironment();
  if (transport != Transport::kBuiltin) {
    namespace rtps = eprosima::fastdds::rtps;
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    if (transport == Transport::kUdp) {
      qos.transport().user_transports.push_back(std::make_shared<rtps::UDPv4TransportDescriptor>());
    } else {
      qos.transport().user_transports.push_back(std::make_shared<rtps::SharedMemTransportDescriptor>());
    }
  }
  if (std::getenv(kTransportVariable) != nullptr) {
    spdlog::info("DDS transport: {} ({})", ToString(transport), kTransportVariable);
  }
  const std::optional<SecurityFiles>& security = options_.security;
  if (security) ApplySecurity(*security, qos);
  // The listener takes no entity's status (each reader and writer has its
  // own Matches); discovery's callbacks reach it whatever the mask.
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain), qos, peer_listener_.get(),
                                             dds::StatusMask::none());
  if (participant_ == nullptr && security) {
    throw std::runtime_error("cannot create a secured DDS participant on domain " + std::to_string(domain) +
                             " with the " + security->identity + " role's files in '" + security->dir +
                             "': Fast DDS refused them (its log above says why: a certificate not signed by "
                             "ca.pem, or expired; permissions or governance not signed by ca.pem, for another "
                             "subject, expired, or not granting this domain)");
  }
  if (participant_ == nullptr) {
    throw std::runtime_error("cannot create a DDS participant on domain " + std::to_string(domain));
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  // The key filter, for this participant's filtered readers and for its
  // writers to evaluate other participants' filters on their side.
  const std::optional<KeyFilter>& filter = options_.key_filter;
  const bool registered =
      !filter || participant_->register_content_filter_factory(filter->filter_class, filter->factory) ==
                     ReturnCode_t::RETCODE_OK;
  if (publisher_ == nullptr || subscriber_ == nullptr || !registered) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw std::runtime_error(registered ? "cannot create a DDS publisher/subscriber"
                                        : std::string("cannot register the DDS content filter ") +
                                              filter->filter_class);
  }
}

Peers DdsParticipant::peers() const { return peer_listener_->Count(); }

std::string DdsParticipant::PeerName(const dds::InstanceHandle_t& handle) const {
  // The handle is the entity's GUID: the participant's prefix first.
  eprosima::fastrtps::rtps::GuidPrefix_t prefix;
  std::memcpy(prefix.value, handle.value, eprosima::fastrtps::rtps::GuidPrefix_t::size);
  return peer_listener_->Name(prefix);
}

int DdsParticipant::PeersNamed(const std::string& name) const { return peer_listener_->Named(name); }

bool DdsParticipant::IsOwn(const dds::InstanceHandle_t& handle) const {
  return SameParticipant(handle, participant_->get_instance_handle());
}

DdsParticipant::~DdsParticipant() {
  // The readers use the filtered topics, which use the topics.
  subscriber_->delete_contained_entities();
  for (const auto& [name, topic] : key_topics_) participant_->delete_contentfilteredtopic(topic);
  participant_->delete_contained_entities();
  if (dds::DomainParticipantFactory::get_instance()->delete_participant(participant_) != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("the DDS participant of domain {} could not be deleted: an entity of it is left", domain_);
  }
}

dds::ContentFilteredTopic* DdsParticipant::CreateKeyTopic(dds::Topic* topic, const std::string& key) {
  const std::optional<KeyFilter>& filter = options_.key_filter;
  if (!filter) {
    throw std::runtime_error("cannot read only some samples of '" + topic->get_name() +
                             "': the participant has no key filter");
  }
  filter->check_key(key);
  const std::string name = topic->get_name() + " [" + filter->expression + ", %0 = '" + key + "']";
  auto it = key_topics_.find(name);
  if (it != key_topics_.end()) return it->second;
  dds::ContentFilteredTopic* filtered = participant_->create_contentfilteredtopic(
      name, topic, filter->expression, {"'" + key + "'"}, filter->filter_class);
  if (filtered == nullptr) {
    throw std::runtime_error("cannot create the DDS content-filtered topic '" + name + "' (filter class " +
                             filter->filter_class + ")");
  }
  key_topics_.emplace(name, filtered);
  return filtered;
}

void Matches::on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& status) {
  Update(status.last_subscription_handle, status.current_count_change);
}

void Matches::on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& status) {
  Update(status.last_publication_handle, status.current_count_change);
}

void Matches::Update(const dds::InstanceHandle_t& remote, int change) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = std::find(matched_.begin(), matched_.end(), remote);
  if (change > 0 && it == matched_.end()) matched_.push_back(remote);
  if (change < 0 && it != matched_.end()) matched_.erase(it);
}

bool SameParticipant(const dds::InstanceHandle_t& a, const dds::InstanceHandle_t& b) {
  // An endpoint's handle is its GUID: the participant's 12-byte prefix,
  // then the 4-byte entity id.
  constexpr int kPrefixBytes = 12;
  for (int i = 0; i < kPrefixBytes; ++i) {
    if (a.value[i] != b.value[i]) return false;
  }
  return true;
}

bool Matches::WithParticipantOf(const dds::InstanceHandle_t& remote) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::any_of(matched_.begin(), matched_.end(),
                     [&](const dds::InstanceHandle_t& h) { return SameParticipant(h, remote); });
}

Matches* DdsParticipant::NewMatches() {
  matches_.push_back(std::make_unique<Matches>());
  return matches_.back().get();
}

dds::DataWriter* DdsParticipant::CreateWriter(dds::Topic* topic, const std::string& profile, Matches* matches) {
  dds::DataWriterQos qos = publisher_->get_default_datawriter_qos();
  const bool found = publisher_->get_datawriter_qos_from_profile(profile, qos) == ReturnCode_t::RETCODE_OK;
  if (!found) {
    spdlog::warn("QoS profile '{}' not found in '{}': using Fast DDS defaults for {}", profile,
                 QosProfilesInUse(), topic->get_name());
    qos = publisher_->get_default_datawriter_qos();
  }
  // Not in the XML (Fast DDS 2.9 has no form of it): filter on this side for
  // as many readers as the key filter says, not Fast DDS's 32.
  if (options_.key_filter) {
    qos.writer_resource_limits().reader_filters_allocation.maximum =
        static_cast<std::size_t>(options_.key_filter->readers_per_writer);
  }
  // The listener is given at creation: a match may come before set_listener.
  dds::DataWriter* writer =
      publisher_->create_datawriter(topic, qos, matches, dds::StatusMask::publication_matched());
  if (writer == nullptr) Refused("a DDS writer", topic->get_name(), "publish");
  return writer;
}

dds::DataReader* DdsParticipant::CreateReader(dds::TopicDescription* topic, const std::string& profile,
                                          Matches* matches) {
  const dds::StatusMask mask = dds::StatusMask::subscription_matched();
  dds::DataReaderQos qos = subscriber_->get_default_datareader_qos();
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("QoS profile '{}' not found in '{}': using Fast DDS defaults for {}", profile,
                 QosProfilesInUse(), topic->get_name());
    qos = subscriber_->get_default_datareader_qos();
  }
  dds::DataReader* reader = subscriber_->create_datareader(topic, qos, matches, mask);
  if (reader == nullptr) {
    const std::string name = topic->get_name();
    // A filtered topic's name is "TOPIC [filter]"; its permissions are TOPIC's.
    Refused("a DDS reader", name.substr(0, name.find(' ')), "subscribe to");
  }
  return reader;
}

void DdsParticipant::Refused(const std::string& what, const std::string& topic, const std::string& action) const {
  const std::string text = "cannot create " + what + " for " + topic;
  const std::optional<SecurityFiles>& security = options_.security;
  if (!security) throw std::runtime_error(text);
  const bool allowed = action == "publish"        ? security->MayPublish(topic)
                       : action == "subscribe to" ? security->MaySubscribe(topic)
                                                  : security->MayPublish(topic) || security->MaySubscribe(topic);
  if (allowed) {
    throw std::runtime_error(text + ": refused by DDS Security, though the " + security->identity +
                             " role may " + action + " it: the files in '" + security->dir +
                             "' may not be for domain " + std::to_string(domain_) +
                             " (scripts/make-pki.sh --domains), or have expired; Fast DDS's log above says which");
  }
  throw AccessDenied(text + ": refused by DDS Security, the " + security->identity + " role may not " +
                     action + " it (its permissions, " + security->permissions + ", say: it " +
                     security->Grants() + ")");
}

namespace {

const char* ReturnCodeName(const ReturnCode_t& code) {
  switch (code()) {
    case ReturnCode_t::RETCODE_OK: return "RETCODE_OK";
    case ReturnCode_t::RETCODE_ERROR: return "RETCODE_ERROR";
    case ReturnCode_t::RETCODE_BAD_PARAMETER: return "RETCODE_BAD_PARAMETER";
    case ReturnCode_t::RETCODE_PRECONDITION_NOT_MET: return "RETCODE_PRECONDITION_NOT_MET";
    case ReturnCode_t::RETCODE_OUT_OF_RESOURCES: return "RETCODE_OUT_OF_RESOURCES";
    case ReturnCode_t::RETCODE_NOT_ENABLED: return "RETCODE_NOT_ENABLED";
    case ReturnCode_t::RETCODE_TIMEOUT: return "RETCODE_TIMEOUT";
    default: return "an error";
  }
}

}  // namespace

std::string WriteFailure(dds::DataWriter& writer, void* sample, const std::string& profile, const ReturnCode_t& code) {
  std::string text = "DDS write on '" + writer.get_topic()->get_name() + "' failed (" + ReturnCodeName(code) + ")";
  // A sample of a new instance (key) that the writer cannot register: its
  // max_instances is reached. Registering an instance it already holds
  // returns that instance's handle.
  const dds::ResourceLimitsQosPolicy& limits = writer.get_qos().resource_limits();
  if (writer.register_instance(sample) == dds::HANDLE_NIL) {
    text += ": the writer cannot take another instance (key); it holds the most its QoS profile '" + profile +
            "' allows, max_instances " + std::to_string(limits.max_instances) +
            " (" + QosProfilesInUse() + ")";
  } else {
    text += "; the writer's limits (QoS profile '" + profile + "'): max_instances " +
            std::to_string(limits.max_instances) + ", max_samples " + std::to_string(limits.max_samples) +
            ", max_samples_per_instance " + std::to_string(limits.max_samples_per_instance);
  }
  return text;
}

std::string RejectedSamples(dds::DataReader& reader, const std::string& profile) {
  dds::SampleRejectedStatus status;
  if (reader.get_sample_rejected_status(status) != ReturnCode_t::RETCODE_OK || status.total_count_change == 0) {
    return "";
  }
  const dds::ResourceLimitsQosPolicy& limits = reader.get_qos().resource_limits();
  std::string limit;
  switch (status.last_reason) {
    case dds::REJECTED_BY_INSTANCES_LIMIT:
      limit = "max_instances " + std::to_string(limits.max_instances) + " (instances, keys, it holds at once)";
      break;
    case dds::REJECTED_BY_SAMPLES_LIMIT:
      limit = "max_samples " + std::to_string(limits.max_samples);
      break;
    case dds::REJECTED_BY_SAMPLES_PER_INSTANCE_LIMIT:
      limit = "max_samples_per_instance " + std::to_string(limits.max_samples_per_instance);
      break;
    default:
      limit = "a resource limit";
      break;
  }
  return std::to_string(status.total_count_change) + " sample(s) on '" + reader.get_topicdescription()->get_name() +
         "' rejected (" + std::to_string(status.total_count) + " in all): the reader reached its " + limit +
         " of QoS profile '" + profile + "' (" + QosProfilesInUse() + ")";
}

eprosima::fastrtps::Duration_t ToDuration(std::chrono::milliseconds ms) {
  const auto count = ms.count();
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(count / 1000),
                                        static_cast<uint32_t>((count % 1000) * 1000000));
}

}  // namespace armtwin::services
