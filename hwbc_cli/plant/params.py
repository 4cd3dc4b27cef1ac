"""Plant parameters: how the simulated robot differs from the controller's model (MuJoCo only).

Every option is off by default (the plant is then exactly the controller's model) and recorded in
run.json (the resolved scenario's `plant`). The paper ran Fig. 4, 6 and 7 on the real TORO and names
"modeling errors concerning the inertia matrix or joint friction" as the difference from simulation
(Sec. III); these options let a scenario model them:

    joint friction   viscous damping, Coulomb friction (MuJoCo frictionloss), armature
    model error      link masses, CoM offsets, inertias perturbed per body (seeded), or scaled by name
    torque interface first-order lag of the joint-torque controller, a delay of k ticks, white noise
    sensing          noise and quantization of joint positions/velocities, a delay of the state the
                     controller sees, noise on the base orientation (seeded)
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields


class _Options:
    """A group of plant options that are all off by default: active when any but its seed is set."""

    @property
    def active(self) -> bool:
        return any(getattr(self, f.name) for f in fields(self) if f.name != "seed")  # type: ignore[arg-type]


@dataclass(frozen=True)
class ModelMismatch(_Options):
    """The plant's inertial parameters differ from the controller's model.

    Random parts are seeded (`seed`): per body, mass × (1 + mass·N(0,1)) (at least 10 % of nominal),
    CoM offset com·N(0, I₃) [m] in the body frame, inertia × (1 + inertia·N(0,1)) per principal axis.
    `bodies`: body name → factor on that body's mass and inertia (e.g. {torso: 1.1}), applied first."""

    seed: int = 0
    mass: float = 0.0
    com: float = 0.0
    inertia: float = 0.0
    bodies: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class TorqueInterface(_Options):
    """Between the commanded and the applied joint torque: a delay of `delay` control periods, then
    a first-order lag with time constant `lag` [s] (the joint-torque controller's bandwidth is
    1/(2π lag)), plus white noise of std `noise` [N·m] (seeded) on every joint."""

    lag: float = 0.0
    delay: int = 0
    noise: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Sensing(_Options):
    """What the controller sees of the plant's state: joint positions with white noise `q_noise`
    [rad] and quantization `q_quantum` [rad], velocities with `v_noise` [rad/s] and `v_quantum`, the
    base orientation rotated by a random small rotation of std `base_noise` [rad] per axis, all
    `delay` control periods old (seeded). The evaluated errors then come from the measured state,
    as a real robot's would."""

    q_noise: float = 0.0
    v_noise: float = 0.0
    q_quantum: float = 0.0
    v_quantum: float = 0.0
    base_noise: float = 0.0
    delay: int = 0
    seed: int = 0


@dataclass(frozen=True)
class PlantParams:
    """MuJoCo-only properties of the simulated robot; the controller does not know them."""

    joint_damping: float = 0.0  # viscous, N·m·s/rad, every actuated joint
    joint_friction: float = 0.0  # Coulomb (MuJoCo frictionloss), N·m, every actuated joint
    joint_armature: float = 0.0  # kg·m² added to every actuated joint's armature
    model_error: ModelMismatch = field(default_factory=ModelMismatch)
    torque: TorqueInterface = field(default_factory=TorqueInterface)
    sensing: Sensing = field(default_factory=Sensing)
