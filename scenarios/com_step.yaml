# Paper Sec. III, Fig. 3 (simulation): step in the desired CoM position, evaluated at the right hand.
# Open choice (the paper gives only "a vertical jump of 0.05 m"): the step is applied at t = 1 s,
# so the plot shows 1 s of quiet standing before it, and is +0.05 m along world z.
name: com_step
paper: "Fig. 3 (simulation)"
description: >-
  The desired CoM position jumps 0.05 m upwards at t = 1 s. Expected: Int-over-CoM gives a clearly smaller
  right-hand position and orientation error than HRO and CoM-over-Int; CoM-over-Int is a bit worse than HRO.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 8.0
evaluate: [hand_r_pos_err, hand_r_rot_err]
steady_state_window: 1.0
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.0, 0.0, 0.05]}
# The paper's claims about this experiment (checked by `hwbc compare`): ratio = max(statistic of subject)
# / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]. "significantly smaller" = at most
# half, "better" < 1, "comparable" within 2, "about equal" within 1.5 either way, "negligible" <= 1/5.
claims:
  - text: "Int-over-CoM: right-hand position error significantly smaller than HRO and CoM-over-Int"
    quantity: hand_r_pos_err
    statistic: peak
    subject: [int_over_com]
    others: [hro, com_over_int]
    bounds: [0, 0.5]
  - text: "Int-over-CoM: right-hand orientation error significantly smaller than HRO and CoM-over-Int"
    quantity: hand_r_rot_err
    statistic: peak
    subject: [int_over_com]
    others: [hro, com_over_int]
    bounds: [0, 0.5]
  - text: "CoM-over-Int a bit worse than HRO, but comparable"
    quantity: hand_r_pos_err
    statistic: peak
    subject: [com_over_int]
    others: [hro]
    bounds: [1, 2]
