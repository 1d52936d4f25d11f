#include "sim/ode_twin.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>
#include <mutex>
#include <stdexcept>

#include <ode/ode.h>

#include "sim/arm_kinematics.h"

namespace armtwin::sim {
namespace {

// ODE reports internal failures (a non-normalisable quaternion from a
// blown-up state, say) through these handlers and by default aborts the
// process; a twin must survive that, so they become exceptions, which the
// twin turns into a restored state.
[[noreturn]] void ThrowOdeError(int errnum, const char* format, va_list args) {
  char text[512];
  std::vsnprintf(text, sizeof(text), format, args);
  throw std::runtime_error("ODE internal error " + std::to_string(errnum) + ": " + text);
}

// ODE's library-wide state: initialised once per process, and its per-thread
// data once per thread that steps a world.
void EnsureOdeReadyOnThisThread() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (dInitODE2(0) == 0) throw std::runtime_error("ODE: dInitODE2 failed");
    dSetErrorHandler(ThrowOdeError);
    dSetDebugHandler(ThrowOdeError);
  });
  thread_local bool allocated = false;
  if (!allocated) {
    if (dAllocateODEDataForThread(dAllocateMaskAll) == 0) {
      throw std::runtime_error("ODE: dAllocateODEDataForThread failed");
    }
    allocated = true;
  }
}

void SetBodyPose(dBodyID body, const Eigen::Isometry3d& X_WL) {
  const Vector3 p = X_WL.translation();
  const Eigen::Quaterniond quat(X_WL.linear());
  const dQuaternion q_ode = {quat.w(), quat.x(), quat.y(), quat.z()};
  dBodySetPosition(body, p.x(), p.y(), p.z());
  dBodySetQuaternion(body, q_ode);
}

}  // namespace

void OdeTwin::ThreadingDeleter::operator()(dxThreadingImplementation* impl) const {
  dThreadingFreeImplementation(impl);
}
void OdeTwin::WorldDeleter::operator()(dxWorld* world) const { dWorldDestroy(world); }
void OdeTwin::BodyDeleter::operator()(dxBody* body) const { dBodyDestroy(body); }
void OdeTwin::JointDeleter::operator()(dxJoint* joint) const { dJointDestroy(joint); }

OdeTwin::OdeTwin(const ArmModel& model, const TwinConfig& config) : ArmTwin(model, config) {
  EnsureOdeReadyOnThisThread();
  world_.reset(dWorldCreate());
  // A self-threaded implementation of the world's own: twins in different
  // threads (a suite spread over in-process twins) then share nothing.
  NewThreading();
  dWorldSetGravity(world_.get(), 0.0, 0.0, -model.gravity);
  // No automatic disabling: a resting arm must still respond to a torque.
  dWorldSetAutoDisableFlag(world_.get(), 0);
  // Constraint drift correction. ERP 0.8 (ODE's default is 0.2) keeps the
  // hinges within about a micrometre of closed in fast motion, so the tip
  // read off link 3 and FK of the hinge angles agree to that; it does not
  // change the accuracy against the exact model.
  dWorldSetERP(world_.get(), 0.8);
  dWorldSetCFM(world_.get(), 0.0);

  // Bodies built at q = 0, where the hinges take their zero angle.
  const Vector3 m = model.EffectiveMass();
  const auto X = LinkCenterPoses(model, Vector3::Zero());
  for (int i = 0; i < kNumJoints; ++i) {
    bodies_[i].reset(dBodyCreate(world_.get()));
    dMass mass;
    // Link 1 stands along z (ODE direction 3), links 2 and 3 lie along
    // their local x (direction 1).
    dMassSetCylinderTotal(&mass, m(i), i == 0 ? 3 : 1, model.link_radius(i), model.link_length(i));
    dBodySetMass(bodies_[i].get(), &mass);
    SetBodyPose(bodies_[i].get(), X[i]);
  }

  // Hinges, each attached (child, parent) so a positive angle and a
  // positive torque turn the child positively about the axis.
  const double l1 = model.link_length(0), l2 = model.link_length(1);
  struct HingeSpec {
    dBodyID parent;
    Vector3 anchor, axis;
  };
  const std::array<HingeSpec, kNumJoints> hinges = {{
      {nullptr, Vector3::Zero(), Vector3::UnitZ()},
      {bodies_[0].get(), Vector3(0.0, 0.0, l1), -Vector3::UnitY()},
      {bodies_[1].get(), Vector3(l2, 0.0, l1), -Vector3::UnitY()},
  }};
  for (int i = 0; i < kNumJoints; ++i) {
    joints_[i].reset(dJointCreateHinge(world_.get(), nullptr));
    dJointAttach(joints_[i].get(), bodies_[i].get(), hinges[i].parent);
    dJointSetHingeAnchor(joints_[i].get(), hinges[i].anchor.x(), hinges[i].anchor.y(),
                         hinges[i].anchor.z());
    dJointSetHingeAxis(joints_[i].get(), hinges[i].axis.x(), hinges[i].axis.y(), hinges[i].axis.z());
  }
  has_friction_ = (model.viscous_friction.array() != 0.0).any();
  Reset(state().q, state().qd);
}

