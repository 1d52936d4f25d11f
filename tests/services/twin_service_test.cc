// twin_service as a separate process, driven over DDS by this test (each
// test on its own DDS domain so that tests never hear each other).

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <gtest/gtest.h>

#include "process.h"
#include "services/protocol/convert.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "sim/arm_dynamics.h"
#include "sim/ode_twin.h"
#include "test_util.h"

namespace armtwin::services {
namespace {

using armtwin::testing::Process;
using armtwin::testing::TestDir;
using namespace std::chrono_literals;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Process StartTwin(const std::string& dir, int domain, const std::string& twin = "arm0",
                  const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"--twin", twin, "--domain", std::to_string(domain)};
  args.insert(args.end(), extra.begin(), extra.end());
  return Process("twin_service", args, dir + "/twin_" + twin + ".log");
}

msg::EpisodeReset MakeReset(std::uint32_t episode, const sim::Vector3& q0 = sim::Vector3(0.0, 0.3, -0.8)) {
  msg::EpisodeReset reset;
  reset.episode(episode);
  reset.q0(ToArray(q0));
  reset.mode(msg::TWIN_MODE_LOCKSTEP);
  return reset;
}

msg::JointCommand MakeCommand(const std::string& twin, std::uint32_t episode, std::int64_t step,
                              const std::array<double, 3>& torque) {
  msg::JointCommand c;
  c.twin_id(twin);
  c.episode(episode);
  c.step(step);
  c.torque(torque);
  return c;
}

// Takes the twin's statuses through `client` until the latest satisfies
// `done`, or `timeout` passes; true if it did. (The twin publishes its
// status on every rejection and reset, and every second.)
template <typename Done>
bool AwaitStatus(TwinClient& client, Done done, std::chrono::milliseconds timeout = 10000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done(client.last_status())) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    // Waits for a rejection no status can show: takes every status for 50 ms.
    client.WaitForRejection(std::numeric_limits<std::uint64_t>::max(), 50ms);
  }
  return true;
}

