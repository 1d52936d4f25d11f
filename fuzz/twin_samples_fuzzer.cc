// What twin_service takes from the wire, as it takes it: a stream of
// serialized samples (CDR with the 4-byte encapsulation header, the bytes of
// an RTPS DATA submessage's payload) of the three topics the twin reads,
// each through the twin-id content filter, Fast DDS's deserialization of
// the generated type, and then the checks and the session calls of
// services/twin_service/twin_server.cc (DrainCommands, ApplyReset,
// DrainDisturbances) on one sim::TwinSession, twin "arm0", in order. The
// twin's answers are built as it builds them (ToStateMessage) and must be
// finite, as twin_server.cc relies on.
//
// Input: records of one byte (the topic: 0 command, 1 reset, 2 disturbance,
// modulo 3), a little-endian u16 length, then that many payload bytes (or
// what is left). fuzz_seeds writes valid streams.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include <fastcdr/exceptions/BadParamException.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "fuzz/fuzz_util.h"
#include "idl/armtwinPubSubTypes.h"
#include "services/protocol/convert.h"
#include "services/protocol/twin_filter.h"
#include "sim/id.h"
#include "sim/twin_session.h"

namespace armtwin::fuzz {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

constexpr char kTwin[] = "arm0";
// Bounds the work one input can ask for (each command integrates a period).
constexpr int kMaxRecords = 64;

// The twin_service state this harness keeps besides the session.
struct Twin {
  sim::TwinSession session{sim::ArmModel{}, sim::TwinConfig{}};
  msg::TwinMode mode = msg::TWIN_MODE_LOCKSTEP;
  sim::Vector3 held_torque = sim::Vector3::Zero();
};

// Deserializes `size` bytes as Fast DDS does on a reader: into a payload of
// exactly that size (so that ASan sees any read past it). False: dropped.
//
// Known and not fixed here (docs/testing.md, "Fuzzing"): the generated
// deserialize catches only Fast CDR's NotEnoughMemoryException, and Fast
// DDS 2.9 catches nothing around it, so a BadParamException (a first byte
// that is not 0, an unknown encapsulation kind, a boolean byte other than 0
// or 1) escapes into twin_service's take, or std::terminate()s Fast DDS's
// receive thread where it computes a key. This harness drops such a sample,
// as the DDS layer should, and goes on; any other exception is a finding.
template <typename PubSubType, typename T>
bool Deserialize(const std::uint8_t* data, std::size_t size, T* sample) {
  SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  PubSubType type;
  bool ok = false;
  const bool returned = Accepts<eprosima::fastcdr::exception::BadParamException>(
      "the generated deserialize", [&] { ok = type.deserialize(&payload, sample); });
  return returned && ok;
}

// The state the twin would publish after an accepted step or reset.
void Publish(const Twin& twin) {
  const sim::TwinState& s = twin.session.state();
  const msg::JointState state = services::ToStateMessage(
      kTwin, twin.session.episode(), s, sim::JointLimitViolation(twin.session.model(), s).has_value(), twin.mode);
  Check(services::AllFinite(state), "a published state is finite (the twin restores a diverged one)");
  msg::JointStatePubSubType type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<msg::JointState*>(&state))());
  Check(type.serialize(const_cast<msg::JointState*>(&state), &payload), "a state serializes");
}

void Step(Twin& twin, const sim::Vector3& torque) {
  // twin_server.cc's Step: any exception is a rejection, the twin serves on.
  bool stepped = false;
  try {
    twin.session.Step(torque);
    stepped = true;
  } catch (const std::exception&) {
  }
  if (stepped) Publish(twin);
}

void Command(Twin& twin, const msg::JointCommand& command) {
  if (command.twin_id().to_string() != kTwin) return;
  const bool lockstep = twin.mode == msg::TWIN_MODE_LOCKSTEP;
  const sim::Vector3 torque = services::ToVector(command.torque());
  const bool ok = Accepts<std::invalid_argument>("the command checks", [&] {
    twin.session.CheckTorque(torque);
    if (lockstep) twin.session.CheckLockstepOrder(command.episode(), command.step());
  });
  if (!ok) return;
  if (lockstep) {
    Step(twin, torque);
  } else {
    // Realtime holds it; the next period (here: now) integrates it.
    twin.held_torque = torque;
    Step(twin, twin.held_torque);
  }
}

