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
