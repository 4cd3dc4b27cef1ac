# Paper Sec. III, Fig. 7 (experiment, run here in simulation): external forces at the hands, evaluated at the
# CoM frame C.
# From the paper: 5 kg weights attached to the right and to the left hand, unknown to the controller.
# Open choices: both loads act from t = 1 s on, as a static 5 kg * 9.81 m/s^2 = 49.05 N downward force at each
# hand frame (on TORO; other robots: see `loads`) applied to the plant only (the controller does not know it;
# the hand references stay constant).
# The run lasts 10 s so the steady state is reached; it is taken as the mean over the last 2 s.
name: hand_loads
paper: "Fig. 7 (experiment)"
description: >-
  The robot's hand_payload (TORO: the paper's 5 kg) hangs at each hand from t = 1 s on. Expected: HRO and
  Int-over-CoM have negligible steady-state CoM error; CoM-over-Int a large one.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 10.0
evaluate: [com_pos_err, com_rot_err]
steady_state_window: 2.0
# The load relative to the robot: `{hand_payload: 1.0}` is 1.0 x the robot's hand_payload (robot.yaml): on
# TORO the paper's 5 kg (49.05 N at each hand); on a robot whose arms cannot hold 5 kg, what its robot.yaml
# derives from its torque limits (Talos: 2.06 kg, robots/talos/README.md). run.json records the kg applied.
loads:
  - {frame: hand_r, mass: {hand_payload: 1.0}, onset: 1.0}
  - {frame: hand_l, mass: {hand_payload: 1.0}, onset: 1.0}
# The paper ran this one on the real TORO, whose joints have friction (the paper names it as the dominant
# coupling, Sec. III). The simulated plant models it, unknown to the controller: 5 N·m of Coulomb friction
# (MuJoCo frictionloss) and 2 N·m·s/rad of viscous damping on every joint (README, "Deviations from the
# paper", for the numbers). The controller does not need it: with `plant: {}` every variant stands too.
plant:
  joint_damping: 2.0
  joint_friction: 5.0
# The paper's claims about this experiment (checked by `hwbc compare`): ratio = max(statistic of subject)
# / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]. "significantly smaller" = at most
# half, "better" < 1, "comparable" within 2, "about equal" within 1.5 either way, "negligible" <= 1/5.
claims:
  - text: "HRO and Int-over-CoM: steady-state CoM error negligible compared to CoM-over-Int"
    quantity: com_pos_err
    statistic: steady_state
    subject: [hro, int_over_com]
    others: [com_over_int]
    bounds: [0, 0.2]
