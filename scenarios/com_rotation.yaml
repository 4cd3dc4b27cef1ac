# Paper Sec. III, Fig. 4 (experiment, run here in simulation): trajectory of the desired orientation of the
# CoM frame C, evaluated at the right hand.
# From the paper: a 0.5 Hz sine whose amplitude is ramped linearly to 12 deg, held, and ramped down, 5 s each.
# Open choices: the paper does not name the axis. We rotate about the world x axis, which is a roll of the
# trunk (toro faces +x). Why: the right hand is held in front of the trunk but off the sagittal plane, so a
# roll both lifts/lowers it and tilts it, exciting both evaluated hand errors through the coupling Fig. 4 is
# about; and with the feet side by side the support is widest sideways, so a 12 deg roll stays far from
# tipping. The sine starts at t = 0.5 s; the motion ends at 15.5 s and the run continues 2 s after it.
name: com_rotation
paper: "Fig. 4 (experiment)"
description: >-
  The desired CoM-frame orientation follows a 0.5 Hz sine about the world x axis, amplitude ramped
  0 -> 12 deg in 5 s, held 5 s, ramped down in 5 s. Expected: Int-over-CoM about equal to HRO, both
  better than CoM-over-Int at the right hand.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 17.5
evaluate: [hand_r_pos_err, hand_r_rot_err]
steady_state_window: 1.0
references:
  com:
    orientation:
      kind: ramped_sine
      start: 0.5
      axis: [1.0, 0.0, 0.0]
      amplitude_deg: 12.0
      frequency: 0.5
      ramp_up: 5.0
      hold: 5.0
      ramp_down: 5.0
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