void Reset(Twin& twin, const msg::EpisodeReset& reset) {
  if (reset.twin_id().to_string() != kTwin) return;
  // ApplyReset's checks, in its order.
  if (reset.mode() != msg::TWIN_MODE_LOCKSTEP && reset.mode() != msg::TWIN_MODE_REALTIME) return;
  sim::EpisodeStart start;
  start.episode = reset.episode();
  start.q0 = services::ToVector(reset.q0());
  start.qd0 = services::ToVector(reset.qd0());
  start.undisturbed = reset.undisturbed();
  start.undisturbed_except.assign(reset.undisturbed_except().begin(), reset.undisturbed_except().end());
  start.control_period = reset.control_period();
  if (!reset.use_model_options()) {
    const auto zero = [](const std::array<double, 3>& a) { return a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0; };
    if (!zero(reset.mass_scale()) || !zero(reset.viscous_friction())) return;
  } else {
    start.model_options =
        sim::ModelOptions{services::ToVector(reset.mass_scale()), services::ToVector(reset.viscous_friction())};
  }
  if (reset.use_command_delay()) {
    start.command_delay = reset.command_delay();
  } else if (reset.command_delay() != 0.0) {
    return;
  }
  if (!Accepts<std::invalid_argument>("TwinSession::Reset", [&] { twin.session.Reset(start); })) return;
  twin.mode = reset.mode();
  twin.held_torque.setZero();
  Publish(twin);
}

void Disturb(Twin& twin, const msg::Disturbance& d, std::int64_t stamp) {
  if (d.twin_id().to_string() != kTwin) return;
  const std::string id = d.disturbance_id().to_string();
  sim::TwinSession& session = twin.session;
  if (d.cancel()) {
    const bool ok = Accepts<std::invalid_argument>("the cancel checks", [&] {
      sim::CheckId(id, "disturbance id", true);
      services::CheckCancel(d);
    });
    if (!ok) return;
    if (id == "*") {
      session.CancelAllBefore(stamp);
    } else {
      session.Cancel(id);
    }
    return;
  }
  if (session.CancelledBefore(stamp)) return;
  Accepts<std::invalid_argument>("the disturbance checks", [&] {
    sim::CheckId(id, "disturbance id");
    const sim::DisturbanceProfile profile = services::ToProfile(
        d, session.state().step, session.config().control_period, session.model().max_disturbance);
    session.Hold(id, profile, d.now(), stamp);
  });
}

}  // namespace
}  // namespace armtwin::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace armtwin;
  using namespace armtwin::fuzz;
  Twin twin;
  std::size_t at = 0;
  for (int record = 0; record < kMaxRecords && at + 3 <= size; ++record) {
    const int topic = data[at] % 3;
    std::size_t length = static_cast<std::size_t>(data[at + 1]) | static_cast<std::size_t>(data[at + 2]) << 8;
    at += 3;
    length = std::min(length, size - at);
    const std::uint8_t* payload = data + at;
    at += length;
    // The content filter, on the writer's side or on arrival: a sample it
    // passes over never reaches the reader.
    if (!services::SampleMayBeForTwin(payload, static_cast<std::uint32_t>(length), kTwin)) continue;
    switch (topic) {
      case 0: {
        msg::JointCommand command;
        if (Deserialize<msg::JointCommandPubSubType>(payload, length, &command)) Command(twin, command);
        break;
      }
      case 1: {
        msg::EpisodeReset reset;
        if (Deserialize<msg::EpisodeResetPubSubType>(payload, length, &reset)) Reset(twin, reset);
        break;
      }
      default: {
        msg::Disturbance disturbance;
        // Source timestamps, increasing as the records come.
        if (Deserialize<msg::DisturbancePubSubType>(payload, length, &disturbance)) {
          Disturb(twin, disturbance, record + 1);
        }
        break;
      }
    }
  }
  return 0;
}