TEST(TwinServiceTest, HostileInputIsRejectedAndTheTwinServesOn) {
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 71);
  Participant participant(71, "test");
  TwinClient client(participant, "arm0", 5s);
  // Every state the twin publishes, seen by a reader of our own.
  StateReader all_states(participant);
  DisturbanceWriter disturbances(participant);
  client.WaitForTwin();
  std::uint64_t rejections = client.last_status().rejections();
  int expected_command_rejections = 0, expected_reset_rejections = 0, expected_disturbance_rejections = 0;
  auto expect_rejected = [&](const std::string& needle) {
    const auto status = client.WaitForRejection(rejections, 3000ms);
    ASSERT_TRUE(status.has_value()) << "no rejection for " << needle;
    EXPECT_NE(status->last_rejection().to_string().find(needle), std::string::npos)
        << status->last_rejection().to_string();
    rejections = status->rejections();
  };

  // The twin's command and reset readers are best effort, and matched on
  // this side is not matched on the twin's: the first command and the first
  // reset are written, as a client must, until the twin answers them (each
  // copy that reaches it is rejected and counted; the counts are taken once
  // the valid episode below has shown every earlier input handled).
  const auto write_until_rejected = [&](const std::function<void()>& write, const std::string& needle) {
    for (int i = 0; i < 150; ++i) {
      write();
      const auto status = client.WaitForRejection(rejections, 20ms);
      if (!status.has_value()) continue;
      rejections = status->rejections();
      EXPECT_NE(status->last_rejection().to_string().find(needle), std::string::npos)
          << status->last_rejection().to_string();
      return;
    }
    ADD_FAILURE() << "no rejection for " << needle;
  };
  // Before any reset.
  write_until_rejected([&] { client.SendRaw(MakeCommand("arm0", 1, 0, {0, 0, 0})); }, "send a reset first");
  // Resets with non-finite or out-of-range values.
  msg::EpisodeReset bad_reset = MakeReset(1);
  bad_reset.twin_id("arm0");
  bad_reset.q0({0.0, kNaN, 0.0});
  write_until_rejected([&] { client.SendRaw(bad_reset); }, "not finite");
  bad_reset.q0({0.0, 0.0, 3.1});
  client.SendRaw(bad_reset);
  expect_rejected("joint limits");
  bad_reset.q0({0.0, 0.0, 0.0});
  bad_reset.use_model_options(true);
  bad_reset.mass_scale({1.0, -1.0, 1.0});
  client.SendRaw(bad_reset);
  expect_rejected("arm.mass_scale[1]");
  // Model options without use_model_options would not apply.
  bad_reset.use_model_options(false);
  bad_reset.mass_scale({1.0, 1.0, 1.0});
  client.SendRaw(bad_reset);
  expect_rejected("unless use_model_options");
  // A command delay: without use_command_delay it would not apply; a NaN
  // or one beyond two periods is named.
  bad_reset.mass_scale({0.0, 0.0, 0.0});
  bad_reset.command_delay(0.01);
  client.SendRaw(bad_reset);
  expect_rejected("unless use_command_delay");
  bad_reset.use_command_delay(true);
  bad_reset.command_delay(kNaN);
  client.SendRaw(bad_reset);
  expect_rejected("twin.command_delay");
  bad_reset.command_delay(0.025);
  client.SendRaw(bad_reset);
  expect_rejected("twin.command_delay");

  client.Reset(MakeReset(7));
  client.Step(sim::Vector3(0.0, 0.3, 0.05));
  const std::int64_t step = client.last_state().step();
  // That reset and command came by the writers of every earlier one, which
  // the twin's readers take in order (a late older sample is dropped): a
  // status of this step counts all of them, the first ones' copies too.
  ASSERT_TRUE(AwaitStatus(client, [&](const msg::ServiceStatus& s) { return s.episode() == 7 && s.step() >= step; }));
  expected_command_rejections = static_cast<int>(client.last_status().commands_rejected());
  expected_reset_rejections = static_cast<int>(client.last_status().resets_rejected());
  EXPECT_GE(expected_command_rejections, 1);
  EXPECT_GE(expected_reset_rejections, 4);
  rejections = client.last_status().rejections();

  // A stream of bad commands, each answered by a rejection, each followed
  // by a valid step that the twin still takes.
  const std::vector<std::pair<msg::JointCommand, std::string>> hostile = {
      {MakeCommand("arm0", 7, step, {kNaN, 0, 0}), "not finite"},
      {MakeCommand("arm0", 7, step, {0, kInf, 0}), "not finite"},
      {MakeCommand("arm0", 7, step, {0, 0, -kInf}), "not finite"},
      {MakeCommand("arm0", 7, step, {0, 1e9, 0}), "tau_max"},
      {MakeCommand("arm0", 7, step + 5, {0, 0, 0}), "skips ahead"},
      {MakeCommand("arm0", 7, step - 1, {0, 0, 0}), "stale"},
      {MakeCommand("arm0", 8, step, {0, 0, 0}), "episode 8"},
  };
  for (const auto& [command, needle] : hostile) {
    client.SendRaw(command);
    expect_rejected(needle);
    ++expected_command_rejections;
    const std::int64_t before = client.last_state().step();
    client.Step(sim::Vector3(0.0, 0.3, 0.05));
    EXPECT_EQ(client.last_state().step(), before + 1);
  }
  // A command for a twin that does not exist changes nothing here.
  client.SendRaw(MakeCommand("ghost", 7, client.last_state().step(), {0, 0, 0}));
  // Absurd disturbances.
  auto disturbance = [](const std::string& id) {
    msg::Disturbance d;
    d.twin_id("arm0");
    d.disturbance_id(id);
    d.kind(msg::DISTURBANCE_JOINT_TORQUE);
    d.shape(msg::DISTURBANCE_IMPULSE);
    d.values({0, 0.1, 0, 0, 0, 0});
    d.start_step(10);
    d.end_step(20);
    return d;
  };
  std::vector<std::pair<msg::Disturbance, std::string>> bad_disturbances;
  bad_disturbances.push_back({disturbance("window"), "end_step"});
  bad_disturbances.back().first.end_step(5);
  bad_disturbances.push_back({disturbance("far"), "start_step"});
  bad_disturbances.back().first.start_step(1LL << 50);
  bad_disturbances.push_back({disturbance("nan"), "values[2]"});
  bad_disturbances.back().first.values({0, 0, kNaN, 0, 0, 0});
  bad_disturbances.push_back({disturbance("huge"), "values[1]"});
  bad_disturbances.back().first.values({0, 1e6, 0, 0, 0, 0});
  bad_disturbances.push_back({disturbance("never"), "duration"});
  bad_disturbances.back().first.now(true);
  bad_disturbances.back().first.duration(-1.0);
  bad_disturbances.push_back({disturbance("forever"), "duration"});
  bad_disturbances.back().first.now(true);
  bad_disturbances.back().first.duration(1e12);
  // Fields that do not apply must be 0, for every shape and flag.
  bad_disturbances.push_back({disturbance("tuned"), "frequency"});
  bad_disturbances.back().first.frequency(2.0);
  bad_disturbances.push_back({disturbance("phased"), "phase"});
  bad_disturbances.back().first.phase(0.5);
  bad_disturbances.push_back({disturbance("seeded"), "seed"});
  bad_disturbances.back().first.seed(3);
  bad_disturbances.push_back({disturbance("held"), "hold_steps"});
  bad_disturbances.back().first.hold_steps(4);
  bad_disturbances.push_back({disturbance("lasting"), "duration"});
  bad_disturbances.back().first.duration(0.5);
  bad_disturbances.push_back({disturbance("windowed"), "start_step"});
  bad_disturbances.back().first.now(true);
  bad_disturbances.back().first.duration(0.5);
  bad_disturbances.push_back({disturbance("cancelled"), "a cancel names only"});
  bad_disturbances.back().first.cancel(true);
  msg::Disturbance nameless_cancel;
  nameless_cancel.twin_id("arm0");
  nameless_cancel.cancel(true);
  bad_disturbances.push_back({nameless_cancel, "disturbance id"});
  bad_disturbances.push_back({disturbance("bad id!"), "disturbance id"});
  bad_disturbances.push_back({disturbance("kind"), "kind: must be joint_torque or ee_wrench, got 7"});
  bad_disturbances.back().first.kind(static_cast<msg::DisturbanceKind>(7));
  ASSERT_TRUE(disturbances.WaitForReaders(1, 3000ms));
  for (const auto& [d, needle] : bad_disturbances) {
    disturbances.Write(d);
    expect_rejected(needle);
    ++expected_disturbance_rejections;
    const std::int64_t before = client.last_state().step();
    client.Step(sim::Vector3(0.0, 0.3, 0.05));
    EXPECT_EQ(client.last_state().step(), before + 1);
  }

  // The counters add up, and nothing the twin published was non-finite.
  const std::int64_t last_step = client.Step(sim::Vector3::Zero()).step();
  // A status from after the last step (at most a status period later).
  ASSERT_TRUE(AwaitStatus(client, [&](const msg::ServiceStatus& s) { return s.step() >= last_step; }))
      << "no status of step " << last_step << "; the last is of step " << client.last_status().step();
  const msg::ServiceStatus& status = client.last_status();
  EXPECT_EQ(status.commands_rejected(), static_cast<std::uint64_t>(expected_command_rejections));
  EXPECT_EQ(status.resets_rejected(), static_cast<std::uint64_t>(expected_reset_rejections));
  EXPECT_EQ(status.disturbances_rejected(), static_cast<std::uint64_t>(expected_disturbance_rejections));
  EXPECT_EQ(status.active_disturbances(), 0u);
  int seen = 0;
  msg::JointState state;
  while (all_states.Take(&state)) {
    EXPECT_TRUE(AllFinite(state)) << "step " << state.step();
    ++seen;
  }
  EXPECT_GT(seen, 15);
  EXPECT_EQ(twin.Stop(SIGINT), 0) << twin.log();
}

