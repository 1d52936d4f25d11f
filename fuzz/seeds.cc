// Writes the seed corpus of fuzz_twin_samples: streams of samples serialized
// as a Fast DDS writer serializes them, in the harness's records (topic byte,
// u16 length, payload). Valid episodes, disturbances of every shape, a
// drifted reset with a command delay, realtime, and a hostile stream of
// well-formed but refused samples.
//
//   fuzz_seeds DIR     # fuzz/corpus/twin_samples

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "idl/armtwinPubSubTypes.h"
#include "services/protocol/convert.h"
#include "sim/twin.h"

namespace armtwin::fuzz {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

constexpr char kTwin[] = "arm0";

class Stream {
 public:
  template <typename PubSubType, typename T>
  Stream& Add(int topic, const T& sample) {
    PubSubType type;
    T copy = sample;
    SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
    if (!type.serialize(&copy, &payload)) {
      std::fprintf(stderr, "fuzz_seeds: a sample did not serialize\n");
      std::exit(1);
    }
    bytes_.push_back(static_cast<char>(topic));
    bytes_.push_back(static_cast<char>(payload.length & 0xff));
    bytes_.push_back(static_cast<char>(payload.length >> 8));
    bytes_.append(reinterpret_cast<const char*>(payload.data), payload.length);
    return *this;
  }
  Stream& Command(std::uint32_t episode, std::int64_t step, std::array<double, 3> torque = {0.1, -0.2, 0.05},
                  const char* twin = kTwin) {
    msg::JointCommand c;
    c.twin_id(twin);
    c.episode(episode);
    c.step(step);
    c.torque(torque);
    return Add<msg::JointCommandPubSubType>(0, c);
  }
  Stream& Reset(const msg::EpisodeReset& r) { return Add<msg::EpisodeResetPubSubType>(1, r); }
  Stream& Disturb(const msg::Disturbance& d) { return Add<msg::DisturbancePubSubType>(2, d); }
  void Save(const std::string& path) const {
    std::ofstream out(path, std::ios::binary);
    out << bytes_;
    if (!out) {
      std::fprintf(stderr, "fuzz_seeds: cannot write %s\n", path.c_str());
      std::exit(1);
    }
  }

 private:
  std::string bytes_;
};

msg::EpisodeReset ResetOf(std::uint32_t episode, msg::TwinMode mode = msg::TWIN_MODE_LOCKSTEP) {
  msg::EpisodeReset r;
  r.twin_id(kTwin);
  r.episode(episode);
  r.q0(services::ToArray(sim::HangingPose()));
  r.mode(mode);
  return r;
}

msg::Disturbance Request(const sim::DisturbanceRequest& request) {
  return services::ToDisturbanceMessage(kTwin, request);
}

msg::Disturbance Cancel(const std::string& id) {
  msg::Disturbance d;
  d.twin_id(kTwin);
  d.disturbance_id(id);
  d.cancel(true);
  return d;
}

}  // namespace
}  // namespace armtwin::fuzz

