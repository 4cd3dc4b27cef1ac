# Fig. 3 x Fig. 7: the +5 cm CoM step with 5 kg hanging at each hand from t = 0, in a frictionless
# plant. With the old stance (knees 1.0 rad) Int-over-CoM and HRO straightened the knees onto their
# -0.1 rad stops and their CoM stayed 25.5 mm high; the controller must keep the joints off the
# stops and reach the CoM reference (steady-state error < 1 mm).
name: com_step_loaded
paper: "Fig. 3 + Fig. 7 variation"
robot: toro
settle_time: 2.0
duration: 8.0
evaluate: [com_pos_err, com_rot_err]
steady_state_window: 1.0
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.0, 0.0, 0.05]}
loads:
  - {frame: hand_r, mass: 5.0, onset: 0.0}
  - {frame: hand_l, mass: 5.0, onset: 0.0}
claims:
  - text: "HRO and Int-over-CoM: steady-state CoM error negligible compared to CoM-over-Int"
    quantity: com_pos_err
    statistic: steady_state
    subject: [hro, int_over_com]
    others: [com_over_int]
    bounds: [0, 0.2]
