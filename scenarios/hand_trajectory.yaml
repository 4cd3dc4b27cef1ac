# Paper Sec. III, Fig. 6 (experiment, run here in simulation): trajectory of the desired hand positions,
# evaluated at the CoM frame C.
# From the paper: the hands move complementarily up and down, a 0.6 Hz sine of amplitude 0.25 m, ramped up,
# held and ramped down within 5 s each.
# Open choices: "up and down" is world z; "complementarily" is the left hand's sine shifted by 180 deg;
# the sine starts at t = 0.5 s (as in com_rotation), ends at 15.5 s, and the run continues 2 s after it.
name: hand_trajectory
paper: "Fig. 6 (experiment)"
description: >-
  Both hands follow a vertical 0.6 Hz sine in antiphase, amplitude ramped 0 -> 0.25 m in 5 s, held 5 s,
  ramped down in 5 s. Expected: CoM-over-Int best in CoM position; CoM orientation about equal for all.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 17.5
evaluate: [com_pos_err, com_rot_err]
steady_state_window: 1.0
references:
  hand_r:
    position:
      kind: ramped_sine
      start: 0.5
      direction: [0.0, 0.0, 1.0]
      amplitude: 0.25
      frequency: 0.6
      ramp_up: 5.0
      hold: 5.0
      ramp_down: 5.0
      phase_deg: 0.0
  hand_l:
    position:
      kind: ramped_sine
      start: 0.5
      direction: [0.0, 0.0, 1.0]
      amplitude: 0.25
      frequency: 0.6
      ramp_up: 5.0
      hold: 5.0
      ramp_down: 5.0
      phase_deg: 180.0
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
  - text: "CoM-over-Int best in CoM position error"
    quantity: com_pos_err
    statistic: rms
    subject: [com_over_int]
    others: [hro, int_over_com]
    bounds: [0, 1]
  - text: "CoM-frame orientation error about equal for all three"
    quantity: com_rot_err
    statistic: rms
    subject: [hro, int_over_com, com_over_int]
    others: [hro, int_over_com, com_over_int]
    bounds: [0, 1.5]