int main(int argc, char** argv) {
  using namespace armtwin;
  using namespace armtwin::fuzz;
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];

  Stream lockstep;
  lockstep.Reset(ResetOf(1));
  for (int k = 0; k < 5; ++k) lockstep.Command(1, k);
  lockstep.Save(dir + "/lockstep_episode");

  sim::DisturbanceRequest constant;
  constant.id = "load";
  constant.values = {0.1, 0.0, -0.05};
  sim::DisturbanceRequest sine;
  sine.id = "wobble";
  sine.kind = sim::DisturbanceTarget::kEndEffectorWrench;
  sine.shape = sim::DisturbanceShape::kSine;
  sine.values = {0.0, 0.0, 0.5, 0.0, 0.0, 0.0};
  sine.frequency = 0.5;
  sine.phase = 0.25;
  sim::DisturbanceRequest hold;
  hold.id = "gusts";
  hold.shape = sim::DisturbanceShape::kRandomHold;
  hold.values = {0.05, 0.05, 0.05};
  hold.seed = 7;
  hold.hold_steps = 3;
  sim::DisturbanceRequest random;
  random.id = "noise";
  random.shape = sim::DisturbanceShape::kRandom;
  random.values = {0.02, 0.02, 0.02};
  random.seed = 11;
  sim::DisturbanceRequest impulse;
  impulse.id = "kick";
  impulse.kind = sim::DisturbanceTarget::kEndEffectorWrench;
  impulse.values = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  impulse.start_step = 1;
  impulse.end_step = 3;
  sim::DisturbanceRequest push;
  push.id = "push";
  push.now = true;
  push.duration = 0.03;
  push.values = {0.0, 0.2, 0.0};

  Stream disturbed;
  disturbed.Reset(ResetOf(2));
  for (const sim::DisturbanceRequest* r : {&constant, &sine, &hold, &random, &impulse, &push}) {
    disturbed.Disturb(Request(*r));
  }
  for (int k = 0; k < 4; ++k) disturbed.Command(2, k);
  disturbed.Disturb(Cancel("load")).Command(2, 4).Disturb(Cancel("*")).Command(2, 5);
  disturbed.Save(dir + "/disturbances");

  msg::EpisodeReset drifted = ResetOf(3);
  drifted.q0({0.3, -1.2, 0.4});
  drifted.qd0({0.1, 0.0, -0.1});
  drifted.control_period(0.005);
  drifted.use_model_options(true);
  drifted.mass_scale({1.2, 0.9, 1.1});
  drifted.viscous_friction({0.01, 0.02, 0.0});
  drifted.use_command_delay(true);
  drifted.command_delay(0.0025);
  drifted.undisturbed(true);
  Stream drift;
  drift.Reset(drifted);
  for (int k = 0; k < 4; ++k) drift.Command(3, k, {0.5, 1.0, -0.5});
  drift.Save(dir + "/drifted_delayed");

  // Calm but for a learner's own loads: one held before the reset, one after.
  msg::EpisodeReset calm_but = ResetOf(9);
  calm_but.undisturbed(true);
  calm_but.undisturbed_except({"load", "later"});
  Stream own;
  own.Disturb(Request(constant)).Reset(calm_but);
  sim::DisturbanceRequest later = sine;
  later.id = "later";
  own.Command(9, 0).Disturb(Request(later)).Command(9, 1).Command(9, 2);
  own.Save(dir + "/calm_but_own_loads");

  Stream realtime;
  realtime.Reset(ResetOf(4, msg::TWIN_MODE_REALTIME));
  for (int k = 0; k < 4; ++k) realtime.Command(99, 7 * k, {0.0, 0.3, 0.0});
  realtime.Reset(ResetOf(5));
  realtime.Command(5, 0);
  realtime.Save(dir + "/realtime_then_lockstep");

  // Well-formed, each refused by a rule, with a valid command after each.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Stream hostile;
  hostile.Command(6, 0);  // before any reset
  hostile.Reset(ResetOf(6));
  hostile.Command(6, 0, {nan, 0.0, 0.0}).Command(6, 0);
  hostile.Command(6, 0, {100.0, 0.0, 0.0}).Command(6, 1);
  hostile.Command(6, 5).Command(7, 2).Command(6, 2, {0.1, 0.1, 0.1}, "arm1").Command(6, 2);
  msg::EpisodeReset bad_pose = ResetOf(7);
  bad_pose.q0({0.0, 9.0, 0.0});
  hostile.Reset(bad_pose);
  msg::EpisodeReset stray = ResetOf(7);
  stray.mass_scale({2.0, 2.0, 2.0});  // without use_model_options
  hostile.Reset(stray);
  sim::DisturbanceRequest absurd = constant;
  absurd.id = "absurd";
  absurd.values = {1e6, 0.0, 0.0};
  hostile.Disturb(Request(absurd));
  sim::DisturbanceRequest window = impulse;
  window.id = "window";
  window.start_step = 5;
  window.end_step = 2;
  hostile.Disturb(Request(window));
  msg::Disturbance busy_cancel = Cancel("load");
  busy_cancel.seed(3);
  hostile.Disturb(busy_cancel).Disturb(Cancel("bad id!"));
  hostile.Command(6, 3);
  hostile.Save(dir + "/hostile");

  // One sample alone, of each topic.
  Stream().Reset(ResetOf(8)).Save(dir + "/reset_alone");
  Stream().Command(8, 0).Save(dir + "/command_alone");
  Stream().Disturb(Request(sine)).Save(dir + "/disturbance_alone");
  return 0;
}
