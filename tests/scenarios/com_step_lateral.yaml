# Sensitivity of the com_step claim (issue: CI guard): another size and direction of the CoM step,
# 0.03 m to the left (world +y) instead of 0.05 m up. Shorter: the response has settled after 4 s.
name: com_step_lateral
paper: "Fig. 3 variation"
robot: toro
settle_time: 2.0
duration: 5.0
evaluate: [hand_r_pos_err, hand_r_rot_err]
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.0, 0.03, 0.0]}
# The paper's claims about the original experiment, judged on this variation the same way (checked by `hwbc compare`): ratio = max(statistic of subject)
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
