#include "services/dds/dds.h"

#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <fastdds/dds/core/status/SampleRejectedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <spdlog/spdlog.h>

#include "util/file.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

std::atomic<bool> g_stop{false};

void OnStopSignal(int) { g_stop.store(true); }

std::string ShippedQosFile() {
  if (const std::optional<std::string> bin = util::ExecutableDir()) {
    const auto next_to_binaries = std::filesystem::path(*bin).parent_path() / "share/armtwin/armtwin_qos.xml";
    if (std::filesystem::exists(next_to_binaries)) return next_to_binaries.string();
  }
  return ARMTWIN_QOS_SOURCE_FILE;
}

}  // namespace

std::string LoadQosProfiles() {
  static std::once_flag once;
  static std::string in_use;
  std::call_once(once, [] {
    const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    if (env != nullptr && *env != '\0') {
      // Fast DDS loads it when the factory starts; make sure it exists.
      if (!std::filesystem::exists(env)) {
        throw std::runtime_error(std::string("FASTRTPS_DEFAULT_PROFILES_FILE='") + env +
                                 "' does not exist");
      }
      dds::DomainParticipantFactory::get_instance();
      in_use = env;
      return;
    }
    const std::string file = ShippedQosFile();
    if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) !=
        ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot load the QoS profiles file '" + file + "'");
    }
    in_use = file;
  });
  return in_use;
}

Transport TransportFromEnvironment() {
  const char* env = std::getenv(kTransportVariable);
  const std::string value = env == nullptr ? "" : env;
  if (value.empty() || value == "default") return Transport::kDefault;
  if (value == "udp") return Transport::kUdp;
  if (value == "shm") return Transport::kShm;
  throw std::invalid_argument(std::string(kTransportVariable) + "='" + value +
                              "': expected default, udp or shm");
}

std::string ToString(Transport transport) {
  switch (transport) {
    case Transport::kDefault: return "default (UDPv4 and shared memory)";
    case Transport::kUdp: return "udp (UDPv4 only)";
    case Transport::kShm: return "shm (shared memory only)";
  }
  return "?";
}

Participant::Participant(int domain, const std::string& name) : domain_(domain) {
  if (domain < 0 || domain > 232) {
    throw std::invalid_argument("--domain " + std::to_string(domain) + ": a DDS domain id is 0 to 232");
  }
  LoadQosProfiles();
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos = factory->get_default_participant_qos();
  factory->get_participant_qos_from_profile("armtwin_participant", qos);
  qos.name(name);
  const Transport transport = TransportFromEnvironment();
  if (transport != Transport::kDefault) {
    namespace rtps = eprosima::fastdds::rtps;
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    if (transport == Transport::kUdp) {
      qos.transport().user_transports.push_back(std::make_shared<rtps::UDPv4TransportDescriptor>());
    } else {
      qos.transport().user_transports.push_back(std::make_shared<rtps::SharedMemTransportDescriptor>());
    }
    spdlog::info("DDS transport: {} ({})", ToString(transport), kTransportVariable);
  }
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain), qos);
  if (participant_ == nullptr) {
    throw std::runtime_error("cannot create a DDS participant on domain " + std::to_string(domain));
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw std::runtime_error("cannot create a DDS publisher/subscriber");
  }
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::DataWriter* Participant::CreateWriter(dds::Topic* topic, const std::string& profile) {
  dds::DataWriter* writer = publisher_->create_datawriter_with_profile(topic, profile);
  if (writer == nullptr) {
    spdlog::warn("QoS profile '{}' not found in '{}': using Fast DDS defaults for {}", profile,
                 LoadQosProfiles(), topic->get_name());
    writer = publisher_->create_datawriter(topic, dds::DATAWRITER_QOS_DEFAULT);
  }
  if (writer == nullptr) throw std::runtime_error("cannot create a writer for " + topic->get_name());
  return writer;
}

dds::DataReader* Participant::CreateReader(dds::Topic* topic, const std::string& profile) {
  dds::DataReader* reader = subscriber_->create_datareader_with_profile(topic, profile);
  if (reader == nullptr) {
    spdlog::warn("QoS profile '{}' not found in '{}': using Fast DDS defaults for {}", profile,
                 LoadQosProfiles(), topic->get_name());
    reader = subscriber_->create_datareader(topic, dds::DATAREADER_QOS_DEFAULT);
  }
  if (reader == nullptr) throw std::runtime_error("cannot create a reader for " + topic->get_name());
  return reader;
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
            " (services/qos/armtwin_qos.xml, docs/protocol.md)";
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
         " of QoS profile '" + profile + "' (services/qos/armtwin_qos.xml, docs/protocol.md)";
}

const std::atomic<bool>& StopRequested() { return g_stop; }

void InstallStopSignals() {
  struct sigaction action = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

eprosima::fastrtps::Duration_t ToDuration(std::chrono::milliseconds ms) {
  const auto count = ms.count();
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(count / 1000),
                                        static_cast<uint32_t>((count % 1000) * 1000000));
}

}  // namespace armtwin::services
