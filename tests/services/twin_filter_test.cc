// The content filter on the twin id (services/protocol/twin_filter.h, SampleMayBeForTwin;
// docs/protocol.md, "Filtering"): its check of serialized samples of every
// armtwin type as Fast DDS writes them, and by hand in the encodings another
// vendor may write; the writers' QoS that goes with it. Nothing is written
// (its participant has a domain of its own, 136): the
// DDS tests of the filter are in twin_service_test and qos_limits_test.

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "idl/armtwinPubSubTypes.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_filter.h"
#include "services/protocol/twin_client.h"

namespace armtwin::services {
namespace {

// `sample` serialized by its generated type support, as a writer does.
template <typename PubSubType, typename T>
std::vector<unsigned char> Serialize(T sample) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return {payload.data, payload.data + payload.length};
}

bool MayBeFor(const std::vector<unsigned char>& bytes, const std::string& twin) {
  return SampleMayBeForTwin(bytes.data(), static_cast<std::uint32_t>(bytes.size()), twin);
}

// An encapsulation header then a CDR string of `id` (length with NUL), in
// `representation`'s byte order, after `prefix` (a DHEADER, say).
std::vector<unsigned char> ByHand(unsigned representation, const std::string& id,
                                  const std::vector<unsigned char>& prefix = {}) {
  const bool little = (representation & 1u) != 0;
  std::vector<unsigned char> out = {static_cast<unsigned char>(representation >> 8),
                                    static_cast<unsigned char>(representation & 0xffu), 0, 0};
  for (const unsigned char byte : prefix) out.push_back(byte);
  const auto n = static_cast<std::uint32_t>(id.size() + 1);
  for (int i = 0; i < 4; ++i) {
    const int shift = little ? 8 * i : 8 * (3 - i);
    out.push_back(static_cast<unsigned char>((n >> shift) & 0xffu));
  }
  out.insert(out.end(), id.begin(), id.end());
  out.push_back(0);
  for (int i = 0; i < 24; ++i) out.push_back(0x5a);  // the members after the id
  return out;
}

TEST(TwinFilterTest, EveryTypePassesItsOwnTwinOnly) {
  msg::JointCommand command;
  command.twin_id("arm7");
  command.step(12);
  command.torque({0.1, -0.2, 0.3});
  msg::EpisodeReset reset;
  reset.twin_id("arm7");
  msg::Disturbance disturbance;
  disturbance.twin_id("arm7");
  disturbance.disturbance_id("*");
  disturbance.cancel(true);
  msg::JointState state;
  state.twin_id("arm7");
  msg::ServiceStatus status;
  status.twin_id("arm7");
  status.service("twin_service");
  msg::EpisodeMetrics metrics;
  metrics.twin_id("arm7");
  const std::vector<std::vector<unsigned char>> samples = {
      Serialize<msg::JointCommandPubSubType>(command),   Serialize<msg::EpisodeResetPubSubType>(reset),
      Serialize<msg::DisturbancePubSubType>(disturbance), Serialize<msg::JointStatePubSubType>(state),
      Serialize<msg::ServiceStatusPubSubType>(status),   Serialize<msg::EpisodeMetricsPubSubType>(metrics)};
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_TRUE(MayBeFor(samples[i], "arm7")) << "type " << i;
    // Another twin, and ids that share a prefix with it either way.
    EXPECT_FALSE(MayBeFor(samples[i], "arm8")) << "type " << i;
    EXPECT_FALSE(MayBeFor(samples[i], "arm")) << "type " << i;
    EXPECT_FALSE(MayBeFor(samples[i], "arm70")) << "type " << i;
    EXPECT_FALSE(MayBeFor(samples[i], "ARM7")) << "type " << i;
  }
}

TEST(TwinFilterTest, TheLongestIdAndItsNeighbours) {
  const std::string longest(64, 'x');
  msg::JointCommand command;
  command.twin_id(longest);
  const auto bytes = Serialize<msg::JointCommandPubSubType>(command);
  EXPECT_TRUE(MayBeFor(bytes, longest));
  EXPECT_FALSE(MayBeFor(bytes, longest.substr(1)));
  EXPECT_FALSE(MayBeFor(bytes, longest.substr(0, 63) + "y"));
}

TEST(TwinFilterTest, ReadsEitherByteOrderOfXcdr1AndXcdr2) {
  for (const unsigned representation : {0x0000u, 0x0001u, 0x0006u, 0x0007u}) {
    EXPECT_TRUE(MayBeFor(ByHand(representation, "armB"), "armB")) << representation;
    EXPECT_FALSE(MayBeFor(ByHand(representation, "armB"), "armC")) << representation;
  }
  // Delimited XCDR2 (an appendable type): a DHEADER before the first member.
  for (const unsigned representation : {0x0008u, 0x0009u}) {
    const std::vector<unsigned char> dheader = {0, 0, 0, 40};
    EXPECT_TRUE(MayBeFor(ByHand(representation, "armB", dheader), "armB")) << representation;
    EXPECT_FALSE(MayBeFor(ByHand(representation, "armB", dheader), "armC")) << representation;
  }
}

