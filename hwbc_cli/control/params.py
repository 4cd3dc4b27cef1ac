"""Controller parameters. Defaults are the paper's Table II; this is the one place they live.
A robot file may give its own defaults (robot.yaml `gains`, per-contact mu and f_min): `for_robot`.

Stiffness/damping matrices are diagonal and given by their diagonals. Frames:
K_c, D_c act on the CoM position/velocity in the world frame W; L_c, B_c on the
base (hip) orientation and act in the base frame; K_i, D_i, L_i, B_i of the hands
are isotropic in Table II, so their frame does not matter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from hwbc_cli.errors import ModelError
from hwbc_cli.model.spec import RobotSpec

QP_BACKENDS = ("qpoases", "clarabel", "daqp")
FRICTION_MODELS = ("pyramid", "cone")
COM_DAMPING_Z = ("paper", "damped")
SOFT_TASKS = ("pose", "int", "com")


@dataclass(frozen=True)
class Gains:
    """Table II. Units: N/m, Ns/m, Nm/rad, Nms/rad."""

    K_c: tuple[float, float, float] = (1500.0, 1500.0, 3000.0)
    D_c: tuple[float, float, float] = (171.0, 102.0, 0.0)
    L_c: tuple[float, float, float] = (200.0, 100.0, 100.0)
    B_c: tuple[float, float, float] = (15.0, 17.0, 10.0)
    K_hand: tuple[float, float, float] = (600.0, 600.0, 600.0)
    D_hand: tuple[float, float, float] = (10.0, 10.0, 10.0)
    L_hand: tuple[float, float, float] = (10.0, 10.0, 10.0)
    B_hand: tuple[float, float, float] = (1.0, 1.0, 1.0)
    K_pose: float = 10.0
    D_pose: float = 1.0


@dataclass(frozen=True)
class ContactParams:
    """Overrides of the robot's contacts (None: each contact's own value from robot.yaml, Table II
    for TORO) and the QP weights Q_i of Table II, the same for every contact."""

    f_min: float | None = None
    mu: float | None = None
    Q_diag: tuple[float, float, float, float, float, float] = (1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0)


@dataclass(frozen=True)
class ControllerParams:
    gains: Gains = field(default_factory=Gains)
    contact: ContactParams = field(default_factory=ContactParams)
    # 'paper': D_c,z = 0 as in Table II. 'damped': D_c,z from the damping ratio of the x axis
    # (DESIGN.md §6), D = 2 zeta sqrt(K m) with zeta = D_c,x / (2 sqrt(K_c,x m)).
    com_damping_z: str = "damped"
    # DAQP by measurement (benchmarks/2026-12-13-tick.md): same F_bal as qpOASES to ~1e-11, 3-4x faster
    # per solve; "qpoases" is the paper's solver and stays available.
    qp_backend: str = "daqp"
    friction: str = "pyramid"
    # Order in which the soft constraints give up their task wrench when the QP is infeasible
    # (Sec. II-E): first entry is relaxed first (lowest weight).
    soft_order: tuple[str, ...] = ("pose", "int", "com")
    soft_weight_base: float = 1e4  # weights are base, base*100, base*1e4 in soft_order
    # Regularization λ of the projector that the posture *damping* D_pose θ̇ goes through (the
    # stiffness K_pose (θ − θ^d) and every other level keep the paper's exact projectors, eq. 3 and
    # 21). 0 (the default) is the paper's exact projection of the whole τ_pose. λ > 0: in
    # J_aug M̃⁻¹ J_augᵀ (HRO: J_θ J_θᵀ) the diagonal entries of the interaction task's rows are
    # multiplied by 1 + λ; the projection stays exact with respect to the balancing and CoM rows
    # (hierarchy.task_columns), not with respect to the interaction task. It was the default (0.01)
    # until issue 37: it kept frictionless hand_trajectory standing by letting posture damping into
    # the arms' weak directions, and leaked posture damping into the interaction task everywhere
    # (com_step, Int-over-CoM: hand orientation peak 1.37 mrad at λ = 0, 6.29 mrad at 0.01; README,
    # deviation 2). arm_damping_floor below damps those directions inside the interaction task.
    posture_damping_reg: float = 0.0
    # The damping floor of the arms' joint directions inside the interaction task, in units of
    # D_pose (docs/DESIGN.md §6, issue 37): the hand task's damping matrix D_i gets, along each
    # singular direction u_k of the hand's joint Jacobian J_θ,i (σ_k), what lifts the joint-space
    # damping σ_k² u_kᵀ D_i u_k to at least δ = arm_damping_floor · D_pose, and nothing where Table II
    # already gives that. The rule (fixed before any claim was looked at): 1, the joint damping
    # Table II gives the posture task, which the exact projectors remove from the arms' weak
    # directions. 0 is Table II's D_i.
    arm_damping_floor: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.posture_damping_reg) and self.posture_damping_reg >= 0.0):
            raise ValueError(f"posture_damping_reg must be finite and >= 0, got {self.posture_damping_reg!r}")
        if not (math.isfinite(self.arm_damping_floor) and self.arm_damping_floor >= 0.0):
            raise ValueError(f"arm_damping_floor must be finite and >= 0, got {self.arm_damping_floor!r}")


def com_damping(params: ControllerParams, mass: float) -> tuple[float, float, float]:
    """D_c with the z entry resolved according to params.com_damping_z."""
    g = params.gains
    if params.com_damping_z == "paper":
        return g.D_c
    zeta = g.D_c[0] / (2.0 * math.sqrt(g.K_c[0] * mass))
    return (g.D_c[0], g.D_c[1], 2.0 * zeta * math.sqrt(g.K_c[2] * mass))


def for_robot(spec: RobotSpec) -> ControllerParams:
    """Table II with the robot file's `gains` in place of the paper's values."""
    if not spec.gains:
        return ControllerParams()
    base = Gains()
    shapes = {f.name: getattr(base, f.name) for f in fields(base)}
    for name, value in spec.gains.items():
        if name not in shapes:
            raise ModelError(f"{spec.where('gains.' + name)}: unknown gain; known: {', '.join(shapes)}")
        want = len(shapes[name]) if isinstance(shapes[name], tuple) else None
        got = len(value) if isinstance(value, tuple) else None
        if want != got:
            raise ModelError(f"{spec.where('gains.' + name)}: expected {want or 'a number'}, got {value!r}")
    return ControllerParams(gains=replace(base, **spec.gains))  # type: ignore[arg-type]
