#pragma once

/// @file
/// The generic layer between the services and Fast DDS 2.9: the QoS
/// profiles file, a participant that owns every entity it creates (RAII),
/// typed writers and readers of a topic's traits (a struct with Type,
/// PubSubType, kName, kWriterProfile and kReaderProfile), readers of one
/// key's samples through a content filter the participant registers, and
/// DDS Security from a set of files. It knows nothing of armtwin's topics:
/// those, the twin-id filter and the roles are the protocol's
/// (services/protocol/). Beside it: the transports (transport.h) and the
/// security files (dds_security.h).

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/common/InstanceHandle.hpp>
#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "services/dds/dds_security.h"
#include "services/dds/transport.h"

namespace armtwin::services {

/// Makes sure the process's QoS profiles are loaded, once, and returns the
/// file in use: FASTRTPS_DEFAULT_PROFILES_FILE if set (Fast DDS loads it
/// itself), else `default_file`. Later calls return the file the first
/// loaded. Throws std::runtime_error if none can be loaded.
std::string LoadQosProfilesFile(const std::string& default_file);

/// The file the first LoadQosProfilesFile loaded; empty before.
std::string QosProfilesInUse();

/// A content filter on a sample's leading key, for readers of one key's
/// samples (DdsParticipant::GetKeyTopic). Every participant given one
/// registers its class, so that its writers evaluate the filter on their
/// side for remote readers of that class.
struct KeyFilter {
  const char* filter_class;
  /// With one parameter, %0: the key in single quotes.
  const char* expression;
  /// Shared and never destroyed (Fast DDS may release a writer's filters as
  /// late as the participant's deletion).
  eprosima::fastdds::dds::IContentFilterFactory* factory;
  /// Filtered readers a writer filters for on its own side.
  int readers_per_writer;
  /// Throws std::invalid_argument for a string that is no key.
  void (*check_key)(const std::string& key);
};

/// How a participant is made, beyond its domain and name.
struct ParticipantOptions {
  /// The QoS profiles file to load unless FASTRTPS_DEFAULT_PROFILES_FILE
  /// names one (LoadQosProfilesFile).
  std::string qos_file;
  /// Its participant profile in the file; Fast DDS's defaults, with a
  /// warning, when the file lacks it.
  std::string participant_profile;
  std::optional<KeyFilter> key_filter;
  /// Secured with these files when given.
  std::optional<SecurityFiles> security;
};

/// Whether two endpoints (their handles: a sample's publication_handle, a
/// match's) belong to one participant: they share the GUID prefix.
bool SameParticipant(const eprosima::fastdds::dds::InstanceHandle_t& a,
                     const eprosima::fastdds::dds::InstanceHandle_t& b);

/// The remote endpoints one writer or reader is matched with, kept from its
/// matched-status callbacks (Fast DDS 2.9 cannot list them: its
/// get_matched_subscriptions is unsupported). A count of matches is not
/// enough in a domain of many twins: a client's writer matched with some
/// twin's reader says nothing of the twin it drives, and a sample written
/// before that twin's reader matches is lost to it (the commands and resets
/// are volatile). With this a client waits for the endpoints of the one
/// participant it has heard from.
class Matches : public eprosima::fastdds::dds::DataWriterListener,
                public eprosima::fastdds::dds::DataReaderListener {
 public:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter* writer,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader* reader,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override;
  /// Whether an endpoint of the participant that `remote` (the handle of
  /// any of its endpoints, as a sample's publication_handle) belongs to
  /// is matched: the two share the GUID prefix.
  bool WithParticipantOf(const eprosima::fastdds::dds::InstanceHandle_t& remote) const;

 private:
  void Update(const eprosima::fastdds::dds::InstanceHandle_t& remote, int change);
  mutable std::mutex mutex_;
  std::vector<eprosima::fastdds::dds::InstanceHandle_t> matched_;
};

/// An entity DDS Security refused: the participant's identity may not
/// publish or subscribe to the topic. The message names the identity, the
/// topic and what it may do.
class AccessDenied : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a participant has heard of the other participants of its domain.
struct Peers {
  /// Discovered and not since removed or dropped.
  int seen = 0;
  /// Of those, how many showed no writer to this one: they and it do not
  /// talk (one secured, the other not, or secured by another CA).
  int silent = 0;
  /// Secured: participants whose authentication failed (an open one, or
  /// one of another CA), as Fast DDS reported them.
  int unauthenticated = 0;
};

class PeerListener;

/// Fast DDS's own log lines (its SECURITY errors before a refusal, say):
/// on stderr, one plain line each, when `shown`; dropped otherwise, for a
/// tool whose own message says what went wrong (twinctl without
/// --verbose). Without a call, Fast DDS prints them as it does.
void ShowFastDdsLog(bool shown);

/// A DDS domain participant that owns its publisher, subscriber, topics,
/// writers and readers; all are deleted with it.
class DdsParticipant {
 public:
  /// Joins `domain` (0–232) as `name`, on the transports
  /// TransportFromEnvironment() names, as `options` say. Throws
  /// std::runtime_error when the participant cannot be created,
  /// std::invalid_argument for a bad domain or ARMTWIN_TRANSPORT value.
  DdsParticipant(int domain, const std::string& name, ParticipantOptions options);
  virtual ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  /// The topic `name` of type `PubSubType`, created on first use.
  template <typename PubSubType>
  eprosima::fastdds::dds::Topic* GetTopic(const std::string& name);
  /// The topic `name` restricted to the samples of key `key`: a
  /// content-filtered topic of the options' KeyFilter, created on first use
  /// and shared by the readers of that key. Throws std::runtime_error when
  /// Fast DDS refuses it or the participant has no key filter, and what
  /// the filter's check_key throws for a string that is no key.
  template <typename PubSubType>
  eprosima::fastdds::dds::ContentFilteredTopic* GetKeyTopic(const std::string& name, const std::string& key);

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  int domain() const { return domain_; }

