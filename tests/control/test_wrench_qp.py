"""Wrench distribution QP, eq. (11)-(17) and Sec. II-E, on seeded two-foot problems."""

import numpy as np
import pytest
from reference import TORO_CONTACTS, solve

from hwbc_cli.control.wrench_qp import WrenchProblem, WrenchQP, WrenchQPError
from hwbc_cli.errors import QPError

MASS, G0, N_JOINTS = 76.4, 9.81, 25
FEAS_TOL = 1e-6  # constraint violation relative to max(1, |F_bal|_inf)
AGREE_TOL = 1e-6  # relative difference of F_bal between backends
SEEDS = range(12)
OTHER_BACKENDS = ("clarabel", "daqp")  # compared with qpOASES, the paper's solver
BACKENDS = ("qpoases", *OTHER_BACKENDS)
Q_DIAG = np.tile([1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0], 2)


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def make_problem(seed, *, yaw=0.1, com_y=0.0, tau_max=400.0, r_scale=1.0, tasks=("int", "com", "pose")):
    """Feet at y = +-0.1 m, CoM 0.8 m above; G_u = adjoint^T of each sole with its yaw folded in."""
    rng = np.random.default_rng(seed)
    x_c = np.array([rng.uniform(-0.01, 0.03), com_y + rng.uniform(-0.01, 0.01), 0.8])
    blocks = []
    for y in (0.1, -0.1):
        p = np.array([rng.uniform(-0.02, 0.02), y, 0.0])
        c, s = np.cos(yaw * rng.uniform(-1, 1)), np.sin(yaw * rng.uniform(-1, 1))
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        blocks.append(np.block([[R, np.zeros((3, 3))], [skew(p - x_c) @ R, R]]))
    G = np.vstack([np.hstack(blocks), 0.3 * rng.standard_normal((N_JOINTS, 12))])
    scale = r_scale * np.concatenate([np.full(3, 10.0), np.full(3, 2.0), np.full(N_JOINTS, 2.0)])
    r_tasks = {k: scale * rng.standard_normal(6 + N_JOINTS) for k in tasks}
    F_des = np.tile([0, 0, MASS * G0 / 2, 0, 0, 0], 2)
    return WrenchProblem(
        G,
        r_tasks,
        np.array([0, 0, MASS * G0, 0, 0, 0]),
        np.full(N_JOINTS, tau_max),
        F_des,
        Q_DIAG.copy(),
        **TORO_CONTACTS,
    )


def replace(p, **kw):
    fields = {k: getattr(p, k) for k in p.__dataclass_fields__}
    return WrenchProblem(**{**fields, **kw})


def assert_feasible(p, sol, friction="pyramid", eq11=True):
    """Eq. (11), (13)-(17) for the returned F_bal, alpha and tau."""
    tol = FEAS_TOL * max(1.0, np.abs(sol.F_bal).max())
    assert np.all(np.isfinite(sol.F_bal)) and np.all(np.isfinite(sol.tau))
    Xi_F = p.G @ sol.F_bal + sum(sol.alpha.get(k, 1.0) * r for k, r in p.r_tasks.items())
    if eq11:
        np.testing.assert_allclose(Xi_F[:6], p.g_u, atol=tol)  # (11)
    np.testing.assert_allclose(sol.tau, -Xi_F[6:], atol=tol)  # (17)
    assert np.all(np.abs(sol.tau) <= p.tau_max + tol)  # (16)
    fx, fy, fz, mx, my, _ = sol.F_bal.reshape(-1, 6).T
    assert np.all(fz >= p.f_min - tol)  # (13)
    if friction == "cone":
        assert np.all(np.hypot(fx, fy) <= p.mu * fz + tol)
    else:
        assert np.all(np.abs(fx) <= p.mu * fz + tol) and np.all(np.abs(fy) <= p.mu * fz + tol)  # (14)
    assert np.all(p.x_min * fz - tol <= -my) and np.all(-my <= p.x_max * fz + tol)  # (15)
    assert np.all(p.y_min * fz - tol <= mx) and np.all(mx <= p.y_max * fz + tol)


