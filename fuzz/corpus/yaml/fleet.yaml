# A fleet file (docs/fleet.md): one entry per twin, in order.
twins:
  - id: arm0
  - id: arm1
    mass_scale: [1.2, 1.2, 1.2]
  - id: arm2
    viscous_friction: [0.02, 0.02, 0.02]
    scenario: fleet.yaml
