"""The wrench QP with ψ = 3 (two soles and a hand point contact, model/contacts.py) against explicit
solutions: the statics of a symmetric stance, and the closed form of the equality-constrained QP."""

from __future__ import annotations

import numpy as np
from reference import solve

from hwbc_cli.control.wrench_qp import WrenchProblem
from hwbc_cli.model.contacts import Contact, ContactSet
from hwbc_cli.model.supports import POINT_Q_DIAG

MASS, G0, N_JOINTS = 76.4, 9.81, 25
WEIGHT = MASS * G0
SOLE_X, SOLE_Y = (-0.07, 0.13), (-0.045, 0.045)
X_C = np.array([0.16, 0.0, 0.85])  # the CoM 3 cm beyond the toes (x = 0.13), on the symmetry plane
P_SOLES = (np.array([0.0, -0.09, 0.0]), np.array([0.0, 0.09, 0.0]))
P_HAND = np.array([0.45, 0.0, 1.1])


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def contact_set(mu: float, sole_rect: bool = True) -> ContactSet:
    x, y = (SOLE_X, SOLE_Y) if sole_rect else ((0.0, 0.0), (0.0, 0.0))
    soles = tuple(Contact(n, n, x, y, mu, 50.0) for n in ("sole_r", "sole_l"))
    hand = Contact("hand_r", "hand_r_contact", (0.0, 0.0), (0.0, 0.0), mu, 10.0, floor=False, f_des=20.0,
                   Q_diag=POINT_Q_DIAG)  # fmt: skip
    return ContactSet((*soles, hand))


def problem(cset: ContactSet, seed: int = 0) -> WrenchProblem:
    """Contact frames aligned with W; G_u the adjoint of each contact about the CoM (DESIGN.md §5), the
    joint rows random with torque limits that never bind; no task wrenches (a robot at rest)."""
    rng = np.random.default_rng(seed)
    blocks = [
        np.block([[np.eye(3), np.zeros((3, 3))], [skew(p - X_C), np.eye(3)]]) for p in (*P_SOLES, P_HAND)
    ]
    G = np.vstack([np.hstack(blocks), 0.3 * rng.standard_normal((N_JOINTS, 18))])
    return WrenchProblem(
        G, {"int": np.zeros(6 + N_JOINTS), "com": np.zeros(6 + N_JOINTS)}, np.array([0, 0, WEIGHT, 0, 0, 0]),
        np.full(N_JOINTS, 1e5), cset.desired_wrenches(WEIGHT), cset.q_diag((1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0)),
        **cset.qp_constants(),
    )  # fmt: skip


def test_desired_wrenches_give_the_hand_its_f_des_and_share_the_rest() -> None:
    F = contact_set(0.4).desired_wrenches(WEIGHT).reshape(3, 6)
    np.testing.assert_allclose(F[:, 2], [(WEIGHT - 20.0) / 2, (WEIGHT - 20.0) / 2, 20.0])
    assert not F[:, [0, 1, 3, 4, 5]].any()
    soles = ContactSet(contact_set(0.4).contacts[:2])  # the robot's own set: weight / ψ, the paper's
    np.testing.assert_array_equal(soles.desired_wrenches(WEIGHT), np.tile([0, 0, WEIGHT / 2, 0, 0, 0], 2))


def test_symmetric_stance_hand_force_from_statics() -> None:
    """Three point contacts without friction: the vertical forces are statically determined. Moments
    about the CoM: the equal soles at x = 0 and the hand at x_h carry m g, with x_h f_h = m g x_c."""
    sol = solve(problem(contact_set(mu=1e-9, sole_rect=False)))
    assert sol.status == "optimal"
    F = sol.F_bal.reshape(3, 6)
    f_h = WEIGHT * X_C[0] / P_HAND[0]
    np.testing.assert_allclose(F[:, 2], [(WEIGHT - f_h) / 2, (WEIGHT - f_h) / 2, f_h], rtol=1e-6)
    assert np.abs(F[:, [0, 1, 3, 4, 5]]).max() < 1e-4  # no friction, point contacts: forces only


def test_three_contact_qp_equals_the_closed_form() -> None:
    """With its active set, the QP is min (F − F_d)ᵀ W (F − F_d) s.t. A F = b, solved by
    F = F_d + W⁻¹Aᵀ λ, λ = (A W⁻¹Aᵀ)⁻¹ (b − A F_d): eq. (11), the hand's point-contact rows
    (m_x = m_y = 0) and its friction row f_x = −μ f_z (moments cost 1e3 times forces, so the QP leans
    on the hand's friction at 1.1 m height before it tilts the soles' CoP). The closed form is the
    optimum if the friction row's multiplier is >= 0 (it holds the QP back) and no other row binds."""
    cset = contact_set(mu=0.4)
    p = problem(cset)
    sol = solve(p)
    assert sol.status == "optimal"
    E = np.zeros((3, 18))
    E[0, 15], E[1, 16] = 1.0, 1.0  # the hand's m_x, m_y
    E[2, 12], E[2, 14] = 1.0, 0.4  # f_x + μ f_z = 0: the hand's friction at its limit (backwards)
    A, b = np.vstack([p.G[:6], E]), np.concatenate([p.g_u, np.zeros(3)])
    W_inv = 1.0 / p.Q_diag
    lam = np.linalg.solve((A * W_inv) @ A.T, b - A @ p.F_des)
    F = p.F_des + W_inv * (A.T @ lam)
    assert lam[-1] > 0  # KKT: f_x + μ f_z >= 0 is active with a positive multiplier
    np.testing.assert_allclose(sol.F_bal, F, atol=1e-6 * np.abs(F).max())
    fx, fy, fz, mx, my, _ = F.reshape(3, 6).T  # the closed form is the optimum only if nothing else binds
    assert np.all(fz > cset.array("f_min")) and np.all(np.abs(fy) < 0.4 * fz)
    assert np.all(np.abs(fx[:2]) < 0.4 * fz[:2])  # the soles' friction does not bind, the hand's does
    assert np.all(SOLE_X[0] * fz[:2] < -my[:2]) and np.all(-my[:2] < SOLE_X[1] * fz[:2])
    mirror = np.array([1, -1, 1, -1, 1, -1])  # sole_l is sole_r mirrored in the x-z plane
    np.testing.assert_allclose(F[:6], F[6:12] * mirror, atol=1e-6 * np.abs(F).max())
    # the hand carries more than the toes allow the soles to leave out: x_c is beyond them
    assert fz[2] > WEIGHT * (X_C[0] - SOLE_X[1]) / (P_HAND[0] - SOLE_X[1])
