// The QoS resource limits (services/qos/armtwin_qos.xml, docs/protocol.md),
// over real DDS and, where the twin takes part, with twin_service and
// disturbance_service as separate processes; each test on its own domain.

#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include "process.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "test_util.h"

namespace armtwin::services {
namespace {

using armtwin::testing::Process;
using armtwin::testing::TestDir;
using namespace std::chrono_literals;

msg::Disturbance Constant(const std::string& twin, const std::string& id) {
  msg::Disturbance d;
  d.twin_id(twin);
  d.disturbance_id(id);
  d.kind(msg::DISTURBANCE_JOINT_TORQUE);
  d.shape(msg::DISTURBANCE_CONSTANT);
  d.end_step(-1);
  d.values({0.0, 0.001, 0.0, 0.0, 0.0, 0.0});
  return d;
}

// A scenario file of `count` small constant joint torques, ids d0, d1, ...
std::string WriteScenario(const std::string& dir, int count) {
  const std::string path = dir + "/scenario_" + std::to_string(count) + ".yaml";
  std::ofstream out(path);
  out << "disturbances:\n";
  for (int i = 0; i < count; ++i) {
    out << "  - {id: d" << i << ", kind: joint_torque, shape: constant, values: [0, 0.0001, 0], start_step: 0}\n";
  }
  return path;
}

// Fast DDS's default is 10 instances per reader and writer: a scenario of
// more distinct disturbances than that reaches the twin whole.
TEST(QosLimitsTest, ATwinHoldsAScenarioOfMoreThanTenDisturbances) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "65"}, dir + "/twin.log");
  const std::string scenario = WriteScenario(dir, 40);
  Process service("disturbance_service", {"--scenario", scenario, "--domain", "65"}, dir + "/disturbances.log");
  Participant participant(65, "test");
  TwinStatuses statuses(participant, "arm0");
  const bool held = statuses.Await(std::chrono::steady_clock::now() + 20s, [](const msg::ServiceStatus& s) {
    return s.active_disturbances() >= 40;
  });
  ASSERT_TRUE(held) << "the twin holds " << (statuses.last() ? statuses.last()->active_disturbances() : 0)
                    << " of 40 disturbances";
  EXPECT_EQ(statuses.last()->active_disturbances(), 40u);
  EXPECT_EQ(statuses.last()->disturbances_rejected(), 0u);
}

// Twenty twins in one domain (twice Fast DDS's default instance limit):
// twinctl list shows every one of them.
TEST(QosLimitsTest, ListShowsEveryTwinOfADomainOfTwenty) {
  const std::string dir = TestDir();
  std::vector<std::unique_ptr<Process>> twins;
  for (int i = 0; i < 20; ++i) {
    twins.push_back(std::make_unique<Process>(
        "twin_service", std::vector<std::string>{"--domain", "66", "--twin", "fleet" + std::to_string(i)},
        dir + "/twin" + std::to_string(i) + ".log"));
  }
  // Every twin must have started (its status seen by a client of its own)
  // before the list is asked for.
  Participant participant(66, "test");
  for (int i = 0; i < 20; ++i) {
    TwinStatuses statuses(participant, "fleet" + std::to_string(i));
    ASSERT_TRUE(statuses.Await(std::chrono::steady_clock::now() + 30s, [](const msg::ServiceStatus&) { return true; }))
        << "twin fleet" << i << " never answered";
  }
  std::string list;
  ASSERT_EQ(armtwin::testing::RunTool("twinctl", {"list", "--domain", "66", "--timeout", "5"}, dir + "/list.log", &list),
            0)
      << list;
  for (int i = 0; i < 20; ++i) {
    EXPECT_NE(list.find("fleet" + std::to_string(i) + " "), std::string::npos) << "fleet" << i << " missing from\n"
                                                                              << list;
  }
}

// Past its limit a writer fails loudly, naming the limit and the profile,
// and keeps writing the instances it holds.
TEST(QosLimitsTest, AWriterPastItsInstanceLimitNamesTheLimit) {
  Participant participant(67, "test");
  DisturbanceWriter writer(participant);
  const int limit = writer.get()->get_qos().resource_limits().max_instances;
  ASSERT_GE(limit, 1000) << "a domain must hold at least 1000 live disturbances";
  for (int i = 0; i < limit; ++i) writer.Write(Constant("arm0", "d" + std::to_string(i)));
  try {
    writer.Write(Constant("arm0", "one_too_many"));
    FAIL() << "the write past " << limit << " instances succeeded";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("armtwin/disturbance"), std::string::npos) << message;
    EXPECT_NE(message.find("max_instances " + std::to_string(limit)), std::string::npos) << message;
    EXPECT_NE(message.find(DisturbanceTopic::kWriterProfile), std::string::npos) << message;
  }
  EXPECT_NO_THROW(writer.Write(Constant("arm0", "d0")));  // an instance it holds
}

