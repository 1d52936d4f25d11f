#pragma once

/// @file
/// armtwin's DDS contract in one place: each topic's traits, its generated
/// type, its name and the QoS profiles (services/qos/armtwin_qos.xml) its
/// writers and readers use. A writer is `Writer<CommandTopic>
/// w(participant)`; no call site names a topic or a profile. The fields'
/// units and rules are the IDL's comments (idl/armtwin.idl, the authority);
/// docs/protocol.md tells the whole contract.

#include "idl/armtwinPubSubTypes.h"
#include "services/protocol/participant.h"

namespace armtwin::services {

/// The participant profile every armtwin participant takes (Participant).
inline constexpr char kParticipantProfile[] = "armtwin_participant";

/// agent → twin: one control period's joint torques, answering a state.
struct CommandTopic {
  using Type = msg::JointCommand;
  using PubSubType = msg::JointCommandPubSubType;
  static constexpr const char* kName = "armtwin/command";
  static constexpr const char* kWriterProfile = "command_writer";
  static constexpr const char* kReaderProfile = "command_reader";
};
/// twin → all: the arm's state after each period.
struct StateTopic {
  using Type = msg::JointState;
  using PubSubType = msg::JointStatePubSubType;
  static constexpr const char* kName = "armtwin/state";
  static constexpr const char* kWriterProfile = "state_writer";
  static constexpr const char* kReaderProfile = "state_reader";
};
/// agent → twin: start an episode.
struct ResetTopic {
  using Type = msg::EpisodeReset;
  using PubSubType = msg::EpisodeResetPubSubType;
  static constexpr const char* kName = "armtwin/reset";
  static constexpr const char* kWriterProfile = "reset_writer";
  static constexpr const char* kReaderProfile = "reset_reader";
};
/// any client → twin: a load to hold, or to cancel (transient-local).
struct DisturbanceTopic {
  using Type = msg::Disturbance;
  using PubSubType = msg::DisturbancePubSubType;
  static constexpr const char* kName = "armtwin/disturbance";
  static constexpr const char* kWriterProfile = "disturbance_writer";
  static constexpr const char* kReaderProfile = "disturbance_reader";
};
/// twin, services → all: health, counters, the last rejection and why.
struct StatusTopic {
  using Type = msg::ServiceStatus;
  using PubSubType = msg::ServiceStatusPubSubType;
  static constexpr const char* kName = "armtwin/status";
  static constexpr const char* kWriterProfile = "status_writer";
  static constexpr const char* kReaderProfile = "status_reader";
};
/// agent → all: one line per training or evaluation episode.
struct MetricsTopic {
  using Type = msg::EpisodeMetrics;
  using PubSubType = msg::EpisodeMetricsPubSubType;
  static constexpr const char* kName = "armtwin/metrics";
  static constexpr const char* kWriterProfile = "metrics_writer";
  static constexpr const char* kReaderProfile = "metrics_reader";
};
/// agent → all: the path an episode tracks, announced before it starts.
struct ReferenceTopic {
  using Type = msg::TrackingReference;
  using PubSubType = msg::TrackingReferencePubSubType;
  static constexpr const char* kName = "armtwin/reference";
  static constexpr const char* kWriterProfile = "reference_writer";
  static constexpr const char* kReaderProfile = "reference_reader";
};

using CommandWriter = Writer<CommandTopic>;
using CommandReader = Reader<CommandTopic>;
using StateWriter = Writer<StateTopic>;
using StateReader = Reader<StateTopic>;
using ResetWriter = Writer<ResetTopic>;
using ResetReader = Reader<ResetTopic>;
using DisturbanceWriter = Writer<DisturbanceTopic>;
using DisturbanceReader = Reader<DisturbanceTopic>;
using StatusWriter = Writer<StatusTopic>;
using StatusReader = Reader<StatusTopic>;
using MetricsWriter = Writer<MetricsTopic>;
using MetricsReader = Reader<MetricsTopic>;
using ReferenceWriter = Writer<ReferenceTopic>;
using ReferenceReader = Reader<ReferenceTopic>;

}  // namespace armtwin::services
