# Paper Sec. III, Fig. 5 (simulation): step in the desired positions of both hands, evaluated at the CoM frame C.
# Open choice (the paper gives only "a vertical jump of 0.1 m"): both hands step +0.1 m along world z at t = 1 s.
name: hand_step
paper: "Fig. 5 (simulation)"
description: >-
  The desired positions of both hands jump 0.1 m upwards at t = 1 s. Expected: CoM-over-Int gives a clearly
  smaller CoM error than the other two.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 8.0
evaluate: [com_pos_err, com_rot_err]
steady_state_window: 1.0
references:
  hand_r:
    position: {kind: step, time: 1.0, offset: [0.0, 0.0, 0.1]}
  hand_l:
    position: {kind: step, time: 1.0, offset: [0.0, 0.0, 0.1]}
# The paper's claims about this experiment (checked by `hwbc compare`): ratio = max(statistic of subject)
# / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]. "significantly smaller" = at most
# half, "better" < 1, "comparable" within 2, "about equal" within 1.5 either way, "negligible" <= 1/5.
claims:
  - text: "CoM-over-Int: CoM position error significantly smaller than the other two"
    quantity: com_pos_err
    statistic: peak
    subject: [com_over_int]
    others: [hro, int_over_com]
    bounds: [0, 0.5]
