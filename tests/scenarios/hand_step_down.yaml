# Sensitivity of the hand_step claim: both hands step 0.06 m down (and 0.04 m forward) instead of 0.1 m up.
name: hand_step_down
paper: "Fig. 5 variation"
robot: toro
settle_time: 2.0
duration: 5.0
evaluate: [com_pos_err, com_rot_err]
references:
  hand_r:
    position: {kind: step, time: 1.0, offset: [0.04, 0.0, -0.06]}
  hand_l:
    position: {kind: step, time: 1.0, offset: [0.04, 0.0, -0.06]}
# The paper's claims about the original experiment, judged on this variation the same way (checked by `hwbc compare`): ratio = max(statistic of subject)
# / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]. "significantly smaller" = at most
# half, "better" < 1, "comparable" within 2, "about equal" within 1.5 either way, "negligible" <= 1/5.
claims:
  - text: "CoM-over-Int: CoM position error significantly smaller than the other two"
    quantity: com_pos_err
    statistic: peak
    subject: [com_over_int]
    others: [hro, int_over_com]
    bounds: [0, 0.5]
