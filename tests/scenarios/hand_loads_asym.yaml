# Sensitivity of the hand_loads claim: another mass and an asymmetric load, 3 kg at the right hand only.
name: hand_loads_asym
paper: "Fig. 7 variation"
robot: toro
settle_time: 2.0
duration: 6.0
evaluate: [com_pos_err, com_rot_err]
steady_state_window: 1.0
loads:
  - {frame: hand_r, mass: 3.0, onset: 1.0}
plant:
  joint_damping: 2.0
# The paper's claims about the original experiment, judged on this variation the same way (checked by `hwbc compare`): ratio = max(statistic of subject)
# / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]. "significantly smaller" = at most
# half, "better" < 1, "comparable" within 2, "about equal" within 1.5 either way, "negligible" <= 1/5.
claims:
  - text: "HRO and Int-over-CoM: steady-state CoM error negligible compared to CoM-over-Int"
    quantity: com_pos_err
    statistic: steady_state
    subject: [hro, int_over_com]
    others: [com_over_int]
    bounds: [0, 0.2]
