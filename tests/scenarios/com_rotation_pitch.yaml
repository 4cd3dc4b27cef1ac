# Sensitivity of the com_rotation claim: about the world y axis (pitch), 8 deg, 0.5 Hz, shorter ramps.
name: com_rotation_pitch
paper: "Fig. 4 variation"
robot: toro
settle_time: 2.0
duration: 9.0
evaluate: [hand_r_pos_err, hand_r_rot_err]
references:
  com:
    orientation: {kind: ramped_sine, axis: [0, 1, 0], amplitude_deg: 8, frequency: 0.5, ramp_up: 3, hold: 2, ramp_down: 3, start: 0.5}
plant:
  joint_damping: 2.0
# The paper's claims about the original experiment, judged on this variation the same way (checked by `hwbc compare`): ratio = max(statistic of subject)
# / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]. "significantly smaller" = at most
# half, "better" < 1, "comparable" within 2, "about equal" within 1.5 either way, "negligible" <= 1/5.
claims:
  - text: "Int-over-CoM and HRO both better than CoM-over-Int (right hand)"
    quantity: hand_r_pos_err
    statistic: rms
    subject: [int_over_com, hro]
    others: [com_over_int]
    bounds: [0, 1]
  - text: "Int-over-CoM about equal to HRO (experiment: difference not as evident as in simulation)"
    quantity: hand_r_pos_err
    statistic: rms
    subject: [int_over_com]
    others: [hro]
    bounds: [0.666666667, 1.5]