@pytest.mark.parametrize("other", OTHER_BACKENDS)
@pytest.mark.parametrize("seed", SEEDS)
def test_backends_agree_and_satisfy_constraints(seed, other):
    p = make_problem(seed)
    a, b = solve(p, "qpoases"), solve(p, other)
    for sol in (a, b):
        assert sol.status == "optimal"
        assert_feasible(p, sol)
    assert np.abs(a.F_bal - b.F_bal).max() <= AGREE_TOL * np.abs(a.F_bal).max()


@pytest.mark.parametrize("other", OTHER_BACKENDS)
@pytest.mark.parametrize("push", [(-60.0, 0, 0, -20.0, 15.0, 0), (-150.0, 0, 0, 0, 0, 0)])
def test_backends_agree_with_active_constraints(push, other):
    """A lateral push and a tilting moment activate friction/CoP rows (the larger push needs relief)."""
    statuses = set()
    for seed in SEEDS:
        p = make_problem(seed)
        r = dict(p.r_tasks)
        r["com"] = r["com"] + np.r_[push, np.zeros(N_JOINTS)]
        p = replace(p, r_tasks=r)
        a, b = solve(p, "qpoases"), solve(p, other)
        assert a.status == b.status
        statuses.add(a.status)
        assert_feasible(p, a)
        assert np.abs(a.F_bal - b.F_bal).max() <= AGREE_TOL * np.abs(a.F_bal).max()
    assert statuses == ({"optimal", "relaxed"} if push[0] > -100 else {"relaxed"})


def test_inactive_inequalities_give_equality_constrained_least_squares():
    p = make_problem(3, r_scale=0.1)
    Qi, G_u = 1.0 / p.Q_diag, p.G[:6]
    b = p.g_u - sum(r[:6] for r in p.r_tasks.values())
    F = p.F_des - Qi * (G_u.T @ np.linalg.solve((G_u * Qi) @ G_u.T, G_u @ p.F_des - b))
    fz = F.reshape(-1, 6)[:, 2]
    assert np.all(fz > p.f_min + 10)  # the analytic solution is strictly inside
    for backend in BACKENDS:
        sol = solve(p, backend)
        assert sol.status == "optimal"
        np.testing.assert_allclose(sol.F_bal, F, rtol=0, atol=1e-8 * np.abs(F).max())


def lateral_push_problem():
    """CoM over the left foot (3:1 load) and a diagonal push: the pyramid splits f_par equally,
    which leaves the light foot inside the pyramid but outside the cone."""
    p = make_problem(0, yaw=0.0, com_y=0.05, r_scale=0.0)
    T = np.array([0.15, 0.15]) * MASS * G0
    x_c = np.array([0, 0.05, 0.8])
    target = [np.r_[T / 2, load * MASS * G0] for load in (0.75, 0.25)]
    feet = [np.array([0, 0.1, 0]), np.array([0, -0.1, 0])]
    moment = sum(np.cross(pf - x_c, f) for pf, f in zip(feet, target, strict=True))
    r = dict(p.r_tasks)
    r["com"] = np.r_[-T, 0.0, -moment, np.zeros(N_JOINTS)]
    G = p.G.copy()
    G[:6] = np.hstack([np.block([[np.eye(3), np.zeros((3, 3))], [skew(pf - x_c), np.eye(3)]]) for pf in feet])
    return replace(p, r_tasks=r, G=G)


def test_cone_differs_from_pyramid_where_the_corner_is_active():
    p = lateral_push_problem()
    pyr, cone = solve(p, "clarabel", "pyramid"), solve(p, "clarabel", "cone")
    assert pyr.status == cone.status == "optimal"
    assert_feasible(p, pyr, "pyramid")
    assert_feasible(p, cone, "cone")
    fx, fy, fz = pyr.F_bal.reshape(-1, 6)[:, :3].T
    assert np.max(np.hypot(fx, fy) / fz) > p.mu[0] * 1.02  # pyramid leaves the cone ...
    assert np.abs(cone.F_bal - pyr.F_bal).max() > 1.0  # ... so the cone solution is a different one


@pytest.mark.parametrize("backend", ["qpoases", "daqp"])
def test_cone_requires_clarabel(backend):
    with pytest.raises(ValueError, match="clarabel"):
        WrenchQP(2, N_JOINTS, ("com",), backend=backend, friction="cone")