OdeTwin::~OdeTwin() {
  // ODE's order (its demos): stop the implementation, detach it from the
  // world; the members then free the world and the implementation.
  dThreadingImplementationShutdownProcessing(threading_.get());
  dWorldSetStepThreadingImplementation(world_.get(), nullptr, nullptr);
}

Vector3 OdeTwin::TipPosition() const {
  dVector3 tip;
  dBodyGetRelPointPos(bodies_[2].get(), 0.5 * model().link_length(2), 0.0, 0.0, tip);
  return Vector3(tip[0], tip[1], tip[2]);
}

void OdeTwin::DoReset(const Vector3& q, const Vector3& qd, TwinState* state) {
  EnsureOdeReadyOnThisThread();
  const auto X = LinkCenterPoses(model(), q);
  const auto V = LinkCenterVelocities(model(), q, qd);
  for (int i = 0; i < kNumJoints; ++i) {
    dBodyID body = bodies_[i].get();
    SetBodyPose(body, X[i]);
    dBodySetLinearVel(body, V[i].v_WL.x(), V[i].v_WL.y(), V[i].v_WL.z());
    dBodySetAngularVel(body, V[i].w_WL.x(), V[i].w_WL.y(), V[i].w_WL.z());
    dBodySetForce(body, 0.0, 0.0, 0.0);
    dBodySetTorque(body, 0.0, 0.0, 0.0);
  }
  q_unwrapped_ = q;
  state->p_WE = TipPosition();
}

void OdeTwin::DoAdvance(const Vector3& tau_first, int first_substeps, const Vector3& tau, const Vector6& wrench_WE,
                        TwinState* next) {
  EnsureOdeReadyOnThisThread();
  // ODE signals failure by exception (ThrowOdeError); report it as a
  // non-finite state so the caller restores the last good one.
  try {
    Integrate(tau_first, first_substeps, tau, wrench_WE, next);
  } catch (const std::runtime_error&) {
    next->q.setConstant(std::nan(""));
    // A step left by an exception leaves its job in the implementation's
    // list, which ODE then refuses to free (an assertion): the world gets a
    // fresh one, and the old one, a few hundred bytes, is let go unfreed.
    dWorldSetStepThreadingImplementation(world_.get(), nullptr, nullptr);
    threading_.release();
    NewThreading();
  }
}

void OdeTwin::NewThreading() {
  threading_.reset(dThreadingAllocateSelfThreadedImplementation());
  if (!threading_) throw std::runtime_error("ODE: dThreadingAllocateSelfThreadedImplementation failed");
  dWorldSetStepThreadingImplementation(world_.get(), dThreadingImplementationGetFunctions(threading_.get()),
                                       threading_.get());
}

void OdeTwin::Integrate(const Vector3& tau_first, int first_substeps, const Vector3& tau, const Vector6& wrench_WE,
                        TwinState* next) {
  const int substeps = config().Substeps();
  const double h = config().ode_step;
  const bool has_wrench = (wrench_WE.array() != 0.0).any();
  const Vector3& b = model().viscous_friction;
  Vector3 rate_before_last = Vector3::Zero();
  for (int s = 0; s < substeps; ++s) {
    const bool last = (s == substeps - 1);
    const Vector3& acting = s < first_substeps ? tau_first : tau;
    for (int j = 0; j < kNumJoints; ++j) {
      dJointID joint = joints_[j].get();
      double torque = acting(j);
      if (has_friction_ || last) {
        const double rate = dJointGetHingeAngleRate(joint);
        torque -= b(j) * rate;
        if (last) rate_before_last(j) = rate;
      }
      // ODE clears accumulated torques after every step: re-apply each time.
      dJointAddHingeTorque(joint, torque);
    }
    if (has_wrench) {
      const Vector3 tip = TipPosition();
      dBodyAddForceAtPos(bodies_[2].get(), wrench_WE(0), wrench_WE(1), wrench_WE(2), tip.x(),
                         tip.y(), tip.z());
      dBodyAddTorque(bodies_[2].get(), wrench_WE(3), wrench_WE(4), wrench_WE(5));
    }
    dWorldStep(world_.get(), h);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const double angle = dJointGetHingeAngle(joints_[j].get());
    // Hinge angles wrap at ±π; a control period moves far less than π.
    q_unwrapped_(j) += std::remainder(angle - q_unwrapped_(j), 2.0 * M_PI);
    next->qd(j) = dJointGetHingeAngleRate(joints_[j].get());
  }
  next->q = q_unwrapped_;
  next->qdd = (next->qd - rate_before_last) / h;
  next->p_WE = TipPosition();
}

}  // namespace armtwin::sim
