"""Physical and timing constants every layer shares, named once."""

GRAVITY = 9.81  # m/s², acting along −z of the world frame W (DESIGN.md §4)
CONTROL_DT = 1e-3  # s: the controller runs at 1 kHz; the plant holds each torque for one period (§9)