  /// The participants heard of so far. A participant that meets only
  /// ones it cannot talk to (open against secured, secured against open)
  /// sees them here, and nothing on its topics.
  Peers peers() const;
  /// The name the participant of an entity (its instance handle, e.g. a
  /// sample's publication_handle) gave itself, as discovery announced
  /// it; "" when not heard of.
  std::string PeerName(const eprosima::fastdds::dds::InstanceHandle_t& handle) const;
  /// How many of the participants heard of announced `name`.
  int PeersNamed(const std::string& name) const;
  /// Whether an entity (its instance handle) is one of this participant's.
  bool IsOwn(const eprosima::fastdds::dds::InstanceHandle_t& handle) const;

  /// A Matches for one writer or reader, owned by the participant so that
  /// it outlives the entity it listens to.
  Matches* NewMatches();

  /// A data writer from the XML profile `profile` (Fast DDS defaults, with a
  /// warning, when the profiles file lacks it). Owned by the participant.
  /// `matches` (from NewMatches) is kept up to date from the writer's first
  /// match.
  eprosima::fastdds::dds::DataWriter* CreateWriter(eprosima::fastdds::dds::Topic* topic,
                                                   const std::string& profile, Matches* matches);
  /// Same for a data reader, of a topic or a content-filtered topic.
  eprosima::fastdds::dds::DataReader* CreateReader(eprosima::fastdds::dds::TopicDescription* topic,
                                                   const std::string& profile, Matches* matches);

 private:
  eprosima::fastdds::dds::ContentFilteredTopic* CreateKeyTopic(eprosima::fastdds::dds::Topic* topic,
                                                              const std::string& key);

  // Throws why the entity `what` ("a DDS writer", "a DDS reader", "the DDS
  // topic") of `topic` could not be created: AccessDenied, saying what the
  // identity may do, when its permissions do not allow `action` on it, else
  // std::runtime_error.
  [[noreturn]] void Refused(const std::string& what, const std::string& topic, const std::string& action) const;

