"""Every level of the default controller is exactly strict (issue 37): the posture torque the tick
computes produces no acceleration in the balancing, interaction and CoM task spaces.

For the hierarchical variants the posture column is r_pose = N_4 J_poseᵀ τ_pose (eq. 3, 10) with
J_aug = [J_bal; J_2; J_3], and J_aug M̃⁻¹ N_4 = 0 is what the projector promises: the acceleration
J_aug M̃⁻¹ r_pose of the posture's generalized force must vanish, relative to the acceleration
J_aug M̃⁻¹ J_poseᵀ τ_pose the unprojected torque would give. HRO's N_null (eq. 21) is the paper's
joint-space projector, not a dynamically consistent one: what it promises is that the posture
torque has no component in the range of the tasks' joint rows, J_θ N_null τ_pose = 0 (J_θ: the
joint columns of [J̃_bal; J̃_int]), relative to J_θ τ_pose.

The regularized damping projector (controller.posture_damping_reg = λ > 0, the default until issue
37) breaks both by design: its damping part acts along the interaction task's range. The states are
seeded, as in tests/control/test_fast_path.py: half near the stance (the hard QP stage answers),
half the conftest random states (joints ±0.8 rad), moving, with references off the current poses.
Round-off of the two sides (Cholesky of the tick's factor vs explicit T M⁻¹ Tᵀ): ≤ 1e-16 · cond(M̃)
· cond(Λ⁻¹) ≈ 1e-11; 1e-9 as the issue asks.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import random_state
from reference import M_t_inv
from test_fast_path import perturbed_reference

from hwbc_cli.control.controller import Controller
from hwbc_cli.control.params import for_robot
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.model.robot import load_robot

STRICT_REL = 1e-9
SEEDS = range(20)
ROBOTS = ("toro", "talos")


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ROBOTS}


def posture_leak(ctrl: Controller, q: np.ndarray, v: np.ndarray, seed: int) -> float:
    """One tick at (q, v): the posture torque's task-space acceleration (HRO: its task-range
    component) relative to the unprojected torque's."""
    robot = ctrl.robot
    ref = perturbed_reference(robot, ctrl, q, seed)
    res = ctrl.tick(q, v, ref)
    _, r, _, tau_after = ctrl.qp_inputs()
    d = res.dyn
    g = ctrl.params.gains
    tau_pose = g.K_pose * (q[7:] - ref.theta) + g.D_pose * v[6:]
    n_bal = 6 * len(ctrl.contacts)
    J_bal, J_int = d.J_t_stack[:n_bal], d.J_t_stack[n_bal:]
    nv = robot.model.nv
    if not ctrl.variant.projected:
        J_th = np.vstack([J_bal, J_int])[:, 6:]
        return float(np.linalg.norm(J_th @ tau_after) / np.linalg.norm(J_th @ tau_pose))
    J_aug = np.vstack([J_bal, J_int, np.eye(6, nv)])  # the rows' order does not change the span
    A = J_aug @ M_t_inv(d)
    u = np.concatenate([np.zeros(6), tau_pose])
    return float(np.linalg.norm(A @ r["pose"]) / np.linalg.norm(A @ u))


def state(robot, seed):
    qpos, qvel = random_state(robot, seed)
    q, v = robot.state_map.to_pin(qpos, qvel)
    if seed % 2 == 0:
        rng = np.random.default_rng(seed)
        q = robot.q_stand.copy()
        q[7:] += rng.uniform(-0.05, 0.05, robot.n)
        v = 0.3 * rng.normal(size=robot.model.nv)
    return q, v


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_posture_torque_moves_no_higher_task(robots, name, variant):
    robot = robots[name]
    ctrl = Controller(robot, variant)
    assert ctrl.params.posture_damping_reg == 0.0  # the default is the paper's exact projection
    assert ctrl.params.arm_damping_floor > 0.0  # with the interaction task's own damping floor
    leaks = [posture_leak(ctrl, *state(robot, seed), seed) for seed in SEEDS]
    assert max(leaks) <= STRICT_REL, f"worst seed {int(np.argmax(leaks))}: {max(leaks):.2e}"


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_regularized_posture_damping_is_not_strict(robots, variant):
    """The check can fail: λ = 0.01 (the old default) leaks posture damping into the interaction
    task's range, far above round-off."""
    robot = robots["toro"]
    ctrl = Controller(robot, variant, replace(for_robot(robot.spec), posture_damping_reg=0.01))
    leaks = [posture_leak(ctrl, *state(robot, seed), seed) for seed in SEEDS[:4]]
    assert min(leaks) > 1e3 * STRICT_REL