// A client that missed the twin's answer (its state reader matched late, or
// the sample was lost) sends the same reset or command again: the twin
// answers with its state and changes nothing. The answers here are lost for
// certain: they are sent before this participant has a state reader.
TEST(TwinServiceTest, RepeatsAreAnsweredAndChangeNothing) {
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 79);
  Participant participant(79, "test");
  ResetWriter resets(participant);
  CommandWriter commands(participant);
  TwinStatuses statuses(participant, "arm0");
  const auto await = [&](const std::function<bool(const msg::ServiceStatus&)>& done) {
    return statuses.Await(std::chrono::steady_clock::now() + 10s, done);
  };
  ASSERT_TRUE(await([&](const msg::ServiceStatus&) {
    return resets.MatchedWithParticipantOf(*statuses.last_writer()) &&
           commands.MatchedWithParticipantOf(*statuses.last_writer());
  }));
  // Matched on this side does not mean matched on the twin's: like any
  // client, write again until the twin's status shows the input taken
  // (these repeats are repeats too, and count once).
  const auto until = [&](const std::function<void()>& write,
                         const std::function<bool(const msg::ServiceStatus&)>& done) {
    for (int i = 0; i < 50; ++i) {
      write();
      if (statuses.Await(std::chrono::steady_clock::now() + 200ms, done)) return true;
    }
    return false;
  };
  msg::EpisodeReset reset = MakeReset(5);
  reset.twin_id("arm0");
  ASSERT_TRUE(until([&] { resets.Write(reset); },
                    [](const msg::ServiceStatus& s) { return s.resets_accepted() == 1 && s.episode() == 5; }));
  const std::array<double, 3> torque{0.1, 0.4, -0.2};
  ASSERT_TRUE(until([&] { commands.Write(MakeCommand("arm0", 5, 0, torque)); },
                    [](const msg::ServiceStatus& s) { return s.commands_accepted() == 1 && s.step() == 1; }));

  // Now a reader: the repeat of the command for step 0 brings state 1.
  StateReader states(participant, std::string("arm0"));
  ASSERT_TRUE(await([&](const msg::ServiceStatus&) { return states.MatchedWithParticipantOf(*statuses.last_writer()); }));
  const auto next_state = [&](msg::JointState* state) {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < deadline) {
      if (states.Take(state)) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  };
  msg::JointState state;
  // The twin's state writer may match this reader a little after the reader
  // matched it: repeat until the answer comes, as a client does.
  bool answered = false;
  for (int i = 0; i < 50 && !answered; ++i) {
    commands.Write(MakeCommand("arm0", 5, 0, torque));
    answered = next_state(&state);
  }
  ASSERT_TRUE(answered) << twin.log();
  EXPECT_EQ(state.episode(), 5u);
  EXPECT_EQ(state.step(), 1);
  // It is the state the command produced: the same as a fresh twin's.
  sim::OdeTwin reference(sim::ArmModel{}, sim::TwinConfig{});
  reference.Reset(ToVector(reset.q0()), sim::Vector3::Zero());
  sim::TwinInput input;
  input.torque = ToVector(torque);
  EXPECT_EQ(ToVector(state.q()), reference.Step(input).q);

  // A repeat of the reset after the first command is a restart, not a
  // repeat; and one with another torque for step 0 is a stale command.
  commands.Write(MakeCommand("arm0", 5, 0, {0.0, 0.0, 0.0}));
  ASSERT_TRUE(await([](const msg::ServiceStatus& s) { return s.commands_rejected() == 1; }));
  EXPECT_NE(statuses.last()->last_rejection().to_string().find("stale"), std::string::npos)
      << statuses.last()->last_rejection().to_string();
  while (states.Take(&state)) {
  }
  resets.Write(reset);
  ASSERT_TRUE(next_state(&state));
  EXPECT_EQ(state.step(), 0);
  ASSERT_TRUE(await([](const msg::ServiceStatus& s) { return s.resets_accepted() == 2 && s.step() == 0; }));
  // Before any command of the new episode, the same reset is a repeat: the
  // twin answers with step 0 and counts no new reset.
  resets.Write(reset);
  ASSERT_TRUE(next_state(&state));
  EXPECT_EQ(state.step(), 0);
  commands.Write(MakeCommand("arm0", 5, 0, torque));
  ASSERT_TRUE(next_state(&state));
  EXPECT_EQ(state.step(), 1);
  ASSERT_TRUE(await([](const msg::ServiceStatus& s) { return s.commands_accepted() == 2 && s.step() == 1; }));
  EXPECT_EQ(statuses.last()->resets_accepted(), 2u);
  EXPECT_EQ(statuses.last()->commands_rejected(), 1u);
  EXPECT_EQ(statuses.last()->resets_rejected(), 0u);
  EXPECT_EQ(twin.Stop(SIGINT), 0) << twin.log();
}