  int domain_;
  ParticipantOptions options_;
  // Outlives the participant it listens to (deleted in the destructor).
  std::unique_ptr<PeerListener> peer_listener_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  // By their own name: the topic's and the key.
  std::map<std::string, eprosima::fastdds::dds::ContentFilteredTopic*> key_topics_;
  // Destroyed after the entities (the destructor deletes them first).
  std::vector<std::unique_ptr<Matches>> matches_;
};

/// Why writing `sample` failed, in words: the topic, Fast DDS's return
/// code and, when the writer cannot take the sample's instance (key), its
/// max_instances and the QoS profile that sets it.
std::string WriteFailure(eprosima::fastdds::dds::DataWriter& writer, void* sample, const std::string& profile,
                         const eprosima::fastrtps::types::ReturnCode_t& code);

/// Samples a reader rejected since the last call (DDS's sample-rejected
/// status: a resource limit was reached), in words naming the limit and
/// the reader's profile; empty when none was.
std::string RejectedSamples(eprosima::fastdds::dds::DataReader& reader, const std::string& profile);

/// A typed writer of a topic, with its type, name and writer profile from
/// the topic's traits (Type, PubSubType, kName, kWriterProfile; armtwin's
/// are services/protocol/topics.h). A handle: the participant owns the
/// entity and must outlive it.
template <typename Topic>
class Writer {
 public:
  using T = typename Topic::Type;
  explicit Writer(DdsParticipant& participant)
      : matches_(participant.NewMatches()),
        writer_(participant.CreateWriter(participant.GetTopic<typename Topic::PubSubType>(Topic::kName),
                                         Topic::kWriterProfile, matches_)),
        profile_(Topic::kWriterProfile) {}

  /// Publishes `sample`; throws std::runtime_error when Fast DDS refuses,
  /// naming the topic, Fast DDS's reason and, when the writer is out of
  /// resources, the QoS limits it reached (WriteFailure).
  void Write(const T& sample) {
    void* data = const_cast<T*>(&sample);
    const ReturnCode code = writer_->write(data, eprosima::fastdds::dds::HANDLE_NIL);
    if (code != ReturnCode::RETCODE_OK) throw std::runtime_error(WriteFailure(*writer_, data, profile_, code));
  }
  /// Readers currently matched.
  int MatchedReaders() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  /// Whether a reader of the participant `remote` belongs to is matched
  /// (Matches::WithParticipantOf).
  bool MatchedWithParticipantOf(const eprosima::fastdds::dds::InstanceHandle_t& remote) const {
    return matches_->WithParticipantOf(remote);
  }
  /// Waits until at least `count` readers match; false on timeout.
  bool WaitForReaders(int count, std::chrono::milliseconds timeout) const;
  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
  Matches* matches_;
  eprosima::fastdds::dds::DataWriter* writer_;
  std::string profile_;
};

/// A typed reader of a topic, with its reader profile from the traits. A
/// handle, like Writer.
template <typename Topic>
class Reader {
 public:
  using T = typename Topic::Type;
  /// Every sample of the topic; with `only_key`, only the samples of that
  /// key (DdsParticipant::GetKeyTopic; armtwin's key is the twin id):
  /// another key's are filtered out by the writer or on arrival, and never
  /// taken. Samples of other vendors' encodings may pass the filter, so a
  /// reader of one key still compares the key of what it takes.
  explicit Reader(DdsParticipant& participant, const std::optional<std::string>& only_key = std::nullopt)
      : matches_(participant.NewMatches()),
        reader_(participant.CreateReader(Describe(participant, only_key), Topic::kReaderProfile, matches_)),
        profile_(Topic::kReaderProfile) {
    reader_->get_statuscondition().set_enabled_statuses(
        eprosima::fastdds::dds::StatusMask::data_available());
  }