@pytest.mark.parametrize("backend", BACKENDS)
def test_moment_outside_the_support_relaxes_the_com_task(backend):
    p = make_problem(1)
    r = dict(p.r_tasks)
    r["com"] = r["com"] + np.r_[0, 0, 0, 500.0, 0, 0, np.zeros(N_JOINTS)]  # needs the CoP beyond the feet
    p = replace(p, r_tasks=r)
    sol = solve(p, backend)
    assert sol.status == "relaxed" and "com" in sol.relaxed
    assert sol.alpha["com"] < 0.5
    assert_feasible(p, sol)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tight_torque_limits_relax_the_task_that_loads_them(backend):
    p = make_problem(2, r_scale=0.0)
    r = dict(p.r_tasks)
    r["int"] = np.r_[np.zeros(6), np.zeros(N_JOINTS)]
    r["int"][6 + 4] = 1500.0  # the interaction task alone asks for 1500 Nm at joint 4
    p = replace(p, r_tasks=r)
    sol = solve(p, backend)
    assert sol.status == "relaxed" and sol.relaxed == ("int",)
    assert sol.alpha["int"] < 0.5
    assert_feasible(p, sol)


def roll_limit(p):
    """Largest roll moment s (bisection) that the feet can supply in the hard problem."""
    lo, hi = 0.0, 400.0
    e = np.r_[0, 0, 0, 1.0, 0, 0, np.zeros(N_JOINTS)]
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        sol = solve(replace(p, r_tasks={"int": 0 * e, "com": mid * e, "pose": 0 * e}), "qpoases")
        lo, hi = (mid, hi) if sol.status == "optimal" else (lo, mid)
    return lo, e


@pytest.mark.parametrize("order", [("pose", "int", "com"), ("com", "int", "pose")])
@pytest.mark.parametrize("backend", BACKENDS)
def test_soft_order_decides_which_task_gives_way(order, backend):
    p = make_problem(4, r_scale=0.0, tau_max=1e4)
    s, e = roll_limit(p)
    p = replace(p, r_tasks={"int": 0 * e, "com": 0.6 * s * e, "pose": 0.6 * s * e})  # 20 % too much
    sol = solve(p, backend, soft_order=order)
    first, last = order[0], order[-1]
    assert sol.status == "relaxed" and sol.relaxed[0] == first
    # ~1 - 0.2/0.6; not exact, since Q (1 per Nm^2 on moments) is not negligible against w = 1e4
    assert sol.alpha[first] == pytest.approx(1 - 0.2 / 0.6, abs=0.03)
    assert sol.alpha[last] > 0.99 and sol.alpha["int"] == pytest.approx(1.0)
    # identical task vectors: only alpha_pose + alpha_com matters, so the reliefs are in the weight
    # ratio w_first / w_last = 100^-2 (entries 0 and 2 of the order)
    assert (1 - sol.alpha[last]) / (1 - sol.alpha[first]) == pytest.approx(1e-4, rel=1e-2)
    assert_feasible(p, sol)


@pytest.mark.parametrize("backend", BACKENDS)
def test_torque_limits_too_tight_for_gravity_use_the_eq11_fallback(backend):
    p = make_problem(5, r_scale=0.0)
    F_min = np.tile([0, 0, 50.0, 0, 0, 0], 2)
    p = replace(p, tau_max=np.full(N_JOINTS, 1.5 * np.abs(p.G[6:] @ F_min).max()))
    sol = solve(p, backend)
    assert sol.status == "relaxed"
    assert np.abs(sol.eq11_residual).max() > 1.0  # gravity cannot be carried in full
    assert_feasible(p, sol, eq11=False)


@pytest.mark.parametrize("backend", BACKENDS)
def test_impossible_problem_raises_qperror_that_saves(backend, tmp_path):
    p = replace(make_problem(6), tau_max=np.full(N_JOINTS, 1.0))  # 50 N per foot already exceeds 1 Nm
    with pytest.raises(QPError) as info:
        solve(p, backend)
    err = info.value
    assert isinstance(err, WrenchQPError)
    assert err.fallback.status == "failed" and np.all(np.isfinite(err.fallback.tau))
    assert np.all(np.abs(err.fallback.tau) <= p.tau_max)
    err.save(tmp_path / "qp.npz")
    q = WrenchProblem.load(tmp_path / "qp.npz")
    np.testing.assert_array_equal(q.G, p.G)
    assert set(q.r_tasks) == set(p.r_tasks)
    np.testing.assert_array_equal(q.r_tasks["com"], p.r_tasks["com"])


