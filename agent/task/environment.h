#pragma once

/// @file
/// The learner's window on the world: reset the arm, apply a torque for one
/// control period, read the state. Two implementations: the in-process
/// twin (here) and the DDS twin client (services/protocol/dds_environment.h).
/// The same seed and inputs give the same states through either, bit for
/// bit, because both end in the same sim::TwinSession.

#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/arm_model.h"
#include "sim/scenario.h"
#include "sim/trajectory.h"
#include "sim/twin.h"
#include "sim/twin_session.h"
#include "sim/types.h"

namespace armtwin::agent {

/// What an episode starts with (sim/twin_session.h): its id, the initial
/// state, the undisturbed flag, and the model options of a drifted twin.
using EpisodeStart = sim::EpisodeStart;

/// A disturbance a twin reported holding.
struct HeldLoad {
  std::string id;
  sim::DisturbanceProfile profile;
  /// Who published it, by its participant's name; "" in-process, or when
  /// the twin did not know.
  std::string publisher;
};

/// The environment's twin stopped answering (over DDS: no state within the
/// timeout). Whatever the learner was doing with it is unfinished; the
/// twin may come back (Environment::Reconnect).
class EnvironmentLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An arm to act on, one control period at a time.
class Environment {
 public:
  virtual ~Environment() = default;
  /// Starts an episode; returns the state at step 0.
  virtual sim::TwinState Reset(const EpisodeStart& start) = 0;
  /// Applies `torque` (N·m, saturated by the twin) for one control period
  /// and returns the state after it: Send then Receive.
  sim::TwinState Step(const sim::Vector3& torque) {
    Send(torque);
    return Receive();
  }

  /// The two halves of Step, so that a learner can do work that does not
  /// need the new state (its gradient updates) while the twin integrates and
  /// the state travels: over DDS this hides the round trip behind the update.
  /// Exactly one Receive follows each Send.
  virtual void Send(const sim::Vector3& torque) = 0;
  virtual sim::TwinState Receive() = 0;
  /// A twin on the wall clock (realtime, deploy): true when a state newer
  /// than the one Receive last gave has already arrived, so that a command
  /// for that one would answer an old state; then the caller may Receive
  /// without a Send. Never for a lockstep environment.
  virtual bool Behind() { return false; }
  /// Seconds per Step().
  virtual double control_period() const = 0;
  /// One line for logs ("in-process ODE twin", "DDS twin 'arm0' on domain 0").
  virtual std::string Describe() const = 0;

  /// Makes the twin hold `scenario`'s disturbances from the next step on,
  /// in every episode until released. Over DDS they are published, and
  /// this returns once the twin has acknowledged them all.
  virtual void HoldDisturbances(const std::vector<sim::NamedDisturbance>& scenario) = 0;
  /// Withdraws what HoldDisturbances held; returns once the twin holds
  /// what it held before.
  virtual void ReleaseDisturbances(const std::vector<sim::NamedDisturbance>& scenario) = 0;
  /// Returns once the twin holds `count` disturbances (at least `count` when
  /// `at_least`), whoever published them; throws naming `why` and both
  /// numbers when it does not within the environment's timeout.
  virtual void AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) = 0;
  /// How many disturbances the twin holds now.
  virtual std::size_t held_disturbances() = 0;
  /// The disturbances the twin holds, whoever brought them: an evaluation
  /// records them, and tells its own from others'. `this_episode`: every
  /// one it held since the last Reset; otherwise those it holds now (after
  /// the last HoldDisturbances or ReleaseDisturbances took effect).
  virtual std::vector<HeldLoad> LoadsHeld(bool this_episode) = 0;

  /// Tells whoever listens (a viewer, a logger) the path episode `episode`
  /// will track, before its Reset. The twin does not need it, and nothing
  /// depends on it being heard. Nothing by default; over DDS it is
  /// published on armtwin/reference.
  virtual void AnnouncePath(std::uint32_t episode, const sim::Trajectory& trajectory) {
    (void)episode;
    (void)trajectory;
  }

  /// Whether the twin can stop answering (EnvironmentLost): one in another
  /// process can, one in this process cannot.
  virtual bool can_be_lost() const { return false; }
  /// After an EnvironmentLost: waits until `deadline` for a twin to answer
  /// again under the same id, holding the disturbances the lost one held,
  /// so that the next Reset starts an episode as it would have. The episode
  /// in progress is gone; start it again from its reset.
  /// @throws EnvironmentLost when none does by `deadline` (and here, where
  ///   an environment cannot lose its twin).
  virtual void Reconnect(std::chrono::steady_clock::time_point deadline) {
    (void)deadline;
    throw EnvironmentLost(Describe() + " cannot reconnect");
  }
};

/// A twin session in this process (the same code twin_service runs).
class InProcessEnvironment final : public Environment {
 public:
  /// The twin holds `disturbances` from the start (HoldDisturbances).
  InProcessEnvironment(const sim::ArmModel& model, const sim::TwinConfig& config,
                       const std::vector<sim::NamedDisturbance>& disturbances = {});

  sim::TwinState Reset(const EpisodeStart& start) override { return session_.Reset(start); }
  /// Integrates the period at once; Receive returns its state.
  void Send(const sim::Vector3& torque) override { session_.Step(torque); }
  sim::TwinState Receive() override { return session_.state(); }
  double control_period() const override { return session_.config().control_period; }
  std::string Describe() const override { return "in-process ODE twin"; }
  void HoldDisturbances(const std::vector<sim::NamedDisturbance>& scenario) override {
    session_.HoldScenario(scenario);
  }
  void ReleaseDisturbances(const std::vector<sim::NamedDisturbance>& scenario) override;
  void AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) override;
  std::size_t held_disturbances() override { return session_.held_disturbances(); }
  std::vector<HeldLoad> LoadsHeld(bool this_episode) override;

  /// The session, for programs that hold or cancel disturbances mid-episode.
  sim::TwinSession& session() { return session_; }

 private:
  sim::TwinSession session_;
};

/// Gives the environment a run uses for an arm and its integration. An
/// in-process provider builds a twin of exactly that; a provider of a
/// remote twin has one twin, configured on its own side, and returns it
/// whatever it is asked (the requested control period aside).
class EnvironmentProvider {
 public:
  virtual ~EnvironmentProvider() = default;
  /// The environment for `model` and `config` (a fleet's first twin);
  /// valid until the next Get or GetFleet.
  virtual Environment& Get(const sim::ArmModel& model, const sim::TwinConfig& config) = 0;
  /// Every twin of the provider's fleet (fleet_size() of them), the same
  /// way; valid until the next Get or GetFleet.
  virtual std::vector<Environment*> GetFleet(const sim::ArmModel& model, const sim::TwinConfig& config) {
    return {&Get(model, config)};
  }
  /// How many twins GetFleet gives.
  virtual std::size_t fleet_size() const { return 1; }
};

/// Fresh InProcessEnvironments at every Get (one) or GetFleet (`envs`).
class InProcessProvider final : public EnvironmentProvider {
 public:
  explicit InProcessProvider(std::size_t envs = 1);
  Environment& Get(const sim::ArmModel& model, const sim::TwinConfig& config) override;
  std::vector<Environment*> GetFleet(const sim::ArmModel& model, const sim::TwinConfig& config) override;
  std::size_t fleet_size() const override { return envs_; }

 private:
  std::size_t envs_;
  std::vector<std::unique_ptr<InProcessEnvironment>> fleet_;
};

}  // namespace armtwin::agent