TEST(TwinServiceTest, TwoTwinsInOneDomainDoNotSeeEachOthersCommands) {
  const std::string dir = TestDir();
  Process a = StartTwin(dir, 72, "armA");
  Process b = StartTwin(dir, 72, "armB");
  Participant participant(72, "test");
  TwinClient client_a(participant, "armA", 5s);
  TwinClient client_b(participant, "armB", 5s);
  client_a.WaitForTwin();
  client_b.WaitForTwin();
  client_a.Reset(MakeReset(1));
  client_b.Reset(MakeReset(1, sim::Vector3(0.5, 0.2, -0.4)));
  for (int k = 0; k < 30; ++k) client_a.Step(sim::Vector3(0.0, 0.4, 0.08));
  // B is where it was reset, at step 0, and answers its own command.
  const msg::JointState& b1 = client_b.Step(sim::Vector3::Zero());
  EXPECT_EQ(b1.step(), 1);
  EXPECT_NEAR(b1.q()[0], 0.5, 1e-3);
  EXPECT_EQ(client_a.last_state().step(), 30);
  // B's status from after that step: its one command accepted, and A's 30
  // (all sent before it) neither accepted nor rejected; A took all 30.
  ASSERT_TRUE(AwaitStatus(client_b, [](const msg::ServiceStatus& s) { return s.step() >= 1; }));
  EXPECT_EQ(client_b.last_status().step(), 1);
  EXPECT_EQ(client_b.last_status().commands_accepted(), 1u);
  EXPECT_EQ(client_b.last_status().commands_rejected(), 0u);
  ASSERT_TRUE(AwaitStatus(client_a, [](const msg::ServiceStatus& s) { return s.step() >= 30; }));
  EXPECT_EQ(client_a.last_status().commands_accepted(), 30u);
  EXPECT_EQ(client_a.last_status().commands_rejected(), 0u);
}

// A writer that evaluates no content filter on its side, as another
// vendor's: every sample goes to every reader, which filters on arrival.
eprosima::fastdds::dds::DataWriter* WriterFilteringNothing(Participant& participant,
                                                           eprosima::fastdds::dds::Topic* topic,
                                                           const std::string& profile) {
  eprosima::fastdds::dds::DataWriterQos qos;
  participant.publisher()->get_datawriter_qos_from_profile(profile, qos);
  qos.writer_resource_limits().reader_filters_allocation.maximum = 0;
  return participant.publisher()->create_datawriter(topic, qos);
}