def test_problem_without_pose_task_and_bad_shapes():
    p = make_problem(7, tasks=("int", "com"))
    sol = solve(p)
    assert sol.status == "optimal" and set(sol.alpha) == {"int", "com"}
    with pytest.raises(ValueError, match="tau_max"):
        replace(p, tau_max=np.ones(3))


def test_qpoases_prints_nothing(capfd):
    p = make_problem(8)
    qp = WrenchQP(2, N_JOINTS, tuple(p.r_tasks), backend="qpoases")
    assert qp.solve(p).status == "optimal"
    with pytest.raises(QPError):
        qp.solve(replace(p, tau_max=np.full(N_JOINTS, 1e-3)))  # runs every stage
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_qp_check_rejects_non_finite_and_violating_solutions():
    """kernels.qp_result accepts z only if it is finite and every row of A z is within its bounds
    up to tol · max(1, |z + z_d|∞); a rejected z sends FixedWrenchQP to the staged solver."""
    from hwbc_cli.control import kernels

    A, lb, ub = np.eye(2), np.zeros(2), np.ones(2)
    z_d, D, G, r = np.zeros(2), np.ones(2), np.eye(2), np.zeros(2)

    inf = np.full(2, np.inf)

    def ok(z):
        return kernels.qp_result(A, lb, ub, -inf, inf, np.array(z), z_d, D, G, r, 1e-6)[0]

    assert ok([0.5, 0.5]) and ok([1.0 + 5e-7, 0.0])
    assert not ok([1.0 + 2e-6, 0.0]) and not ok([0.5, -2e-6])
    for bad in (np.nan, np.inf, -np.inf):
        assert not ok([bad, 0.5]) and not ok([0.5, bad])
    # the same check covers box bounds on z (the staged solver's alpha in [0, 1])
    z = np.array([0.5, 0.5])
    assert kernels.feasible(A, lb, ub, np.zeros(2), np.ones(2), z, z_d, 1e-6)
    assert not kernels.feasible(A, lb, ub, np.zeros(2), np.array([0.4, 1.0]), z, z_d, 1e-6)


@pytest.mark.parametrize("variant", ["int_over_com", "com_over_int", "hro"])
def test_the_standing_state_is_solved_by_every_backend(robot, variant, caplog):
    """At the standing posture the torque rows of the wrist joints are pure round-off (~5e-17): the
    scaling treats them as zero rows. Scaled up to unit rows with bounds of ~1e17 they made Clarabel
    stop after one iteration and every run start with a failed tick."""
    import dataclasses
    import logging

    from hwbc_cli.control.controller import Controller
    from hwbc_cli.control.params import QP_BACKENDS, for_robot

    q, v = robot.q_stand.copy(), np.zeros(robot.model.nv)
    F = {}
    with caplog.at_level(logging.DEBUG, logger="hwbc_cli"):
        for backend in QP_BACKENDS:
            ctrl = Controller(robot, variant, dataclasses.replace(for_robot(robot.spec), qp_backend=backend))
            res = ctrl.tick(q, v, ctrl.capture_reference(q))
            assert res.qp_status == "optimal", backend
            F[backend] = res.F_bal
    assert not [r for r in caplog.records if r.levelno >= logging.DEBUG and "wrench QP" in r.getMessage()]
    for backend in QP_BACKENDS:  # active-set and interior-point agree to the interior point's tolerance
        np.testing.assert_allclose(F[backend], F["daqp"], rtol=1e-6, atol=1e-6)


def test_negligible_rows_are_zero_rows_with_their_bounds_kept():
    from hwbc_cli.control.wrench_qp.problem import scale

    A_raw = np.array([[2.0, 0.0], [5e-17, -3e-17], [0.0, 0.0]])
    A, lb, ub = scale(
        A_raw, np.array([-1.0, -20.0, -3.0]), np.array([1.0, 20.0, 3.0]), np.ones(2), np.array([1.0, 0.0])
    )
    np.testing.assert_array_equal(A, [[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(lb, [-0.5 - 1.0, -20.0, -3.0])
    np.testing.assert_array_equal(ub, [0.5 - 1.0, 20.0, 3.0])
