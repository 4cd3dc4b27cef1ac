# Sensitivity of the hand_trajectory claim: 0.15 m at 0.4 Hz, shorter ramps.
name: hand_trajectory_slow
paper: "Fig. 6 variation"
robot: toro
settle_time: 2.0
duration: 9.0
evaluate: [com_pos_err, com_rot_err]
references:
  hand_r:
    position: {kind: ramped_sine, direction: [0, 0, 1], amplitude: 0.15, frequency: 0.4, ramp_up: 3, hold: 2, ramp_down: 3, start: 0.5}
  hand_l:
    position: {kind: ramped_sine, direction: [0, 0, 1], amplitude: 0.15, frequency: 0.4, ramp_up: 3, hold: 2, ramp_down: 3, start: 0.5, phase_deg: 180}
plant:
  joint_damping: 2.0
# The paper's claims about the original experiment, judged on this variation the same way (checked by `hwbc compare`): ratio = max(statistic of subject)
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