// A flood of commands, resets and disturbances for other ids (ids that
// share a prefix with the twin's either way among them; valid samples that
// would step, reset or push the arm, and hostile ones that would be
// rejected), from armtwin's writers and from one that filters nothing on
// its side, between the twin's own steps: the twin takes its own alone. Its
// states are those of the twin in-process, bit for bit, and its status
// counts its own inputs and nothing else. The same with its content filter
// (the default) and without it (--no-content-filter: its own compare).
TEST(TwinServiceTest, AFloodForOtherIdsLeavesTheTwinToItsOwnInputs) {
  namespace dds = eprosima::fastdds::dds;
  const std::string dir = TestDir();
  for (const bool filtered : {true, false}) {
    SCOPED_TRACE(filtered ? "content filter" : "--no-content-filter");
    const std::string id = filtered ? "flood1" : "plain1";
    Process twin = StartTwin(dir, 70, id, filtered ? std::vector<std::string>{}
                                                   : std::vector<std::string>{"--no-content-filter"});
    Participant participant(70, "test");
    TwinClient client(participant, id, 10s);
    CommandWriter commands(participant);
    ResetWriter resets(participant);
    DisturbanceWriter disturbances(participant);
    dds::DataWriter* unfiltering =
        WriterFilteringNothing(participant, participant.GetTopic<msg::JointCommandPubSubType>(CommandTopic::kName),
                               CommandTopic::kWriterProfile);
    ASSERT_NE(unfiltering, nullptr);
    client.WaitForTwin();
    ASSERT_TRUE(commands.WaitForReaders(1, 10s));
    ASSERT_TRUE(resets.WaitForReaders(1, 10s));
    ASSERT_TRUE(disturbances.WaitForReaders(1, 10s));
    dds::PublicationMatchedStatus match;
    for (int i = 0; i < 1000 && match.current_count < 1; ++i) {
      unfiltering->get_publication_matched_status(match);
      std::this_thread::sleep_for(10ms);
    }
    ASSERT_GE(match.current_count, 1);

    const msg::EpisodeReset reset = MakeReset(1);
    client.Reset(reset);
    sim::OdeTwin local{sim::ArmModel(), sim::TwinConfig()};
    local.Reset(ToVector(reset.q0()), sim::Vector3::Zero());
    const std::vector<std::string> others = {id.substr(0, id.size() - 1), id + "0", "other"};
    constexpr int kSteps = 40;
    for (int k = 0; k < kSteps; ++k) {
      for (const std::string& other : others) {
        commands.Write(MakeCommand(other, 1, k, {0.0, 0.5, 0.0}));
        commands.Write(MakeCommand(other, 1, k, {kNaN, 0.0, 0.0}));
        msg::JointCommand raw = MakeCommand(other, 1, k, {0.0, -0.5, 0.2});
        ASSERT_EQ(unfiltering->write(&raw, dds::HANDLE_NIL), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
        if (k % 10 == 0) {
          msg::EpisodeReset foreign_reset = MakeReset(99, sim::Vector3(0.4, 0.1, -0.2));
          foreign_reset.twin_id(other);
          resets.Write(foreign_reset);
          msg::Disturbance push;
          push.twin_id(other);
          push.disturbance_id("push" + std::to_string(k));
          push.kind(msg::DISTURBANCE_JOINT_TORQUE);
          push.shape(msg::DISTURBANCE_CONSTANT);
          push.end_step(-1);
          push.values({0.0, 5.0, 0.0, 0.0, 0.0, 0.0});
          disturbances.Write(push);
          push.disturbance_id("absurd" + std::to_string(k));
          push.values({0.0, 1e9, 0.0, 0.0, 0.0, 0.0});
          disturbances.Write(push);
        }
      }
      const sim::Vector3 tau(0.0, 0.3, 0.05);
      sim::TwinInput input;
      input.torque = tau;
      const sim::TwinState& expected = local.Step(input);
      const msg::JointState& got = client.Step(tau);
      ASSERT_EQ(got.step(), k + 1);
      for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(got.q()[static_cast<std::size_t>(i)], expected.q(i)) << "step " << k;
        ASSERT_EQ(got.qd()[static_cast<std::size_t>(i)], expected.qd(i)) << "step " << k;
      }
    }
    // Its status after the last step and the next periodic one: its own
    // reset and steps, and not one input of the flood, accepted or not.
    ASSERT_TRUE(AwaitStatus(client, [](const msg::ServiceStatus& s) { return s.step() >= kSteps; }));
    std::this_thread::sleep_for(1200ms);
    AwaitStatus(client, [](const msg::ServiceStatus&) { return false; }, 100ms);
    const msg::ServiceStatus& s = client.last_status();
    EXPECT_EQ(s.episode(), 1u);
    EXPECT_EQ(s.step(), kSteps);
    EXPECT_EQ(s.commands_accepted(), static_cast<std::uint64_t>(kSteps));
    EXPECT_EQ(s.commands_rejected(), 0u);
    EXPECT_EQ(s.resets_accepted(), 1u);
    EXPECT_EQ(s.resets_rejected(), 0u);
    EXPECT_EQ(s.disturbances_accepted(), 0u);
    EXPECT_EQ(s.disturbances_rejected(), 0u);
    EXPECT_EQ(s.active_disturbances(), 0u);
    EXPECT_EQ(s.rejections(), 0u) << s.last_rejection().to_string();
  }
}

TEST(TwinServiceTest, ResetCarriesThePeriodAndTheDriftedModel) {
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 73);
  Participant participant(73, "test");
  TwinClient client(participant, "arm0", 5s);
  client.WaitForTwin();
  msg::EpisodeReset reset = MakeReset(3);
  reset.control_period(0.02);
  reset.use_model_options(true);
  reset.mass_scale({1.0, 1.2, 1.2});
  reset.viscous_friction({0.0, 0.001, 0.001});
  client.Reset(reset);
  sim::ArmModel model;
  model.mass_scale = sim::Vector3(1.0, 1.2, 1.2);
  model.viscous_friction = sim::Vector3(0.0, 0.001, 0.001);
  sim::TwinConfig config;
  config.control_period = 0.02;
  sim::OdeTwin local(model, config);
  local.Reset(ToVector(reset.q0()), sim::Vector3::Zero());
  for (int k = 0; k < 20; ++k) {
    const sim::Vector3 tau(0.0, 0.3, 0.06);
    sim::TwinInput input;
    input.torque = tau;
    const sim::TwinState& expected = local.Step(input);
    const msg::JointState& got = client.Step(tau);
    EXPECT_DOUBLE_EQ(got.t(), expected.t);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(got.q()[static_cast<std::size_t>(i)], expected.q(i)) << "step " << k;
      EXPECT_EQ(got.qd()[static_cast<std::size_t>(i)], expected.qd(i)) << "step " << k;
    }
  }
}

// A writer of raw bytes under armtwin's type names: what a buggy or
// hostile participant of any vendor can put on the wire.
struct RawSample {
  std::vector<unsigned char> bytes;
};
class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = 4096;
    m_isGetKeyDefined = true;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* raw = static_cast<RawSample*>(data);
    std::memcpy(payload->data, raw->bytes.data(), raw->bytes.size());
    payload->length = static_cast<std::uint32_t>(raw->bytes.size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool) override {
    std::memset(handle->value, 0, 16);
    handle->value[0] = 7;
    return true;
  }
};

