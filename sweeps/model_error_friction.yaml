# Sec. III names "modeling errors concerning the inertia matrix or joint friction": Fig. 3's CoM step on a
# plant off the controller's model, a grid for attribution: the torso's mass and inertia × 0.8, 1, 1.2
# (plant.model_error.bodies) × Coulomb friction 0, 2.5, 5 N·m on every joint (hand_loads' value: 5).
# model_error_random.yaml adds seeded per-body CoM offsets, sampled at random.
name: model_error_friction
description: >-
  Fig. 3's CoM step (shortened to 2 s, step at 0.5 s) on a plant with the torso 20 % lighter or heavier
  than the controller's model and Coulomb joint friction up to 5 N·m, both unknown to the controller.
scenarios: [../scenarios/com_step.yaml]
set: {settle_time: 0.5, duration: 2.0, steady_state_window: 0.5, references.com.position.time: 0.5}
axes:
  - {path: plant.model_error.bodies.torso, name: torso_factor, values: [0.8, 1.0, 1.2]}
  - {path: plant.joint_friction, name: joint_friction, values: [0.0, 2.5, 5.0]}