// A twin whose reader reaches its limit says so in its status. Without its
// content filter (--no-content-filter) a twin's reader holds every twin's
// disturbances, so more live disturbances in the domain than it may hold,
// here for other twins, are enough.
TEST(QosLimitsTest, ATwinReportsTheDisturbancesItsReaderCouldNotTake) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "68", "--no-content-filter"}, dir + "/twin.log");
  Participant participant(68, "test");
  TwinClient client(participant, "arm0", 10s);
  const msg::ServiceStatus before = client.WaitForTwin();
  DisturbanceWriter first(participant);
  DisturbanceWriter second(participant);
  const int limit = first.get()->get_qos().resource_limits().max_instances;
  ASSERT_TRUE(first.WaitForReaders(1, 10s));
  ASSERT_TRUE(second.WaitForReaders(1, 10s));
  // Two writers, each within its own limit, for other twins: together more
  // instances than the twin's reader may hold.
  for (int i = 0; i < limit; ++i) first.Write(Constant("other_a", "d" + std::to_string(i)));
  for (int i = 0; i < 64; ++i) second.Write(Constant("other_b", "d" + std::to_string(i)));
  const std::optional<msg::ServiceStatus> status = client.WaitForRejection(before.rejections(), 30s);
  ASSERT_TRUE(status.has_value()) << "the twin never reported the samples it could not take";
  const std::string why = status->last_rejection().to_string();
  EXPECT_NE(why.find("rejected"), std::string::npos) << why;
  EXPECT_NE(why.find("max_instances"), std::string::npos) << why;
  EXPECT_NE(why.find(DisturbanceTopic::kReaderProfile), std::string::npos) << why;
  EXPECT_GE(status->disturbances_rejected(), 1u);
  // It serves on: a reset and a step of its own.
  msg::EpisodeReset reset;
  reset.episode(1);
  reset.mode(msg::TWIN_MODE_LOCKSTEP);
  client.Reset(reset);
  EXPECT_EQ(client.Step(sim::Vector3::Zero()).step(), 1);
}

// With its content filter (the default) a twin's reader holds none of the
// other twins' disturbances: a domain holding more of them than the reader
// could hold costs it nothing, whether the writer filters on its side
// (armtwin's writers) or sends everything (as another vendor's writer does;
// here one with writer-side filtering off): the reader then filters on
// arrival, before the history. Its own disturbances reach it from both.
TEST(QosLimitsTest, AFilteredTwinsReaderHoldsNoneOfOtherTwinsDisturbances) {
  namespace dds = eprosima::fastdds::dds;
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "69"}, dir + "/twin.log");
  Participant participant(69, "test");
  TwinClient client(participant, "arm0", 10s);
  const msg::ServiceStatus before = client.WaitForTwin();
  DisturbanceWriter filtering(participant);
  dds::DataWriterQos qos;
  ASSERT_EQ(participant.publisher()->get_datawriter_qos_from_profile(DisturbanceTopic::kWriterProfile, qos),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  qos.writer_resource_limits().reader_filters_allocation.maximum = 0;
  dds::DataWriter* unfiltering =
      participant.publisher()->create_datawriter(participant.GetTopic<msg::DisturbancePubSubType>(DisturbanceTopic::kName), qos);
  ASSERT_NE(unfiltering, nullptr);
  ASSERT_TRUE(filtering.WaitForReaders(1, 10s));
  const auto matched = std::chrono::steady_clock::now() + 10s;
  dds::PublicationMatchedStatus match;
  while (unfiltering->get_publication_matched_status(match) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
         match.current_count < 1 && std::chrono::steady_clock::now() < matched) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GE(match.current_count, 1);
  // The filtering writer keeps room for one of the twin's own.
  const int limit = filtering.get()->get_qos().resource_limits().max_instances;
  for (int i = 0; i < limit - 1; ++i) filtering.Write(Constant("other_a", "d" + std::to_string(i)));
  for (int i = 0; i < 64; ++i) {
    msg::Disturbance d = Constant("other_b", "d" + std::to_string(i));
    ASSERT_EQ(unfiltering->write(&d, dds::HANDLE_NIL), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  }
  // Every sample delivered to the twin's reader (or filtered out for it) and
  // acknowledged; then one of its own from each writer.
  ASSERT_EQ(filtering.get()->wait_for_acknowledgments(ToDuration(30s)), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(unfiltering->wait_for_acknowledgments(ToDuration(30s)), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  filtering.Write(Constant("arm0", "mine_a"));
  msg::Disturbance mine_b = Constant("arm0", "mine_b");
  ASSERT_EQ(unfiltering->write(&mine_b, dds::HANDLE_NIL), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  TwinStatuses statuses(participant, "arm0");
  ASSERT_TRUE(statuses.Await(std::chrono::steady_clock::now() + 20s, [](const msg::ServiceStatus& s) {
    return s.active_disturbances() >= 2;
  })) << "the twin holds " << (statuses.last() ? statuses.last()->active_disturbances() : 0) << " of its 2";
  // The next periodic status, after any rejection the reader could report.
  std::this_thread::sleep_for(1500ms);
  statuses.Drain();
  const msg::ServiceStatus& now = *statuses.last();
  EXPECT_EQ(now.active_disturbances(), 2u);
  EXPECT_EQ(now.disturbances_accepted(), 2u);
  EXPECT_EQ(now.disturbances_rejected(), 0u);
  EXPECT_EQ(now.rejections(), before.rejections()) << now.last_rejection().to_string();
}

}  // namespace
}  // namespace armtwin::services
