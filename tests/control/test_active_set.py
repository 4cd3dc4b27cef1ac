"""The hard stage on the previous tick's active set (kernels.qp_on_active_set): accepted only when it
is the QP's optimum, and then the optimum DAQP finds (the QP is strictly convex: one optimum).

The QPs are the tick's own (FixedWrenchQP's scaled hard stage at near-standing states of every
variant); DAQP solves them cold, from scratch, as the reference.
"""

from __future__ import annotations

from dataclasses import replace

import daqp
import numpy as np
import pytest
from conftest import rel_err

from hwbc_cli.control import kernels
from hwbc_cli.control.controller import Controller
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.control.wrench_qp.backends import DAQP_EQ, DAQP_SETTINGS

# Both sides solve the same KKT system on the same active set, by different factorizations (the
# normal equations with one refinement step against DAQP's): round-off, eps · cond(N Nᵀ) with
# cond up to ~1e7 when the active rows pin every variable; measured ≤ 3e-13 (≤ 5e-15 with cond ~5e3).
Z_REL = 1e-10


def near_standing(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.q_stand.copy()
    q[7:] += rng.uniform(-0.05, 0.05, robot.n)
    return q, 0.05 * rng.normal(size=robot.model.nv)


def cold_daqp(A, lb, ub):
    """z and the rows' multipliers of min ½|z|² s.t. lb ≤ A z ≤ ub, by DAQP from scratch (None if
    it is infeasible)."""
    nx = A.shape[1]
    sense = np.zeros(len(lb), dtype=np.int32)
    sense[lb == ub] = DAQP_EQ
    x, _, flag, info = daqp.solve(
        np.eye(nx), np.zeros(nx), np.ascontiguousarray(A), ub, lb, sense, **DAQP_SETTINGS
    )
    return (np.asarray(x), np.asarray(info["lam"])) if flag == 1 else None


@pytest.fixture(scope="module")
def tick_qps(robot):
    """The tick's scaled hard stage (A, lb, ub) after one tick, per variant, seed and CoM reference
    offset (0 to 8 cm forward and 0 to 4 cm sideways: from no active inequality to several), where
    the hard stage is feasible."""
    out = []
    for variant in VARIANTS:
        ctrl = Controller(robot, variant)
        for seed in range(3):
            for dx in (0.0, 0.04, 0.06, 0.08):
                q, v = near_standing(robot, seed)
                ref = ctrl.capture_reference(q)
                ctrl.tick(q, v, replace(ref, x_c=ref.x_c + np.array([dx, dx / 2, 0.0])))
                tq = ctrl.tick_qp
                if cold_daqp(tq.A, tq.lb, tq.ub) is not None:
                    out.append((variant, seed, tq.A.copy(), tq.lb.copy(), tq.ub.copy()))
    return out


def test_the_optimal_active_set_gives_daqps_optimum(tick_qps):
    with_inequalities = 0
    for variant, seed, A, lb, ub in tick_qps:
        z_ref, lam = cold_daqp(A, lb, ub)
        act = np.zeros(len(lb) + 1, dtype=np.int64)
        kernels.active_set_from_duals(lam, 6, act)
        with_inequalities += act[0] > 6  # more than the six equalities of eq. (11)
        z = np.zeros(A.shape[1])
        assert kernels.qp_on_active_set(A, lb, ub, act, z), (variant, seed)
        assert rel_err(z, z_ref) < Z_REL, (variant, seed)
    assert with_inequalities >= len(tick_qps) // 3


def refuses(A, lb, ub, codes):
    """Whether qp_on_active_set refuses the active set given by codes."""
    act = np.zeros(len(lb) + 1, dtype=np.int64)
    act[0], act[1 : 1 + len(codes)] = len(codes), codes
    return not kernels.qp_on_active_set(A, lb, ub, act, np.zeros(A.shape[1]))


def test_a_wrong_active_set_is_refused(tick_qps):
    """Dropping an active inequality leaves it violated; adding an inactive row at the bound it is
    furthest from gives a multiplier of the wrong sign or violates another row; flipping an active
    row's side gives the wrong sign. Each must be refused, not returned as the optimum."""
    refused = {"drop": 0, "add": 0, "flip": 0}
    for _variant, _seed, A, lb, ub in tick_qps:
        z_ref, lam = cold_daqp(A, lb, ub)
        act = np.zeros(len(lb) + 1, dtype=np.int64)
        kernels.active_set_from_duals(lam, 6, act)
        codes = list(act[1 : 1 + int(act[0])])
        active_rows = {c // 4 for c in codes}
        strong = [c for c in codes[6:] if abs(lam[c // 4]) > 1e-6 * np.abs(lam).max()]

        if strong:  # an inequality that holds the optimum
            c = strong[0]
            refused["drop"] += refuses(A, lb, ub, [x for x in codes if x != c])
            kind = kernels.ACTIVE_LOWER if c % 4 == kernels.ACTIVE_UPPER else kernels.ACTIVE_UPPER
            refused["flip"] += refuses(A, lb, ub, [x if x != c else 4 * (c // 4) + kind for x in codes])
        slack = A @ z_ref
        inactive = [i for i in range(6, len(lb)) if i not in active_rows and np.isfinite(ub[i])]
        i = max(inactive, key=lambda i: ub[i] - slack[i])  # the row with the most room to its upper bound
        refused["add"] += refuses(A, lb, ub, [*codes, 4 * i + kernels.ACTIVE_UPPER])
    cases = len(tick_qps)
    assert refused["add"] == cases
    assert refused["drop"] == refused["flip"] > 0


def test_the_tick_takes_the_guess_only_when_it_is_the_optimum(robot):
    """Two ticks at one state: the first solves with DAQP, the second reuses its active set (no
    solver call) and gives the same F_bal. Then the CoM reference 6 cm ahead, where a contact row
    binds that did not: the old active set is refused and DAQP solves again, to the optimum DAQP
    finds from scratch; the tick after that reuses the new active set."""
    ctrl = Controller(robot, "int_over_com")
    q, v = near_standing(robot, 1)
    ref = ctrl.capture_reference(q)
    first = ctrl.tick(q, v, ref)
    second = ctrl.tick(q, v, ref)
    assert first.timing["qp_solve"] > 0.0 and second.timing["qp_solve"] == 0.0
    assert first.qp_status == second.qp_status == "optimal"
    assert rel_err(second.F_bal, first.F_bal) < Z_REL
    n_before = int(ctrl.tick_qp.act[0])
    ahead = replace(ref, x_c=ref.x_c + np.array([0.06, 0.03, 0.0]))
    third = ctrl.tick(q, v, ahead)
    tq = ctrl.tick_qp
    assert third.timing["qp_solve"] > 0.0 and int(tq.act[0]) > n_before
    z_ref, _ = cold_daqp(tq.A, tq.lb, tq.ub)
    assert third.qp_status == "optimal"
    assert rel_err(third.F_bal, (z_ref + tq.z_d) / tq.D) < Z_REL
    fourth = ctrl.tick(q, v, ahead)
    assert fourth.timing["qp_solve"] == 0.0
    assert rel_err(fourth.F_bal, third.F_bal) < Z_REL
