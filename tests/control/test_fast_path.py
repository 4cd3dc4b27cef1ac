"""The fast tick computes what the straightforward formulas compute (issue "Speed").

The reference below shares no code with the controller's tick: explicit T and np.linalg.inv(T),
M̃ = T⁻ᵀ M T⁻¹ and M̃⁻¹ = inv(M̃), explicit projector matrices N_i (eq. 3) and N_null (eq. 21)
and their regularized forms for the posture damping (tests/reference.py), the task compliances written from DESIGN.md §6
(the hands' with the arm damping floor from an SVD of the hand's joint Jacobian), and G = J_balᵀ diag(R_f, R_f). Its wrench problem
is then solved by `wrench_qp.solve`, the staged solver that tests/test_wrench_qp.py checks on its
own (constraints, analytic solution, agreement of three backends), cold and from scratch; the
tick uses the fixed, in-place, warm-started hard stage instead.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from conftest import N_RANDOM_STATES, random_state, rel_err
from reference import arm_damping_floor, regularized_null_projector_joint, regularized_projector, solve

from hwbc_cli.control.controller import Controller, Reference
from hwbc_cli.control.params import QP_BACKENDS, ControllerParams, com_damping
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.control.wrench_qp import WrenchProblem

# Inputs of the QP (G, N_k J_kᵀ F_k, m g₀, the HRO torque): both sides evaluate the same products
# in another order and with other factorizations (Cholesky of Λ⁻¹ vs explicit inverses of T, M̃
# and Λ⁻¹). Round-off: eps · cond(M̃) · cond(Λ⁻¹) ≈ 1e-16 · 1e3 · 1e2 = 1e-11; measured ≤ 9.5e-12 (r_k; G ≤ 6e-16).
INPUT_REL = 1e-10
# F_bal and τ: the QP's solution is a linear function of its inputs on the active set, so their
# round-off reaches F_bal amplified by the conditioning of the scaled KKT system (Q spans 1e-3..1);
# measured ≤ 1e-11. 1e-9 is round-off, far below the 1e-6 at which backends are called equal.
OUTPUT_REL = 1e-9
SEEDS = range(N_RANDOM_STATES)


def skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def reference_inputs(robot, q, v, ref, variant, params):
    """(G, r_tasks, g_u, tau_after) of the wrench QP from the plain formulas of eq. (3), (9), (10), (21)."""
    model, data = robot.model, robot.model.createData()
    nv, n = model.nv, robot.n
    pin.forwardKinematics(model, data, q, v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    x_c = pin.centerOfMass(model, data, q).copy()
    J_com = pin.jacobianCenterOfMass(model, data, q).copy()
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    R_b = data.oMi[1].rotation.copy()
    T = np.eye(nv)
    T[:3] = J_com
    T[3:6, :6] = np.hstack([np.zeros((3, 3)), R_b])
    T_inv = np.linalg.inv(T)
    M_t = T_inv.T @ M @ T_inv
    M_t_inv = np.linalg.inv(M_t)
    g_t = T_inv.T @ g
    J, pose = {}, {}
    for name, fid in robot.frame_ids.items():
        J[name] = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()
        pose[name] = (data.oMf[fid].translation.copy(), data.oMf[fid].rotation.copy())
    xi = T @ v

    def compliance(p, R, twist, p_d, R_d, K, D, L, B):
        """F = (K (p − p_d) + D ṗ ; R 2 (η I − [ε]×) L ε + R B Rᵀ ω), ε, η of R_dᵀ R with η ≥ 0."""
        c = pin.Quaternion(R_d.T @ R).coeffs()
        eps, eta = (c[:3], c[3]) if c[3] >= 0 else (-c[:3], -c[3])
        m_b = 2.0 * (eta * np.eye(3) - skew(eps)) @ np.diag(L) @ eps
        return np.concatenate(
            [np.diag(K) @ (p - p_d) + np.diag(D) @ twist[:3], R @ m_b + R @ np.diag(B) @ R.T @ twist[3:]]
        )

    gn = params.gains
    hands, feet = list(robot.hands), list(robot.contacts.names)
    hand_gains = (gn.K_hand, gn.D_hand, gn.L_hand, gn.B_hand)
    F_int = np.concatenate([compliance(*pose[h], J[h] @ v, *ref.hands[h], *hand_gains) for h in hands])
    # the interaction task's arm damping floor (docs/DESIGN.md §6): D_i' = D_i + ΔD_i on the hand twist
    floor = params.arm_damping_floor * gn.D_pose
    for i, h in enumerate(hands):
        R_h = pose[h][1]
        D_i = np.zeros((6, 6))
        D_i[:3, :3], D_i[3:, 3:] = np.diag(gn.D_hand), R_h @ np.diag(gn.B_hand) @ R_h.T
        F_int[6 * i : 6 * i + 6] += arm_damping_floor(J[h][:, 6:], D_i, floor) @ (J[h] @ v)
    D_c = com_damping(params, robot.mass)
    F_c = compliance(x_c, R_b, xi[:6], ref.x_c, ref.R_c, gn.K_c, D_c, gn.L_c, gn.B_c)
    tau_K = gn.K_pose * (q[7:] - ref.theta)  # exact projectors
    tau_D = gn.D_pose * v[6:]  # projectors regularized in the interaction rows
    lam = params.posture_damping_reg

    Jt = {k: J[k] @ T_inv for k in J}
    J_bal = np.vstack([Jt[f] for f in feet])
    tasks = {
        "int": (np.vstack([Jt[h] for h in hands]), F_int),
        "com": (np.eye(6, nv), F_c),
        "pose": (np.eye(nv)[6:], tau_K),
    }
    n_bal, n_int = J_bal.shape[0], tasks["int"][0].shape[0]
    if variant == "hro":
        J_th = np.vstack([J_bal, tasks["int"][0]])[:, 6:]
        N_null = np.eye(n) - J_th.T @ np.linalg.inv(J_th @ J_th.T) @ J_th
        N_null_reg = regularized_null_projector_joint(J_th, np.arange(n_bal, n_bal + n_int), lam)
        r = {k: tasks[k][0].T @ tasks[k][1] for k in ("int", "com")}
        tau_after = -N_null @ tau_K - N_null_reg @ tau_D
    else:
        order = ("int", "com", "pose") if variant == "int_over_com" else ("com", "int", "pose")
        r, J_aug = {}, J_bal
        for k in order:
            N = np.eye(nv) - J_aug.T @ np.linalg.inv(J_aug @ M_t_inv @ J_aug.T) @ J_aug @ M_t_inv
            r[k] = N @ tasks[k][0].T @ tasks[k][1]
            J_aug = np.vstack([J_aug, tasks[k][0]])
        # J_aug is now [J_bal; J_2; J_3; J_pose]: the posture damping's projector uses the first three
        int_rows = n_bal + (0 if order[0] == "int" else 6) + np.arange(n_int)
        N_reg = regularized_projector(J_aug[: n_bal + n_int + 6], M_t_inv, int_rows, lam)
        r["pose"] = r["pose"] + N_reg @ tasks["pose"][0].T @ tau_D
        tau_after = np.zeros(n)
    X = [np.kron(np.eye(2), pose[f][1]) for f in feet]  # diag(R_f, R_f)
    G = np.hstack([Jt[f].T @ X_f for f, X_f in zip(feet, X, strict=True)])
    return G, r, g_t[:6], tau_after


def perturbed_reference(robot, ctrl, q, seed, s=1.0):
    """References up to s · (5 cm, 0.1 rad) away from the current poses: every task wrench is nonzero."""
    rng = np.random.default_rng(1000 + seed)
    base = ctrl.capture_reference(q)
    hands = {
        h: (p + s * rng.uniform(-0.05, 0.05, 3), pin.exp3(s * 0.1 * rng.normal(size=3)) @ R)
        for h, (p, R) in base.hands.items()
    }
    return Reference(
        x_c=base.x_c + s * rng.uniform(-0.03, 0.03, 3),
        R_c=pin.exp3(s * 0.05 * rng.normal(size=3)) @ base.R_c,
        hands=hands,
        theta=base.theta + s * rng.uniform(-0.1, 0.1, robot.n),
    )


@pytest.fixture(scope="module")
def controllers(robot):
    """One controller per variant, reused across the seeds, so the warm start carries over."""
    return {v: Controller(robot, v) for v in VARIANTS}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_fast_tick_equals_the_straightforward_formulas(robot, controllers, variant, seed):
    ctrl = controllers[variant]
    qpos, qvel = random_state(robot, seed)
    q, v = robot.state_map.to_pin(qpos, qvel)
    # Near standing (joints ±0.05 rad off, small velocities and reference offsets) the hard QP is
    # feasible and the fixed hard stage answers; at the conftest states the later stages run.
    near = seed % 2 == 0
    if near:
        rng = np.random.default_rng(seed)
        q = robot.q_stand.copy()
        q[7:] += rng.uniform(-0.05, 0.05, robot.n)
        v = 0.05 * rng.normal(size=robot.model.nv)
    ref = perturbed_reference(robot, ctrl, q, seed, 0.3 if near else 1.0)
    res = ctrl.tick(q, v, ref)
    seen_G, seen_r, seen_g_u, seen_tau_after = ctrl.qp_inputs()  # what the tick gave the wrench QP
    G, r, g_u, tau_after = reference_inputs(robot, q, v, ref, variant, ctrl.params)
    assert rel_err(seen_G, G) < INPUT_REL
    assert set(seen_r) == set(r)
    for k in r:
        assert rel_err(seen_r[k], r[k]) < INPUT_REL, k
    assert rel_err(seen_g_u, g_u) < INPUT_REL
    assert rel_err(seen_tau_after, tau_after) < INPUT_REL

    problem = WrenchProblem(G=G, r_tasks=r, g_u=g_u, **ctrl._qp_consts)
    sol = solve(problem, ctrl.params.qp_backend)
    if near:
        assert res.qp_status == "optimal"
    assert res.qp_status == sol.status
    tol = OUTPUT_REL
    if sol.status == "relaxed":  # the staged solver's relaxed stages can be ill-posed at a far state
        tol = max(tol, 10.0 * round_off_sensitivity(problem, r, ctrl.params.qp_backend, sol))
    assert rel_err(res.F_bal, sol.F_bal) < tol
    assert rel_err(res.tau, sol.tau + tau_after) < tol


def round_off_sensitivity(problem, r, backend, sol):
    """How far the staged solver's F_bal moves when the task columns move by round-off (1e-13
    relative, 8 seeded nudges): the most any two correct implementations of the tick can be held to. At most
    of the relaxed states it is round-off; with the arm damping floor (issue 37) one of them (TORO,
    Int-over-CoM, seed 1: σ_min = 0.046, F_int ~200 N) has two relaxed optima 1.16e-4 apart that round-off
    chooses between."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(8):
        nudged = {k: x * (1.0 + 1e-13 * rng.normal(size=x.shape)) for k, x in r.items()}
        worst = max(worst, rel_err(solve(replace(problem, r_tasks=nudged), backend).F_bal, sol.F_bal))
    return worst


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_every_backend_runs_the_fast_tick_like_the_staged_solver(robot, backend):
    """The fixed hard stage of each backend gives the staged solver's F_bal over a short sequence."""
    ctrl = Controller(robot, "int_over_com", ControllerParams(qp_backend=backend))
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = robot.q_stand.copy()
        q[7:] += rng.uniform(-0.05, 0.05, robot.n)
        v = 0.05 * rng.normal(size=robot.model.nv)
        ref = perturbed_reference(robot, ctrl, q, 0, 0.3)
        res = ctrl.tick(q, v, ref)
        G, r, g_u, _ = reference_inputs(robot, q, v, ref, "int_over_com", ctrl.params)
        sol = solve(WrenchProblem(G=G, r_tasks=r, g_u=g_u, **ctrl._qp_consts), backend)
        assert res.qp_status == sol.status == "optimal"
        tol = OUTPUT_REL if backend != "clarabel" else 1e-6  # interior point: its own tolerance
        assert rel_err(res.F_bal, sol.F_bal) < tol


def test_pinocchio_fills_both_triangles_of_the_inverse_inertia(robot, pin_data):
    """dynamics.compute uses computeMinverse's matrix as is (pinocchio ≥ 3 fills it symmetric)."""
    for seed in SEEDS:
        q, _ = robot.state_map.to_pin(*random_state(robot, seed))
        M_inv = pin.computeMinverse(robot.model, pin_data, q)
        assert np.array_equal(M_inv, M_inv.T)
