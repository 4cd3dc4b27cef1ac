# Fig. 7's hand loads: from 0.5 kg to 10 kg at each hand (the paper: 5 kg), both hands one axis
# (loads[*]). Shortened: loads at 0.5 s, 6 s of run (the paper: 10 s), the steady state over the last 2 s.
name: load_mass
description: >-
  Fig. 7's loads at both hands, 0.5 to 10 kg each, shortened to 6 s (loads from 0.5 s, steady state
  over the last 2 s); TORO's joint friction and damping as in the scenario.
scenarios: [../scenarios/hand_loads.yaml]
set: {settle_time: 0.5, duration: 6.0, steady_state_window: 2.0, 'loads[0].onset': 0.5, 'loads[1].onset': 0.5}
axes:
  - {path: 'loads[*].mass', name: load_kg, linspace: [0.5, 10.0, 5]}
