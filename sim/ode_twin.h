#pragma once

/// @file
/// The arm built in ODE: three solid cylinders joined by hinges, stepped
/// with dWorldStep (the exact, not the iterative, solver) at
/// TwinConfig::ode_step inside each control period.

#include <array>
#include <memory>

#include "sim/twin.h"

// ODE's handle types (dWorldID is dxWorld*, and so on), declared here so
// that this header does not pull in ODE's.
struct dxWorld;
struct dxThreadingImplementation;
struct dxBody;
struct dxJoint;

namespace armtwin::sim {

/// The ODE twin. Deterministic: the same resets and inputs give the same
/// states bit for bit. Joint angles are read from the hinges and unwrapped
/// across control periods, so θ1 is continuous over many turns.
class OdeTwin final : public ArmTwin {
 public:
  /// Builds the world and starts hanging at rest, q = (0, −π/2, 0).
  /// @throws std::invalid_argument for an invalid model or config.
  explicit OdeTwin(const ArmModel& model = {}, const TwinConfig& config = {});
  ~OdeTwin() override;

  /// The ODE world, for benchmarks and diagnostics that step it directly
  /// (doing so desynchronises the twin's unwrapped angles until a Reset).
  dxWorld* world() const { return world_.get(); }

 private:
  struct ThreadingDeleter {
    void operator()(dxThreadingImplementation* impl) const;
  };
  struct WorldDeleter {
    void operator()(dxWorld* world) const;
  };
  struct BodyDeleter {
    void operator()(dxBody* body) const;
  };
  struct JointDeleter {
    void operator()(dxJoint* joint) const;
  };

  void DoReset(const Vector3& q, const Vector3& qd, TwinState* state) override;
  void DoAdvance(const Vector3& tau_first, int first_substeps, const Vector3& tau, const Vector6& wrench_WE,
                 TwinState* next) override;
  void Integrate(const Vector3& tau_first, int first_substeps, const Vector3& tau, const Vector6& wrench_WE,
                 TwinState* next);
  Vector3 TipPosition() const;
  // Gives the world a threading implementation of its own (threading_).
  void NewThreading();

  // Declared in destruction order reversed: joints go first, then bodies,
  // then the world that holds them, then the world's own threading
  // implementation (ODE's default one is shared by every world of the
  // process, and not safe to step from two threads at once).
  std::unique_ptr<dxThreadingImplementation, ThreadingDeleter> threading_;
  std::unique_ptr<dxWorld, WorldDeleter> world_;
  std::array<std::unique_ptr<dxBody, BodyDeleter>, kNumJoints> bodies_;
  std::array<std::unique_ptr<dxJoint, JointDeleter>, kNumJoints> joints_;
  // θ, continuous (hinge angles only live in (−π, π]).
  Vector3 q_unwrapped_ = Vector3::Zero();
  bool has_friction_ = false;
};

}  // namespace armtwin::sim
