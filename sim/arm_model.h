#pragma once

/// @file
/// The arm's parameters: Table I of the paper plus the limits and the
/// "drifted twin" options (friction, mass scaling). A const ArmModel is what
/// every algorithm in sim/ takes; mutable state lives elsewhere.

#include <string>

#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::sim {

/// Parameters of the 3-link arm. Links are solid cylinders with the centre
/// of mass at the centroid (assumptions A1, A2). All values SI.
struct ArmModel {
  /// Link lengths l1, l2, l3 in m (Table I). (dim 3)
  Vector3 link_length{0.04, 0.17, 0.132};
  /// Nominal link masses m1, m2, m3 in kg (Table I). (dim 3)
  Vector3 link_mass{0.1, 0.17, 0.1};
  /// Link radii r1, r2, r3 in m (Table I). (dim 3)
  Vector3 link_radius{0.039, 0.02, 0.02};
  /// Gravity acceleration g in m/s², acting along −z of the world (Table I).
  double gravity = 9.8;
  /// Actuator torque limit τmax per joint in N·m (assumption A4); commands
  /// are saturated to [−τmax, τmax]. (dim 3)
  Vector3 torque_limit{2.0, 2.0, 2.0};
  /// `torque` saturated to [−τmax, τmax] per joint: what the actuators apply.
  Vector3 Saturated(const Vector3& torque) const { return torque.cwiseMax(-torque_limit).cwiseMin(torque_limit); }
  /// Lower joint position limits in rad. Joint 1 allows a little more than
  /// one turn each way (the 3D trajectories turn the base once). (dim 3)
  Vector3 position_min{-7.0, -3.14159, -2.9};
  /// Upper joint position limits in rad. (dim 3)
  Vector3 position_max{7.0, 3.14159, 2.9};
  /// Joint speed limits |q̇| in rad/s. (dim 3)
  Vector3 velocity_limit{20.0, 20.0, 20.0};
  /// Viscous joint friction b in N·m·s/rad: τ_f = −b∘q̇. Zero by default. (dim 3)
  Vector3 viscous_friction{0.0, 0.0, 0.0};
  /// Largest accepted magnitude of each external disturbance component, in
  /// N·m for torques and N for forces. Larger inputs are rejected as
  /// absurd before they reach the integrator (the paper's are 0.5–1 N·m).
  double max_disturbance = 50.0;
  /// Per-link mass scale (1 = Table I). Scales mass and inertia together,
  /// as a uniform change of density would: the twin that has drifted. (dim 3)
  Vector3 mass_scale{1.0, 1.0, 1.0};

  /// The mass scales a twin takes: a tenth to ten times Table I's links
  /// (beyond, another arm, and a step the integrator is not tuned for).
  static util::Range MassScaleRange() { return util::Range::Closed(0.1, 10.0); }
  /// The viscous friction a twin takes, N·m·s/rad: 0 to 1, fifty times what
  /// the fleet's worn twin has and still stable at the default ODE step.
  static util::Range FrictionRange() { return util::Range::Closed(0.0, 1.0, "N*m*s/rad"); }

  /// Link masses actually simulated: link_mass ∘ mass_scale, in kg. (dim 3)
  Vector3 EffectiveMass() const { return link_mass.cwiseProduct(mass_scale); }

  /// The `arm:` keys, units and checks (util/schema.h); Validate adds
  /// position_min < position_max.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("link_length", &link_length, util::Range::Above(0.0, "m"));
    a->Visit("link_mass", &link_mass, util::Range::Above(0.0, "kg"));
    a->Visit("link_radius", &link_radius, util::Range::Above(0.0, "m"));
    a->Visit("gravity", &gravity, util::Range::AtLeast(0.0, "m/s^2"));
    a->Visit("torque_limit", &torque_limit, util::Range::Above(0.0, "N*m"));
    a->Visit("position_min", &position_min, util::Range::Finite("rad"));
    a->Visit("position_max", &position_max, util::Range::Finite("rad"));
    a->Visit("velocity_limit", &velocity_limit, util::Range::Above(0.0, "rad/s"));
    a->Visit("max_disturbance", &max_disturbance, util::Range::Above(0.0, "N*m or N"));
    a->Visit("viscous_friction", &viscous_friction, FrictionRange());
    a->Visit("mass_scale", &mass_scale, MassScaleRange());
  }
};

/// Throws std::invalid_argument naming the key (e.g. "arm.link_mass[1]")
/// and the allowed range when a field of `model` is invalid.
void Validate(const ArmModel& model);

/// Reads the `arm:` mapping of a YAML document into an ArmModel. Keys absent
/// from the document keep their defaults; an unknown key, a wrong type, a
/// wrong length or an invalid value throws std::invalid_argument naming the
/// key. A document without an `arm:` section gives the defaults.
/// @param yaml_text the whole YAML document.
ArmModel ParseArmModel(const std::string& yaml_text);

/// Same as ParseArmModel on the contents of `path`; a missing or unreadable
/// file throws std::runtime_error naming the path.
ArmModel LoadArmModel(const std::string& path);

}  // namespace armtwin::sim
