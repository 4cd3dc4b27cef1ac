# Sec. III names "modeling errors concerning the inertia matrix or joint friction": Fig. 3's CoM step with
# the plant off the controller's model, 10 random points: the torso's mass/inertia ±20 %, a seeded random
# CoM offset per body (std up to 2 cm) and Coulomb friction up to 10 N·m on every joint.
name: model_error_random
description: >-
  Fig. 3's CoM step (shortened to 2 s, step at 0.5 s) with plant model errors unknown to the controller:
  torso factor 0.8-1.2, per-body CoM offsets (std 0-2 cm, seeded), joint friction 0-10 N·m.
scenarios: [../scenarios/com_step.yaml]
set: {settle_time: 0.5, duration: 2.0, steady_state_window: 0.5, references.com.position.time: 0.5}
sampling: random
samples: 10
seed: 18
axes:
  - {path: plant.model_error.bodies.torso, name: torso_factor, uniform: [0.8, 1.2]}
  - {path: plant.model_error.com, name: com_offset_std, uniform: [0.0, 0.02]}
  - {path: plant.joint_friction, name: joint_friction, uniform: [0.0, 10.0]}