// Samples that Fast CDR cannot read (an encapsulation it does not know, a
// boolean byte of 2) used to end twin_service on the spot (BadParamException
// escaping the generated deserialize, exit 134): each is dropped now, and
// the twin serves a client after them. Found by fuzz/twin_samples_fuzzer.cc.
TEST(TwinServiceTest, SamplesFastCdrCannotReadAreDropped) {
  namespace dds = eprosima::fastdds::dds;
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 140);
  ASSERT_EQ(armtwin::testing::WaitForTwin(dir, 140), 0) << twin.log();
  dds::DomainParticipant* raw = dds::DomainParticipantFactory::get_instance()->create_participant(
      140, dds::PARTICIPANT_QOS_DEFAULT);
  ASSERT_NE(raw, nullptr);
  dds::Publisher* publisher = raw->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  // A string "arm0" behind a header whose first byte is not 0, then a
  // valid little-endian header with the same bytes and a boolean of 2.
  const std::vector<std::vector<unsigned char>> payloads = {
      {0x01, 0x01, 0x00, 0x00, 5, 0, 0, 0, 'a', 'r', 'm', '0', 0, 0, 0, 0},
      {0x00, 0x01, 0x00, 0x00, 5, 0, 0, 0, 'a', 'r', 'm', '0', 0, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2}};
  for (const auto& [topic_name, type_name] : std::vector<std::pair<std::string, std::string>>{
           {"armtwin/reset", "armtwin::msg::EpisodeReset"},
           {"armtwin/command", "armtwin::msg::JointCommand"},
           {"armtwin/disturbance", "armtwin::msg::Disturbance"}}) {
    dds::TypeSupport type(new RawType(type_name));
    type.register_type(raw);
    dds::Topic* topic = raw->create_topic(topic_name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    ASSERT_NE(topic, nullptr) << topic_name;
    dds::DataWriterQos qos = dds::DATAWRITER_QOS_DEFAULT;
    qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    dds::DataWriter* writer = publisher->create_datawriter(topic, qos);
    ASSERT_NE(writer, nullptr) << topic_name;
    for (int i = 0; i < 100; ++i) {
      dds::PublicationMatchedStatus matched;
      writer->get_publication_matched_status(matched);
      if (matched.current_count > 0) break;
      std::this_thread::sleep_for(50ms);
    }
    for (const auto& bytes : payloads) {
      RawSample sample{bytes};
      for (int i = 0; i < 5; ++i) writer->write(&sample);
    }
  }
  std::this_thread::sleep_for(1s);
  raw->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(raw);
  EXPECT_TRUE(twin.running()) << twin.log();
  // And it serves a client as before.
  Participant participant(140, "test");
  TwinClient client(participant, "arm0", 5s);
  client.WaitForTwin();
  const msg::JointState& s0 = client.Reset(MakeReset(1));
  EXPECT_EQ(s0.step(), 0);
  EXPECT_EQ(client.Step(sim::Vector3(0.0, 0.2, 0.0)).step(), 1);
  EXPECT_TRUE(twin.running()) << twin.log();
}

// A reset's period too short to count in used to pass, and the realtime
// loop then spun on it for good (100 % CPU, deaf to SIGTERM): refused now,
// by name, and the twin runs on and stops when told.
TEST(TwinServiceTest, ARealtimeResetTooShortToCountInIsRefused) {
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 138, "arm0", {"--mode", "realtime"});
  Participant participant(138, "test");
  TwinClient client(participant, "arm0", 5s);
  StateReader states(participant);
  client.WaitForTwin();
  std::uint64_t rejections = client.last_status().rejections();
  msg::EpisodeReset reset = MakeReset(1);
  reset.twin_id("arm0");
  reset.control_period(1e-10);
  std::optional<msg::ServiceStatus> status;
  for (int i = 0; i < 150 && !status; ++i) {
    client.SendRaw(reset);
    status = client.WaitForRejection(rejections, 20ms);
  }
  ASSERT_TRUE(status.has_value()) << twin.log();
  EXPECT_NE(status->last_rejection().to_string().find("control_period"), std::string::npos) << status->last_rejection().to_string();
  EXPECT_EQ(status->resets_accepted(), 0u);
  // Still on the clock: new states keep coming.
  msg::JointState s;
  while (states.Take(&s)) {
  }
  int fresh = 0;
  for (int i = 0; i < 100 && fresh < 10; ++i, std::this_thread::sleep_for(10ms)) {
    while (states.Take(&s)) ++fresh;
  }
  EXPECT_GE(fresh, 10) << twin.log();
  EXPECT_EQ(twin.Stop(SIGTERM, 3000ms), 0) << twin.log();
}

