"""Plant parameters: how the simulated robot differs from the controller's model (MuJoCo only)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PlantParams:
    """MuJoCo-only joint friction of the simulated robot; the controller does not know it.

    The paper's Fig. 4, 6, 7 are experiments on the real TORO, whose joints have friction that the
    paper names as the dominant coupling (Sec. III); Fig. 3 and 5 are simulations without it.
    """

    joint_damping: float = 0.0  # viscous, N·m·s/rad, every actuated joint
    joint_friction: float = 0.0  # dry (MuJoCo frictionloss), N·m, every actuated joint