  /// Takes the next sample with valid data (skipping disposal notices);
  /// false when none is left.
  bool Take(T* sample, eprosima::fastdds::dds::SampleInfo* info = nullptr) {
    eprosima::fastdds::dds::SampleInfo local;
    eprosima::fastdds::dds::SampleInfo* i = info != nullptr ? info : &local;
    while (reader_->take_next_sample(sample, i) == ReturnCode::RETCODE_OK) {
      if (i->valid_data) return true;
    }
    return false;
  }
  /// Writers currently matched.
  int MatchedWriters() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  /// Whether a writer of the participant `remote` belongs to is matched
  /// (Matches::WithParticipantOf).
  bool MatchedWithParticipantOf(const eprosima::fastdds::dds::InstanceHandle_t& remote) const {
    return matches_->WithParticipantOf(remote);
  }
  /// Samples this reader rejected since the last call, at a resource limit,
  /// in words (RejectedSamples); empty when none.
  std::string Rejections() { return RejectedSamples(*reader_, profile_); }
  /// The condition a WaitSet waits on: data available.
  eprosima::fastdds::dds::StatusCondition& condition() { return reader_->get_statuscondition(); }
  eprosima::fastdds::dds::DataReader* get() const { return reader_; }

 private:
  using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
  static eprosima::fastdds::dds::TopicDescription* Describe(DdsParticipant& participant,
                                                            const std::optional<std::string>& only_key) {
    if (only_key) return participant.GetKeyTopic<typename Topic::PubSubType>(Topic::kName, *only_key);
    return participant.GetTopic<typename Topic::PubSubType>(Topic::kName);
  }
  Matches* matches_;
  eprosima::fastdds::dds::DataReader* reader_;
  std::string profile_;
};

template <typename Topic>
bool Writer<Topic>::WaitForReaders(int count, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (MatchedReaders() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// A generated type support that no sample can take down. Fast CDR throws
/// BadParamException for a payload whose encapsulation is not one it knows
/// or whose boolean byte is neither 0 nor 1; the generated deserialize
/// catches only NotEnoughMemoryException, and Fast DDS 2.9 calls it with no
/// try at all (on its receive thread, to key a sample, and in take), so one
/// malformed 16-byte sample from any participant ended the process. Here
/// any exception makes deserialize return false: Fast DDS then drops the
/// sample (take skips it), and the object is reset, so that a sample keyed
/// from it lands on an empty instance, not on a twin's.
template <typename PubSubType>
class GuardedType : public PubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      if (PubSubType::deserialize(payload, data)) return true;
    } catch (...) {
    }
    *static_cast<typename PubSubType::type*>(data) = typename PubSubType::type();
    return false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    try {
      return PubSubType::serialize(data, payload);
    } catch (...) {
      return false;
    }
  }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override {
    try {
      return PubSubType::getKey(data, handle, force_md5);
    } catch (...) {
      return false;
    }
  }
};

template <typename PubSubType>
eprosima::fastdds::dds::Topic* DdsParticipant::GetTopic(const std::string& name) {
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  eprosima::fastdds::dds::TypeSupport type(new GuardedType<PubSubType>());
  // Registering the same type twice is harmless (RETCODE_OK or
  // PRECONDITION_NOT_MET for an identical name); a failure shows below.
  type.register_type(participant_);
  eprosima::fastdds::dds::Topic* topic = participant_->create_topic(
      name, type.get_type_name(), eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) Refused("the DDS topic", name, "use");
  topics_.emplace(name, topic);
  return topic;
}

template <typename PubSubType>
eprosima::fastdds::dds::ContentFilteredTopic* DdsParticipant::GetKeyTopic(const std::string& name,
                                                                         const std::string& key) {
  return CreateKeyTopic(GetTopic<PubSubType>(name), key);
}

/// Milliseconds as a Fast DDS duration.
eprosima::fastrtps::Duration_t ToDuration(std::chrono::milliseconds ms);

}  // namespace armtwin::services