// Realtime mode, as behaviour (its rate and jitter are dds_bench's to
// measure): it advances on its own, step after step, holds the last
// command, and counts the deadlines it misses in its status.
TEST(TwinServiceTest, RealtimeModeRunsOnTheClockAndHoldsTheCommand) {
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 74, "arm0", {"--mode", "realtime"});
  Participant participant(74, "test");
  StateReader states(participant);
  StatusReader statuses(participant);
  CommandWriter commands(participant);
  ASSERT_TRUE(commands.WaitForReaders(1, 30000ms));
  // Hold a torque that keeps the arm up where it starts hanging. The
  // twin's command reader is best effort and may match this writer after
  // this side has matched it, so the command is written, as a client must,
  // until a state shows it applied; never again after that.
  const msg::JointCommand hold = MakeCommand("arm0", 0, 0, {0.0, 0.2, 0.0});
  // Takes states as they come (the reader keeps only the last 64) until
  // `done`, or 30 s, calling `each_wait` every 10 ms; the states taken.
  auto take_states = [&](auto done, auto each_wait) {
    std::vector<msg::JointState> got;
    msg::JointState s;
    const auto deadline = std::chrono::steady_clock::now() + 30000ms;
    while (!done(got) && std::chrono::steady_clock::now() < deadline) {
      each_wait();
      std::this_thread::sleep_for(10ms);
      while (states.Take(&s)) got.push_back(s);
    }
    return got;
  };
  const auto nothing = [] {};
  // The command arrives (before it, the twin holds zero torque).
  const auto before = take_states(
      [](const std::vector<msg::JointState>& got) { return !got.empty() && got.back().applied_torque()[1] == 0.2; },
      [&] { commands.Write(hold); });
  ASSERT_FALSE(before.empty()) << "no state from the realtime twin";
  ASSERT_EQ(before.back().applied_torque()[1], 0.2) << "the command never took effect";
  // Then 100 more periods, with no further command.
  const auto held = take_states([](const std::vector<msg::JointState>& got) { return got.size() >= 100; }, nothing);
  ASSERT_GE(held.size(), 100u);
  EXPECT_GT(held.front().step(), before.back().step());
  for (std::size_t k = 0; k < held.size(); ++k) {
    if (k > 0) {
      EXPECT_GE(held[k].step(), held[k - 1].step() + 1) << k;
    }
    EXPECT_EQ(held[k].mode(), msg::TWIN_MODE_REALTIME) << k;
    EXPECT_DOUBLE_EQ(held[k].applied_torque()[1], 0.2) << "step " << held[k].step();
  }
  // Paused for longer than a period, it misses deadlines, counts them in
  // its status and runs on.
  msg::ServiceStatus status;
  std::uint64_t missed = 0;
  while (statuses.Take(&status)) missed = status.missed_deadlines();
  twin.Signal(SIGSTOP);
  std::this_thread::sleep_for(300ms);  // the pause itself, not a wait for anything
  twin.Signal(SIGCONT);
  bool counted = false;
  for (const auto deadline = std::chrono::steady_clock::now() + 30000ms;
       !counted && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(10ms);
    while (statuses.Take(&status)) {
      EXPECT_EQ(status.mode(), msg::TWIN_MODE_REALTIME);
      EXPECT_GE(status.missed_deadlines(), missed) << "the count went down";
      counted = counted || status.missed_deadlines() > missed;
      missed = status.missed_deadlines();
    }
  }
  EXPECT_TRUE(counted) << "a 300 ms pause of a 10 ms loop missed no deadline; the count is " << missed;
  const std::int64_t paused_at = held.back().step();
  const auto after = take_states(
      [&](const std::vector<msg::JointState>& got) { return !got.empty() && got.back().step() > paused_at + 10; },
      nothing);
  ASSERT_FALSE(after.empty());
  EXPECT_GT(after.back().step(), paused_at + 10);
  EXPECT_DOUBLE_EQ(after.back().applied_torque()[1], 0.2);
  EXPECT_EQ(twin.Stop(SIGTERM), 0);
}