TEST(TwinFilterTest, WhatItCannotReadIsLetThrough) {
  // Parameter lists (a mutable type), an unknown representation: the
  // reader's own compare decides.
  for (const unsigned representation : {0x0002u, 0x0003u, 0x000au, 0x000bu, 0x7777u}) {
    EXPECT_TRUE(MayBeFor(ByHand(representation, "armB"), "armC")) << representation;
  }
  // Too short to hold a string, or a length past the end of the sample.
  const std::vector<unsigned char> whole = ByHand(0x0001, "armB");
  for (const long cut : {0L, 3L, 4L, 7L, 10L}) {
    EXPECT_TRUE(MayBeFor(std::vector<unsigned char>(whole.begin(), whole.begin() + cut), "armC")) << cut;
  }
  std::vector<unsigned char> overlong(whole.begin(), whole.begin() + 12);
  overlong[4] = 0xff;  // a string of 255 bytes in a sample of 12
  EXPECT_TRUE(MayBeFor(overlong, "armC"));
  EXPECT_TRUE(SampleMayBeForTwin(nullptr, 0, "armC"));
}

// Every writer filters on its side for a domain's 256 twins (not Fast DDS's
// 32), and the per-step writers, whose readers are filtered, add no
// heartbeat to their samples (armtwin_qos.xml).
TEST(TwinFilterTest, WritersFilterForAFullDomainAndSendNoHeartbeatWithEachSample) {
  Participant participant(136, "twin_filter_test");
  CommandWriter commands(participant);
  ResetWriter resets(participant);
  StateWriter states(participant);
  DisturbanceWriter disturbances(participant);
  StatusWriter statuses(participant);
  for (auto* writer : {commands.get(), resets.get(), states.get(), disturbances.get(), statuses.get()}) {
    EXPECT_EQ(writer->get_qos().writer_resource_limits().reader_filters_allocation.maximum,
              static_cast<std::size_t>(kFilteredReadersPerWriter))
        << writer->get_topic()->get_name();
  }
  for (auto* writer : {commands.get(), resets.get(), states.get()}) {
    EXPECT_TRUE(writer->get_qos().reliable_writer_qos().disable_heartbeat_piggyback)
        << writer->get_topic()->get_name();
  }
  // A reader of one twin reads a filtered topic of the twin-id class, one
  // for every twin and topic, shared by its readers.
  auto* a = participant.GetKeyTopic<msg::JointCommandPubSubType>(CommandTopic::kName, "arm7");
  EXPECT_EQ(a, participant.GetKeyTopic<msg::JointCommandPubSubType>(CommandTopic::kName, "arm7"));
  EXPECT_NE(a, participant.GetKeyTopic<msg::JointCommandPubSubType>(CommandTopic::kName, "arm8"));
  EXPECT_EQ(a->get_related_topic()->get_name(), CommandTopic::kName);
  EXPECT_EQ(a->get_filter_expression(), kTwinFilterExpression);
  std::vector<std::string> parameters;
  a->get_expression_parameters(parameters);
  EXPECT_EQ(parameters, std::vector<std::string>{"'arm7'"});
  EXPECT_THROW(participant.GetKeyTopic<msg::JointCommandPubSubType>(CommandTopic::kName, "arm 7"),
               std::invalid_argument);
}

}  // namespace
}  // namespace armtwin::services

namespace armtwin::services {
namespace {

// The generic layer knows no twin: a participant made without a key filter
// registers none, its writers keep Fast DDS's filtering limit, and a reader
// of one key's samples is refused, saying why.
TEST(TwinFilterTest, AGenericParticipantHasNoKeyFilter) {
  ParticipantOptions options;
  options.qos_file = LoadQosProfiles();
  DdsParticipant plain(137, "generic", options);
  Writer<CommandTopic> commands(plain);
  EXPECT_LT(commands.get()->get_qos().writer_resource_limits().reader_filters_allocation.maximum,
            static_cast<std::size_t>(kFilteredReadersPerWriter));
  try {
    Reader<CommandTopic> one(plain, std::string("arm7"));
    FAIL() << "a generic participant made a filtered reader";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no key filter"), std::string::npos) << e.what();
  }
  Reader<CommandTopic> all(plain);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (all.MatchedWriters() < 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(all.MatchedWriters(), 1);
}

}  // namespace
}  // namespace armtwin::services