// An idle realtime twin is healthy: with nobody driving it, no period is
// stale (the issue: 21641 stale periods of a twin nobody drove, shown
// degraded). A command makes its episode driven, and each later period
// without a fresher one stale, for a second of periods; then it is idle
// again and the count stops.
TEST(TwinServiceTest, OnlyADrivenRealtimeEpisodeCountsStalePeriods) {
  const std::string dir = TestDir();
  Process twin = StartTwin(dir, 151, "arm0", {"--mode", "realtime"});
  Participant participant(151, "test");
  StateReader states(participant);
  StatusReader statuses(participant);
  CommandWriter commands(participant);
  ASSERT_TRUE(commands.WaitForReaders(1, 30000ms));
  // The latest status once the twin is `periods` steps past `from`.
  msg::ServiceStatus status;
  auto status_after = [&](std::int64_t periods) {
    std::int64_t from = -1;
    for (const auto deadline = std::chrono::steady_clock::now() + 60000ms;
         std::chrono::steady_clock::now() < deadline;) {
      std::this_thread::sleep_for(20ms);
      while (statuses.Take(&status)) {
        if (from < 0) from = status.step();
      }
      if (from >= 0 && status.step() >= from + periods) return true;
    }
    return false;
  };
  ASSERT_TRUE(status_after(150)) << twin.log();
  EXPECT_EQ(status.stale_periods(), 0u) << "periods nobody drove were counted stale";
  EXPECT_EQ(status.health(), msg::HEALTH_OK);
  // One command, answering the latest state, until a state shows it applied.
  msg::JointState state;
  std::int64_t applied_at = -1;
  for (const auto deadline = std::chrono::steady_clock::now() + 30000ms;
       applied_at < 0 && std::chrono::steady_clock::now() < deadline;) {
    std::int64_t latest = -1;
    while (states.Take(&state)) {
      if (state.applied_torque()[1] == 0.2) applied_at = state.step();
      latest = state.step();
    }
    if (latest >= 0 && applied_at < 0) commands.Write(MakeCommand("arm0", 0, latest, {0.0, 0.2, 0.0}));
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_GE(applied_at, 0) << "the command never took effect";
  // Two seconds of periods later (100 Hz): the second after it counted,
  // about 100, the one after that nothing.
  ASSERT_TRUE(status_after(200)) << twin.log();
  const std::uint64_t stale = status.stale_periods();
  EXPECT_GE(stale, 50u);
  EXPECT_LE(stale, 120u);
  ASSERT_TRUE(status_after(100)) << twin.log();
  EXPECT_EQ(status.stale_periods(), stale) << "an idle twin went on counting";
  EXPECT_EQ(twin.Stop(SIGTERM), 0);
}

// Two twin_services under one id cannot be told apart by any client. A
// second one refuses to start, and the first serves on; a twin that hears
// another's status under its id (one that slipped through: started at the
// same moment, or across a healed partition) says so in its health, and a
// client names the conflict, not a restart. Domain 153.
TEST(TwinServiceTest, TwoTwinsUnderOneIdAreRefusedAndNamed) {
  const std::string dir = TestDir();
  Process first = StartTwin(dir, 153);
  ASSERT_EQ(testing::WaitForTwin(dir, 153), 0) << first.log();
  Process second("twin_service", {"--twin", "arm0", "--domain", "153"}, dir + "/second.log");
  ASSERT_TRUE(second.WaitExit(30000ms)) << second.log();
  EXPECT_EQ(second.exit_code(), 1) << second.log();
  EXPECT_NE(second.log().find("another twin_service already serves twin 'arm0' on DDS domain 153 (participant "
                              "'twin_service:arm0')"),
            std::string::npos)
      << second.log();
  // The first serves on, healthy.
  Participant participant(153, "test");
  TwinClient client(participant, "arm0", 30s);
  EXPECT_EQ(client.WaitForTwin().health(), msg::HEALTH_OK);
  client.Reset(MakeReset(1));
  client.Step(sim::Vector3::Zero());

  // Another participant's status as twin_service for arm0: the twin's
  // health turns to an error naming it, and the client names the conflict.
  StatusWriter impostor(participant);
  msg::ServiceStatus fake;
  fake.twin_id("arm0");
  fake.service(kTwinServiceName);
  impostor.Write(fake);
  std::optional<testing::TwinStatus> status;
  std::string out;
  for (const auto deadline = std::chrono::steady_clock::now() + 30s; std::chrono::steady_clock::now() < deadline;) {
    ASSERT_EQ(testing::WaitForTwin(dir, 153, "arm0", 0, 30.0, &status, &out), 0) << out;
    if (out.find("publishes as twin 'arm0'") != std::string::npos) break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_NE(out.find("error"), std::string::npos) << out;
  EXPECT_NE(out.find("another twin_service (participant 'test') publishes as twin 'arm0'"), std::string::npos) << out;
  EXPECT_EQ(testing::RunTool("twinctl", {"list", "--domain", "153"}, dir + "/list.log", &out), 0) << out;
  EXPECT_NE(out.find("2 twin_services answer as twin 'arm0' on DDS domain 153"), std::string::npos) << out;
  try {
    client.Step(sim::Vector3::Zero());
    ADD_FAILURE() << "a step went on beside another twin under its id";
  } catch (const TwinUnavailable& e) {
    EXPECT_NE(std::string(e.what()).find("two twin_services answer as twin 'arm0' on DDS domain 153"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(first.Stop(SIGTERM), 0) << first.log();
}

// SIGINT and SIGTERM end it by itself with exit 0 (not killed: Stop sends
// SIGKILL only after its grace, and reports 137 then).
TEST(TwinServiceTest, SignalsEndItCleanly) {
  const std::string dir = TestDir();
  for (int signal : {SIGINT, SIGTERM}) {
    Process twin = StartTwin(dir, 75);
    {
      Participant participant(75, "test");
      TwinClient client(participant, "arm0", 30s);
      const msg::ServiceStatus status = client.WaitForTwin();
      EXPECT_EQ(status.twin_id().to_string(), "arm0");
      EXPECT_EQ(status.mode(), msg::TWIN_MODE_LOCKSTEP);
    }
    EXPECT_EQ(twin.Stop(signal, 10000ms), 0) << twin.log();
  }
}

TEST(TwinServiceTest, BadConfigOrOptionsStopItWithAClearMessage) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/bad.yaml") << "arm:\n  link_mass: [0.1, 0, 0.1]\n";
  std::string out;
  EXPECT_EQ(armtwin::testing::RunTool("twin_service", {"--domain", "76", "--config", dir + "/bad.yaml"},
                                      dir + "/bad.log", &out),
            1);
  EXPECT_NE(out.find("arm.link_mass[1]"), std::string::npos) << out;
  EXPECT_NE(armtwin::testing::RunTool("twin_service", {"--domain", "76", "--twin", "no spaces"},
                                      dir + "/id.log", &out),
            0);
  EXPECT_NE(out.find("--twin"), std::string::npos) << out;
  EXPECT_NE(armtwin::testing::RunTool("twin_service", {"--domain", "500"}, dir + "/domain.log", &out), 0);
  EXPECT_NE(out.find("domain"), std::string::npos) << out;
}

TEST(TwinServiceTest, HonoursFastrtpsDefaultProfilesFile) {
  const std::string dir = TestDir();
  const std::string custom = dir + "/my_qos.xml";
  std::ofstream(custom) << armtwin::testing::ReadText(armtwin::testing::BinDir() + "/../share/armtwin/armtwin_qos.xml");
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", custom.c_str(), 1);
  {
    Process twin = StartTwin(dir, 77);
    Participant participant(77, "test");
    TwinClient client(participant, "arm0", 5s);
    client.WaitForTwin();
    EXPECT_EQ(twin.Stop(SIGINT), 0);
    EXPECT_NE(twin.log().find("QoS profiles " + custom), std::string::npos) << twin.log();
  }
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", (dir + "/missing.xml").c_str(), 1);
  std::string out;
  EXPECT_EQ(armtwin::testing::RunTool("twin_service", {"--domain", "77"}, dir + "/missing.log", &out), 1);
  EXPECT_NE(out.find("missing.xml"), std::string::npos) << out;
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
}

}  // namespace
}  // namespace armtwin::services
