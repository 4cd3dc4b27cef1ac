"""Compiled (numba) kernels of the controller tick: the arithmetic behind dynamics.py, tasks.py,
hierarchy.py and wrench_qp/ (the one implementation of each formula; those modules
call it), without the ~100 small numpy calls per tick that cost more than their arithmetic
(issue "Speed", benchmarks/).

Each kernel takes and returns plain float64 arrays. They are compiled on first use and cached on
disk (numba `cache=True`, in __pycache__ or numba's user cache), so only the first run on a machine
pays the compile time (30-40 s; `make install` pays it). NUMBA_DISABLE_JIT=1 runs them as plain
Python. tests/control/test_fast_path.py holds the tick to the explicit formulas (explicit projectors,
explicit inverses) at seeded random states.

fastmath allows reassociation and fused multiply-adds only (no assumptions about NaN or inf), so
reductions vectorize; the results differ from a fixed summation order by round-off.

Notation as in dynamics.py: nv = 6 + n, J (6k, nv) LOCAL_WORLD_ALIGNED frame Jacobians, the feet
first; T, T⁻¹ the CoM-coordinate transform; J̃ = J T⁻¹; M̃⁻¹ = T M⁻¹ Tᵀ.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

# Compiled once per machine and cached; numpy semantics for 1/0 (inf, no exception), no bounds checks.
kernel = njit(
    cache=True, nogil=True, error_model="numpy", boundscheck=False, fastmath={"reassoc", "contract"}
)


@kernel
def base_rotation(quat):
    """R of a unit quaternion (x, y, z, w) (pinocchio's order), written as Eigen's toRotationMatrix."""
    x, y, z, w = quat[0], quat[1], quat[2], quat[3]
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1.0 - (tyy + tzz), txy - twz, txz + twy
    R[1, 0], R[1, 1], R[1, 2] = txy + twz, 1.0 - (txx + tzz), tyz - twx
    R[2, 0], R[2, 1], R[2, 2] = txz - twy, tyz + twx, 1.0 - (txx + tyy)
    return R


@kernel
def frame_jacobians(J_joint, H, support):
    """The frames' LOCAL_WORLD_ALIGNED Jacobians (6k, nv), as pinocchio's getFrameJacobian: from the
    joint Jacobians J_joint (6, nv) in the world frame (spatial velocity at W's origin, after
    computeJointJacobians), on each frame's supporting columns: v_p = v_O + ω × p = v_O − p × ω."""
    k, nv = support.shape
    J = np.empty((6 * k, nv))
    _frame_jacobians_into(J_joint, H, support, J)
    return J


@kernel
def _frame_jacobians_into(J_joint, H, support, J):
    """frame_jacobians into J."""
    k, nv = support.shape
    J[:] = 0.0
    for f in range(k):
        p0, p1, p2 = H[f, 0, 3], H[f, 1, 3], H[f, 2, 3]
        r = 6 * f
        for c in range(nv):
            if support[f, c]:
                w0, w1, w2 = J_joint[3, c], J_joint[4, c], J_joint[5, c]
                J[r, c] = J_joint[0, c] - (p1 * w2 - p2 * w1)
                J[r + 1, c] = J_joint[1, c] - (p2 * w0 - p0 * w2)
                J[r + 2, c] = J_joint[2, c] - (p0 * w1 - p1 * w0)
                J[r + 3, c], J[r + 4, c], J[r + 5, c] = w0, w1, w2


@kernel
def _frame_placements_into(oMf, fids, H):
    """H (k, 4, 4) of the frames fids from oMf (nframes, 12): pinocchio's data.oMf as stored, per frame
    the rotation column by column, then the translation (dynamics.PinocchioViews)."""
    H[:] = 0.0
    for f in range(fids.shape[0]):
        row = oMf[fids[f]]
        for i in range(3):
            H[f, i, 0], H[f, i, 1], H[f, i, 2], H[f, i, 3] = row[i], row[i + 3], row[i + 6], row[9 + i]
        H[f, 3, 3] = 1.0


@kernel
def _rows_times(A, B, out, add):
    """out (+)= A B, row by row as sums of B's rows (the inner loop runs over contiguous memory); for
    the small products of the tick, where a BLAS call costs more than its arithmetic."""
    m, p = A.shape
    n = B.shape[1]
    for i in range(m):
        o = out[i]
        if not add:
            for j in range(n):
                o[j] = 0.0
        for k in range(p):
            a = A[i, k]
            b = B[k]
            for j in range(n):
                o[j] += a * b[j]


@kernel
def _times_vector(A, x, out):
    """out = A x (A's rows contiguous)."""
    m, n = A.shape
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        out[i] = s


@kernel
def com_coordinates(J_joint, oMf, fids, support, J_com, com, q, v):
    """The frame placements H (_frame_placements_into), the frame Jacobians J (frame_jacobians), the CoM
    position x_c (a copy of com), the base orientation R_base (from q's quaternion), the first six
    rows T₆ of T and of T⁻¹ (closed form; both are I below), J̃ = J T⁻¹, the frame twists J v and ξ = T v.

    ẋ_c = A_l v_lin + A_a ω_b + A_θ θ̇ (the rows of J_com) with A_l = R_base: the CoM moves rigidly
    with the base translation, and pinocchio's v_lin is in the base frame, so A_l⁻¹ = R_baseᵀ.
    T and T⁻¹ differ from I only in their first six rows.
    """
    k, nv = support.shape
    H, J, J_t = np.empty((k, 4, 4)), np.empty((6 * k, nv)), np.empty((6 * k, nv))
    x_c, R_base, T6, T_inv6 = np.empty(3), np.empty((3, 3)), np.empty((6, nv)), np.empty((6, nv))
    twists, xi = np.empty(6 * k), np.empty(nv)
    _com_coordinates_into(
        J_joint, oMf, fids, support, J_com, com, q, v, H, J, x_c, R_base, T6, T_inv6, J_t, twists, xi
    )
    return H, J, x_c, R_base, T6, T_inv6, J_t, twists, xi


@kernel
def _com_coordinates_into(
    J_joint, oMf, fids, support, J_com, com, q, v, H, J, x_c, R_base, T6, T_inv6, J_t, twists, xi
):
    """com_coordinates into the given arrays (the tick's buffer: no temporaries)."""
    _frame_placements_into(oMf, fids, H)
    _frame_jacobians_into(J_joint, H, support, J)
    R_base[:] = base_rotation(q[3:7])
    nv = J.shape[1]
    Rt = R_base.T.copy()
    T6[:] = 0.0  # the first six rows of T (the others are [0 I])
    T6[:3] = J_com
    T6[3:6, 3:6] = R_base
    # Rows 0..2 of T⁻¹: −A_l⁻¹ [A_l A_a A_θ] with A_l⁻¹ = Rᵀ, then the A_l block → Rᵀ and the A_a
    # block → −Rᵀ A_a Rᵀ (the base angular velocity is in W: ω_b = Rᵀ ω_c).
    T_inv6[:] = 0.0
    top = T_inv6[:3]
    _rows_times(Rt, J_com, top, False)
    for i in range(3):
        for j in range(nv):
            top[i, j] = -top[i, j]
        a0, a1, a2 = top[i, 3], top[i, 4], top[i, 5]
        for j in range(3):
            top[i, j] = Rt[i, j]
            top[i, 3 + j] = a0 * Rt[0, j] + a1 * Rt[1, j] + a2 * Rt[2, j]
    T_inv6[3:6, 3:6] = Rt
    xi[:] = v
    _times_vector(T6, v, xi[:6])
    _times_vector(J, v, twists)
    x_c[:] = com
    _to_com_coordinates_into(J, T_inv6, J_t)


@kernel
def mass_factor(M, parent):
    """The sparse factorization M = Lᵀ D L of the joint-space inertia (Featherstone's LTDL, RBDA
    §6.5): L unit lower triangular with L[i, j] ≠ 0 only where dof j is an ancestor of dof i
    (parent[i]: the dof's parent dof, −1 for the root), so the kinematic tree causes no fill-in.
    Reads M's upper triangle (crba's) on the tree's nonzeros only. Returns one (nv, nv) array: D on
    the diagonal, L below it (zero elsewhere); an empty array if M is not positive definite."""
    nv = M.shape[0]
    A = np.zeros((nv, nv))
    for k in range(nv):
        A[k, k] = M[k, k]
        i = parent[k]
        while i >= 0:
            A[k, i] = M[i, k]
            i = parent[i]
    for k in range(nv - 1, -1, -1):
        d = A[k, k]
        if not d > 0.0:  # also catches NaN
            return np.empty((0, 0))
        i = parent[k]
        while i >= 0:
            a = A[k, i] / d
            j = i
            while j >= 0:
                A[i, j] -= a * A[k, j]
                j = parent[j]
            A[k, i] = a
            i = parent[i]
    return A


@kernel
def _solve_factor_T(A, parent, X):
    """X ← L⁻ᵀ X in place for the factor A of mass_factor (X (nv, c): one right-hand side per column;
    the rows of X are contiguous, so the inner loop runs over them)."""
    nv, c = X.shape
    for k in range(nv - 1, -1, -1):
        i = parent[k]
        while i >= 0:
            a = A[k, i]
            for j in range(c):
                X[i, j] -= a * X[k, j]
            i = parent[i]


@kernel
def to_com_coordinates(K, T_inv):
    """K T⁻¹ for rows K in pinocchio coordinates: T⁻¹ is I outside its first six rows (T_inv: T⁻¹ or
    only those rows)."""
    out = np.empty(K.shape)
    _to_com_coordinates_into(K, T_inv, out)
    return out


@kernel
def _to_com_coordinates_into(K, T_inv, out):
    """to_com_coordinates into out."""
    out[:] = K
    out[:, :6] = 0.0
    _rows_times(np.ascontiguousarray(K[:, :6]), T_inv[:6], out, True)


@kernel
def quat_of(m):
    """Unit quaternion (x, y, z, η ≥ 0) of a rotation matrix (Shepperd), the one implementation."""
    m00, m01, m02 = m[0, 0], m[0, 1], m[0, 2]
    m10, m11, m12 = m[1, 0], m[1, 1], m[1, 2]
    m20, m21, m22 = m[2, 0], m[2, 1], m[2, 2]
    tr = m00 + m11 + m22
    if tr >= max(m00, m11, m22):
        w = 0.5 * math.sqrt(1.0 + tr)
        f = 0.25 / w
        x, y, z = (m21 - m12) * f, (m02 - m20) * f, (m10 - m01) * f
    elif m00 >= m11 and m00 >= m22:
        x = 0.5 * math.sqrt(1.0 + m00 - m11 - m22)
        f = 0.25 / x
        w, y, z = (m21 - m12) * f, (m01 + m10) * f, (m02 + m20) * f
    elif m11 >= m22:
        y = 0.5 * math.sqrt(1.0 - m00 + m11 - m22)
        f = 0.25 / y
        w, x, z = (m02 - m20) * f, (m01 + m10) * f, (m12 + m21) * f
    else:
        z = 0.5 * math.sqrt(1.0 - m00 - m11 + m22)
        f = 0.25 / z
        w, x, y = (m10 - m01) * f, (m02 + m20) * f, (m12 + m21) * f
    if w < 0.0:
        return -x, -y, -z, -w
    return x, y, z, w


@kernel
def cartesian_wrench(p, R, twist, p_d, R_d, gains, out):
    """The Cartesian compliance of tasks.py into out (6,): gains (4, 3) = rows K, D (W axes), L, B (R's axes)."""
    E = np.empty((3, 3))  # R_dᵀ R
    for i in range(3):
        for j in range(3):
            E[i, j] = R_d[0, i] * R[0, j] + R_d[1, i] * R[1, j] + R_d[2, i] * R[2, j]
    x, y, z, eta = quat_of(E)
    a, b, c = gains[2, 0] * x, gains[2, 1] * y, gains[2, 2] * z  # L ε
    m = np.empty(3)
    m[0] = 2.0 * (eta * a - y * c + z * b)
    m[1] = 2.0 * (eta * b - z * a + x * c)
    m[2] = 2.0 * (eta * c - x * b + y * a)
    for i in range(3):  # + B Rᵀ ω
        m[i] += gains[3, i] * (R[0, i] * twist[3] + R[1, i] * twist[4] + R[2, i] * twist[5])
    for i in range(3):
        out[i] = gains[0, i] * (p[i] - p_d[i]) + gains[1, i] * twist[i]
        out[3 + i] = R[i, 0] * m[0] + R[i, 1] * m[1] + R[i, 2] * m[2]


# σ_g² of the arm damping floor (docs/DESIGN.md §6): a singular value of the hand's joint Jacobian
# below σ_g = 0.01 counts as σ_g, so the floor's task-space damping δ / σ² stays finite (≤ 1e4 δ) at an
# exact singularity; only a guard of the division, the paper's paths stay above σ = 0.04.
ARM_SIGMA2_GUARD = 1e-4


# Jacobi rotations stop below this relative size of an off-diagonal entry, |a_pq| ≤ JACOBI_TOL ·
# sqrt(|a_pp a_qq|) (Demmel-Veselić: small eigenvalues and their vectors to relative accuracy), and a
# decomposition takes at most JACOBI_SWEEPS sweeps (cold from I: 6-8; warm from the last tick: 1-2).
JACOBI_TOL, JACOBI_SWEEPS = 1e-13, 50


# The warm start of the arm damping floor's eigenvectors is re-orthonormalized every this many ticks:
# rotated every tick it drifts from orthonormal by ~4e-16 to 8e-16 per tick (2.5e-11 after 60 000 decompositions
# without it), so 64 ticks keep it at round-off for ~1/64 of the cost of doing it every tick.
ARM_RENORM_TICKS = 64


@kernel
def _orthonormalize6(U):
    """Modified Gram-Schmidt on the columns of U (6, 6), in place."""
    for k in range(6):
        for m in range(k):
            t = 0.0
            for a in range(6):
                t += U[a, m] * U[a, k]
            for a in range(6):
                U[a, k] -= t * U[a, m]
        t = 0.0
        for a in range(6):
            t += U[a, k] * U[a, k]
        t = 1.0 / math.sqrt(t)
        for a in range(6):
            U[a, k] *= t


@kernel
def gram_eigen6(J, cols, U, renorm, work):
    """The eigendecomposition J_c J_cᵀ = U diag(w) Uᵀ of the Gram matrix of J's columns cols (J: 6
    rows) by cyclic Jacobi rotations, warm-started from U (in: a guess of the eigenvectors, e.g. the
    last tick's or I, re-orthonormalized first if renorm; out: the eigenvectors as columns). It
    rotates A = (Uᵀ J_c)(Uᵀ J_c)ᵀ to diagonal; a hand's J_θ J_θᵀ changes little from one tick to the
    next, so from the last tick's U one or two sweeps finish it, a fraction of a LAPACK call's cost
    (numba's eigh: ~6 µs here, most of it copies and workspace queries). work (6, ≥ 7 + len(cols)):
    scratch; the eigenvalues (unordered) are returned in work[:, 6]."""
    if renorm:
        _orthonormalize6(U)
    nc = cols.shape[0]
    A = work[:, :6]
    B = work[:, 7 : 7 + nc]  # Uᵀ J_c
    for k in range(6):
        for c in range(nc):
            j = cols[c]
            t = 0.0
            for a in range(6):
                t += U[a, k] * J[a, j]
            B[k, c] = t
    for k in range(6):
        for m in range(k, 6):
            t = 0.0
            for c in range(nc):
                t += B[k, c] * B[m, c]
            A[k, m] = t
            A[m, k] = t
    tol2 = JACOBI_TOL * JACOBI_TOL
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for p in range(5):
            for q in range(p + 1, 6):
                apq = A[p, q]
                if apq * apq <= tol2 * abs(A[p, p] * A[q, q]):
                    continue
                rotated = True
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                A[p, p] -= t * apq  # A ← Gᵀ A G (Rutishauser's form, A kept symmetric), U ← U G
                A[q, q] += t * apq
                A[p, q] = 0.0
                A[q, p] = 0.0
                for k in range(6):
                    if k != p and k != q:
                        akp, akq = A[k, p], A[k, q]
                        A[k, p] = c * akp - sn * akq
                        A[p, k] = A[k, p]
                        A[k, q] = sn * akp + c * akq
                        A[q, k] = A[k, q]
                for k in range(6):
                    ukp, ukq = U[k, p], U[k, q]
                    U[k, p] = c * ukp - sn * ukq
                    U[k, q] = sn * ukp + c * ukq
        if not rotated:
            break
    for k in range(6):
        work[k, 6] = A[k, k]


@kernel
def arm_damping_floor(J_h, cols, R, twist, gains, floor, U, renorm, work, out):
    """out += ΔD ẋ, the interaction task's damping floor of one hand (docs/DESIGN.md §6): J_h (6, nv)
    the hand's LWA Jacobian in pinocchio coordinates, cols its joint columns J_θ (≥ 6: the joints
    that carry the hand; any superset, the other columns are zero), R its rotation, twist ẋ = J_h v,
    gains (4, 3) the compliance rows K, D, L, B (D in W axes, B in the hand's axes), floor δ
    [N·m·s/rad]. With J_θ J_θᵀ = Σ σ_k² u_k u_kᵀ and d_k = u_kᵀ D_i u_k (D_i = diag(D, R B Rᵀ)):
    ΔD = Σ e_k u_k u_kᵀ, e_k = max(0, δ / max(σ_k², σ_g²) − d_k), so the joint damping
    σ_k² (d_k + e_k) the hand task gives direction v_k is at least δ. U (6, 6): the warm start of the
    eigenvectors u_k (gram_eigen6), updated in place, re-orthonormalized first if renorm; work: its
    scratch (6, ≥ 7 + len(cols)). floor = 0: nothing."""
    if floor == 0.0:
        return
    gram_eigen6(J_h, cols, U, renorm, work)
    w = work[:, 6]
    for k in range(6):
        d = 0.0  # d_k = u_tᵀ D u_t + u_rᵀ R B Rᵀ u_r
        c = 0.0  # u_kᵀ ẋ
        for a in range(3):
            d += gains[1, a] * U[a, k] * U[a, k]
            c += U[a, k] * twist[a] + U[3 + a, k] * twist[3 + a]
        for b in range(3):
            r = R[0, b] * U[3, k] + R[1, b] * U[4, k] + R[2, b] * U[5, k]  # (Rᵀ u_r)_b
            d += gains[3, b] * r * r
        e = floor / max(w[k], ARM_SIGMA2_GUARD) - d
        if e > 0.0:
            for a in range(6):
                out[a] += e * c * U[a, k]


@kernel
def _cholesky_steps(W, j0, j1):
    """Steps j0 … j1−1 of the right-looking Cholesky factorization S = Uᵀ U, in place on the rows of
    W = [S B] (m rows; B: right-hand sides as extra columns; only S's upper triangle is read). After
    all m steps W = [U U⁻ᵀ B]: the forward substitutions come with the factorization. Every update
    runs over a row, contiguous in memory. False if S is not (numerically) positive definite."""
    m, ncol = W.shape
    for j in range(j0, j1):
        d = W[j, j]
        if not d > 0.0:  # also catches NaN
            return False
        u = math.sqrt(d)
        inv = 1.0 / u
        Wj = W[j]
        Wj[j] = u
        for c in range(j + 1, ncol):
            Wj[c] *= inv
        for i in range(j + 1, m):
            a = Wj[i]
            Wi = W[i]
            for c in range(i, ncol):
                Wi[c] -= a * Wj[c]
    return True


@kernel
def _factor_pair(W, reg_lo, reg_hi, lam):
    """W = [S B] factored in place (_cholesky_steps), and, if lam ≠ 0, the same for S with its
    diagonal entries reg_lo … reg_hi−1 times 1 + lam (the regularized projector of the posture
    damping): it shares the first reg_lo steps and is returned as a second array (W itself if
    lam = 0). ok is False if either is not positive definite."""
    m = W.shape[0]
    diag = np.empty(max(reg_hi - reg_lo, 0))
    for i in range(reg_lo, reg_hi):
        diag[i - reg_lo] = W[i, i]
    if not _cholesky_steps(W, 0, reg_lo if lam != 0.0 else m):
        return W, False
    if lam == 0.0:
        return W, True
    W_reg = W.copy()
    for i in range(reg_lo, reg_hi):  # the trailing block is S's Schur complement: add lam S_ii
        W_reg[i, i] += lam * diag[i - reg_lo]
    ok = _cholesky_steps(W, reg_lo, m) and _cholesky_steps(W_reg, reg_lo, m)
    return W_reg, ok


@kernel
def _back_substitute(W, col, level, out):
    """out ← U⁻¹ D W[:, col], D zeroing the entries from level on, for W = [U U⁻ᵀ B] from
    _cholesky_steps: with the forward half done by the factorization, out = S⁻¹ b restricted to the
    leading level × level block of S (zero beyond)."""
    out[level:] = 0.0
    for i in range(level - 1, -1, -1):
        Wi = W[i]
        s = Wi[col]
        for k in range(i + 1, level):
            s -= Wi[k] * out[k]
        out[i] = s / Wi[i]


@kernel
def mass_inverse(A, parent):
    """M⁻¹ = L⁻¹ D⁻¹ L⁻ᵀ from mass_factor's A (for the tests and for readers; the tick never forms it)."""
    nv = A.shape[0]
    Y = np.eye(nv)
    _solve_factor_T(A, parent, Y)  # L⁻ᵀ
    for k in range(nv):
        Y[k] /= math.sqrt(A[k, k])
    return np.ascontiguousarray(Y.T) @ Y


@kernel
def hierarchy_columns(J, n_bal, n_int, int_first, T6, T_inv, M, parent, F_2, F_3, tau_pose, tau_damp, lam):
    """N_k J̃_kᵀ F_k (nv, 3) for the tasks on levels 2 and 3 and the posture, from the task rows in
    pinocchio coordinates: K = [J_bal; K_2; K_3] with J̃ = K T⁻¹ (a frame's LWA Jacobian: the rows of
    J, the n_bal balancing rows first, then the n_int interaction rows; or T₆ = the first six rows of
    T for the CoM task, since J_c = [I 0] = T₆ T⁻¹). int_first: the interaction task is on level 2.
    M (crba's upper triangle) and the dof parents: factored here (mass_factor). T_inv: T⁻¹ or its
    first six rows. ok is False if M or J_all M̃⁻¹ J_allᵀ is not positive definite.

    With M̃⁻¹ = T M⁻¹ Tᵀ: J̃ M̃⁻¹ J̃ᵀ = K M⁻¹ Kᵀ, J̃ M̃⁻¹ w = K M⁻¹ (Tᵀ w) and J̃ᵀ y = T⁻ᵀ Kᵀ y, so
    N w = w − J̃ᵀ Λ J̃ M̃⁻¹ w = T⁻ᵀ (u − Kᵀ Λ K M⁻¹ u) with u = Tᵀ w: u = K_kᵀ F_k for a task column
    and u = (0; τ_pose) for the posture (T is I in its last n rows). With M = Lᵀ D L and
    W = D^{-1/2} L⁻ᵀ [Kᵀ U] (one sparse triangular solve for all right-hand sides), Wᵀ W holds both
    K M⁻¹ Kᵀ and K M⁻¹ U: neither M⁻¹ nor M̃⁻¹ is formed, and one Cholesky factor of K M⁻¹ Kᵀ
    serves every level (see hierarchy.task_columns).

    The posture column is N_4 (0; τ_pose) + N_4,reg (0; τ_damp): N_4,reg has Λ_reg = (K M⁻¹ Kᵀ + E)⁻¹,
    E = lam · diag(K M⁻¹ Kᵀ) on the interaction rows and 0 elsewhere (a second Cholesky factor).
    lam = 0: τ_damp is projected exactly with τ_pose (one factor, the paper's N_4).
    """
    nv = J.shape[1]
    m_1 = n_bal
    m_2 = m_1 + (n_int if int_first else 6)
    m = n_bal + n_int + 6
    reg_lo, reg_hi = (m_1, m_2) if int_first else (m_2, m)
    K = np.empty((m, nv))
    K[:n_bal] = J[:n_bal]
    K[reg_lo:reg_hi] = J[n_bal : n_bal + n_int]
    c_lo = m_2 if int_first else m_1
    K[c_lo : c_lo + 6] = T6[:6]
    X = np.empty((nv, m + 4))  # [Kᵀ U]: the four u as columns (level 2, level 3, posture, posture damping)
    X[:, :m] = K.T
    u = np.zeros((2, nv))  # K_2ᵀ F_2, K_3ᵀ F_3 as sums of K's rows
    _rows_times(F_2.reshape(1, -1), K[m_1:m_2], u[0:1], True)
    _rows_times(F_3.reshape(1, -1), K[m_2:], u[1:2], True)
    X[:, m] = u[0]
    X[:, m + 1] = u[1]
    X[:6, m + 2 :] = 0.0
    X[6:, m + 2] = tau_pose
    X[6:, m + 3] = tau_damp
    if lam == 0.0:  # the paper's projection of the whole posture torque
        X[6:, m + 2] += tau_damp
        X[6:, m + 3] = 0.0
    Ut = np.ascontiguousarray(X[:, m:].T)  # the u as rows
    A = mass_factor(M, parent)
    if A.shape[0] == 0:  # M not positive definite: the unprojected columns, flagged (the caller raises)
        U = np.ascontiguousarray(Ut[:3].T)
        U[:, 2] += Ut[3]
        return U, False
    _solve_factor_T(A, parent, X)  # L⁻ᵀ [Kᵀ U]
    for k in range(nv):
        s = 1.0 / math.sqrt(A[k, k])
        for j in range(m + 4):
            X[k, j] *= s
    C = X.T @ X  # [K M⁻¹ Kᵀ, K M⁻¹ U; Uᵀ M⁻¹ Kᵀ, ·]
    # [S, K M⁻¹ U] with S = K M⁻¹ Kᵀ, factored with its right-hand sides (and regularized)
    W = C[:m]
    W_reg, ok = _factor_pair(W, reg_lo, reg_hi, lam)
    if not ok:  # not positive definite: the unprojected columns, flagged (the caller raises)
        U = np.ascontiguousarray(Ut[:3].T)
        U[:, 2] += Ut[3]
        return U, False
    Zt = np.zeros((4, m))  # rows (Λ_c K M⁻¹ u_c)ᵀ, Λ_c of each level's rows of J_aug (zero beyond)
    levels = (m_1, m_2, m)
    for c in range(3):
        _back_substitute(W, m + c, levels[c], Zt[c])
    if lam != 0.0:
        _back_substitute(W_reg, m + 3, m, Zt[3])
    Ut[2] += Ut[3]  # the posture column is linear in u: add the damping part before mapping back
    Zt[2] += Zt[3]
    Vt = Ut[:3].copy()  # (u − Kᵀ Λ K M⁻¹ u)ᵀ, row by row
    for c in range(3):
        for r in range(m):
            z = Zt[c, r]
            Kr = K[r]
            for j in range(nv):
                Vt[c, j] -= z * Kr[j]
    # T⁻ᵀ V = (Vᵀ T⁻¹)ᵀ
    return np.ascontiguousarray(to_com_coordinates(Vt, T_inv).T), True


@kernel
def null_space_torque(J_t, tau, tau_damp, reg_lo, reg_hi, lam):
    """HRO's −N_null τ − N_null,reg τ_damp (eq. 21), N_null = I − J_θᵀ (J_θ J_θᵀ)⁻¹ J_θ with J_θ the
    joint columns of the rows J_t = [J̃_bal; J̃_int] (CoM coordinates). N_null,reg has J_θ J_θᵀ + E,
    E = lam · diag(J_θ J_θᵀ) on rows reg_lo..reg_hi−1 and 0 elsewhere (lam = 0: N_null). ok is False
    if J_θ J_θᵀ is not positive definite."""
    m, nj = J_t.shape[0], J_t.shape[1] - 6
    # [J_θ; τᵀ; τ_dampᵀ] (the posture torques as extra rows): its Gram holds J_θ J_θᵀ and, in its
    # border, J_θ τ and J_θ τ_damp (lam = 0: J_θ (τ + τ_damp) in the first border row)
    B = np.empty((m + 2, nj))
    B[:m] = J_t[:, 6:]
    tau_all = tau + tau_damp
    if lam == 0.0:
        B[m] = tau_all
        B[m + 1] = 0.0
    else:
        B[m] = tau
        B[m + 1] = tau_damp
    W = np.ascontiguousarray(B[:m] @ B.T)  # [J_θ J_θᵀ, J_θ τ, J_θ τ_damp]
    W_reg, ok = _factor_pair(W, reg_lo, reg_hi, lam)
    if not ok:  # not positive definite: flagged (the caller raises)
        return -tau_all, False
    y = np.empty(m)  # (J_θ J_θᵀ)⁻¹ J_θ τ
    _back_substitute(W, m, m, y)
    if lam != 0.0:
        y_d = np.empty(m)  # (J_θ J_θᵀ + E)⁻¹ J_θ τ_damp
        _back_substitute(W_reg, m + 1, m, y_d)
        y += y_d
    out = -tau_all  # J_θᵀ y − τ, as a sum of J_θ's rows
    _rows_times(y.reshape(1, -1), B[:m], out.reshape(1, -1), True)
    return out, True


@kernel
def wrench_map(J_bal, R_feet):
    """G = J_balᵀ blkdiag(R_f, R_f, …) (nv, 6ψ): wrenches given in the sole frames (DESIGN.md §4)."""
    nF, nv = J_bal.shape
    G = np.empty((nv, nF))
    for f in range(R_feet.shape[0]):
        for b in range(2):  # linear rows, angular rows
            r0 = 6 * f + 3 * b
            for a in range(3):
                for j in range(nv):
                    G[j, r0 + a] = (
                        R_feet[f, 0, a] * J_bal[r0, j]
                        + R_feet[f, 1, a] * J_bal[r0 + 1, j]
                        + R_feet[f, 2, a] * J_bal[r0 + 2, j]
                    )
    return G


# A row whose largest scaled entry is below this fraction of the largest row's is round-off (the
# wrist rows at the standing state are ~5e-17 against ~1e2): it is treated as zero, not scaled up.
NEGLIGIBLE_ROW = 1e-12


@kernel
def scale_rows(A_raw, lo, hi, D, z_d, A, lb, ub):
    """The one scaling of the wrench QP's rows (wrench_qp.problem): with x = D⁻¹ (u + z_d), the rows
    lo <= A_raw x <= hi become lb <= A u <= ub with A = A_raw D⁻¹ scaled to max_j |A_ij| = 1 per row
    and the bounds shifted by A z_d. A row negligible against the largest (NEGLIGIBLE_ROW) becomes
    exactly zero with its bounds unscaled (lo <= 0 <= hi: satisfied or not whatever u is), instead of
    round-off blown up to a unit row with bounds of ~1e17. Written into A, lb, ub."""
    m, nx = A_raw.shape
    norms = np.zeros(m)
    for i in range(m):
        for j in range(nx):
            a = A_raw[i, j] / D[j]
            A[i, j] = a
            if abs(a) > norms[i]:
                norms[i] = abs(a)
    floor = NEGLIGIBLE_ROW * norms.max() if m > 0 else 0.0
    for i in range(m):
        rn = norms[i]
        if rn <= floor or rn == 0.0:
            for j in range(nx):
                A[i, j] = 0.0
            lb[i], ub[i] = lo[i], hi[i]
            continue
        Az = 0.0
        for j in range(nx):
            A[i, j] /= rn
            Az += A[i, j] * z_d[j]
        lb[i] = lo[i] / rn - Az
        ub[i] = hi[i] / rn - Az


@kernel
def qp_rows(G, r_sum, g_u, D, z_d, lo_off, hi_off, A_top, lb, ub):
    """The per-tick rows of FixedWrenchQP's scaled hard stage, written into A_top, lb, ub (the first
    nv rows): eq. (11) and (16) with the known task columns r_sum moved to the bounds, then
    scale_rows."""
    nv = G.shape[0]
    lo, hi = np.empty(nv), np.empty(nv)
    for i in range(nv):
        c = -r_sum[i]
        if i < 6:
            c += g_u[i]
        lo[i] = c + lo_off[i]
        hi[i] = c + hi_off[i]
    scale_rows(G, lo, hi, D, z_d, A_top, lb, ub)


@kernel
def posture_torque_parts(theta, theta_dot, theta_d, K, D):
    """τ_pose in its stiffness part K_pose (θ − θ^d) and damping part D_pose θ̇, which the hierarchy
    projects differently (hierarchy.task_columns)."""
    n = theta.shape[0]
    stiff, damp = np.empty(n), np.empty(n)
    for i in range(n):
        stiff[i] = K * (theta[i] - theta_d[i])
        damp[i] = D * theta_dot[i]
    return stiff, damp


@kernel
def posture_torque(theta, theta_dot, theta_d, K, D):
    """τ_pose = K_pose (θ − θ^d) + D_pose θ̇ (a restoring joint torque; applied as −τ_pose)."""
    stiff, damp = posture_torque_parts(theta, theta_dot, theta_d, K, D)
    return stiff + damp


@kernel
def feasible(A, lb, ub, lbz, ubz, z, z_d, tol):
    """The one feasibility check of a scaled QP solution z (wrench_qp): every row of A z and every
    entry of z within its bounds up to tol · max(1, |x|∞), x = z + z_d; a non-finite z fails."""
    m, nx = A.shape
    scale = 1.0
    for j in range(nx):
        x = z[j] + z_d[j]
        if not math.isfinite(x):  # checked first: max() and comparisons do not propagate NaN
            return False
        scale = max(scale, abs(x))
    t = tol * scale
    for j in range(nx):
        if not (lbz[j] - z[j] <= t and z[j] - ubz[j] <= t):
            return False
    for i in range(m):
        a = 0.0
        for j in range(nx):
            a += A[i, j] * z[j]
        if not (lb[i] - a <= t and a - ub[i] <= t):
            return False
    return True


@kernel
def qp_result(A, lb, ub, lbz, ubz, z, z_d, D, G, r_sum, tol):
    """Check (feasible) and map back FixedWrenchQP's scaled solution z: F_bal = (z + z_d) / D and
    Ξ F = G F_bal + r_sum (its last n entries are −τ, its first six the left side of eq. 11)."""
    F_bal = (z + z_d) / D
    Xi_F = G @ F_bal + r_sum
    return feasible(A, lb, ub, lbz, ubz, z, z_d, tol), F_bal, Xi_F


# Active-set codes (FixedWrenchQP.act): row · 4 + kind, kind 0 an equality, 1 the row's upper bound,
# 2 its lower bound; act[0] is the number of codes that follow.
ACTIVE_EQ, ACTIVE_UPPER, ACTIVE_LOWER = 0, 1, 2
# The hard stage on a guessed active set is accepted when its KKT conditions hold to these: every row
# within its bounds to GUESS_PRIMAL_TOL (rows have unit ∞-norm; DAQP's primal tolerance, backends.py)
# and every multiplier's sign to GUESS_DUAL_TOL · max(1, |y|∞) (DAQP's dual tolerance).
GUESS_PRIMAL_TOL, GUESS_DUAL_TOL = 1e-9, 1e-12


@kernel
def active_set_from_duals(lam, n_eq, act):
    """act (the codes above) from a solver's multipliers of the rows: the first n_eq rows are
    equalities, every other row with lam > 0 is at its upper bound, lam < 0 at its lower one
    (DAQP's convention)."""
    t = 0
    for i in range(lam.shape[0]):
        if i < n_eq:
            act[1 + t] = 4 * i + ACTIVE_EQ
        elif lam[i] > 0.0:
            act[1 + t] = 4 * i + ACTIVE_UPPER
        elif lam[i] < 0.0:
            act[1 + t] = 4 * i + ACTIVE_LOWER
        else:
            continue
        t += 1
    act[0] = t


@kernel
def _minus_rows_times(A, act, y, z):
    """z = −Nᵀ y for the active rows N of A (act's codes)."""
    for j in range(z.shape[0]):
        z[j] = 0.0
    for t in range(act[0]):
        At = A[act[1 + t] // 4]
        for j in range(z.shape[0]):
            z[j] -= y[t] * At[j]


@kernel
def _solve_factored(W, q, rhs, out):
    """out = S⁻¹ rhs for S = Uᵀ U factored by _cholesky_steps (U: W's first q columns)."""
    for i in range(q):  # Uᵀ w = rhs
        s = rhs[i]
        for k in range(i):
            s -= W[k, i] * out[k]
        out[i] = s / W[i, i]
    for i in range(q - 1, -1, -1):  # U x = w
        s = out[i]
        for k in range(i + 1, q):
            s -= W[i, k] * out[k]
        out[i] = s / W[i, i]


@kernel
def qp_on_active_set(A, lb, ub, act, z):
    """min ½|z|² s.t. lb ≤ A z ≤ ub (the scaled hard stage, FixedWrenchQP) solved on a guessed active
    set act, usually the previous tick's: the active rows N as equalities N z = b give z = −Nᵀ y,
    y = −(N Nᵀ)⁻¹ b (one Cholesky factor of a q × q matrix, q ≤ 12, and one step of iterative
    refinement). The guess is the optimum iff
    the KKT conditions hold: every row within its bounds and every multiplier of the right sign
    (y ≥ 0 at an upper bound, ≤ 0 at a lower one; stationarity holds by construction). The QP is
    strictly convex, so that optimum is the one any solver finds, to round-off. Writes z; False if
    the guess is not the optimum (or N Nᵀ is singular): the caller solves the QP."""
    q = act[0]
    m, nx = A.shape
    if q <= 0 or q > nx:
        return False
    W = np.empty((q, q + 1))  # [N Nᵀ, b]
    for t in range(q):
        r = act[1 + t] // 4
        W[t, q] = lb[r] if act[1 + t] % 4 == ACTIVE_LOWER else ub[r]
        At = A[r]
        for u in range(t, q):
            Au = A[act[1 + u] // 4]
            s = 0.0
            for j in range(nx):
                s += At[j] * Au[j]
            W[t, u] = s
    if not _cholesky_steps(W, 0, q):
        return False
    y = np.empty(q)
    _back_substitute(W, q, q, y)  # (N Nᵀ)⁻¹ b
    for t in range(q):
        y[t] = -y[t]
    _minus_rows_times(A, act, y, z)  # z = −Nᵀ y
    # One step of iterative refinement: the normal equations square N's condition number (N Nᵀ
    # reaches 1e7 when the active rows pin every variable), which left the active rows' residual at
    # ~1e-11 instead of DAQP's 1e-13. With res = b − N z: y ← y − (N Nᵀ)⁻¹ res, z ← z + Nᵀ (N Nᵀ)⁻¹ res.
    res, d = np.empty(q), np.empty(q)
    for t in range(q):
        r = act[1 + t] // 4
        a = lb[r] if act[1 + t] % 4 == ACTIVE_LOWER else ub[r]
        At = A[r]
        for j in range(nx):
            a -= At[j] * z[j]
        res[t] = a
    _solve_factored(W, q, res, d)
    for t in range(q):
        y[t] -= d[t]
    _minus_rows_times(A, act, y, z)
    y_max = 1.0
    for t in range(q):
        y_max = max(y_max, abs(y[t]))
    tol_d = GUESS_DUAL_TOL * y_max
    for t in range(q):
        kind = act[1 + t] % 4
        if (kind == ACTIVE_UPPER and y[t] < -tol_d) or (kind == ACTIVE_LOWER and y[t] > tol_d):
            return False
    for i in range(m):
        a = 0.0
        Ai = A[i]
        for j in range(nx):
            a += Ai[j] * z[j]
        if not (lb[i] - a <= GUESS_PRIMAL_TOL and a - ub[i] <= GUESS_PRIMAL_TOL):  # NaN fails too
            return False
    return True


@kernel
def tick_layout(nv, n_frames, n_int, nF):
    """Offsets of the per-tick buffer of tick_kernel (one float64 array, fresh per tick, that the
    tick's results are views of): x_c 3, R_base 9, ξ nv, T₆ 6·nv, T⁻¹₆ 6·nv, H 16·k, twists 6·k,
    J 6k·nv, J̃ 6k·nv, F_int n_int, F_c 6, τ_pose,K n, τ_pose,D n, τ_after n, F_bal nF, τ n; the last
    entry is the size."""
    n = nv - 6
    sizes = (3, 9, nv, 6 * nv, 6 * nv, 16 * n_frames, 6 * n_frames, 6 * n_frames * nv, 6 * n_frames * nv,
             n_int, 6, n, n, n, nF, n)  # fmt: skip
    out = np.empty(len(sizes) + 1, dtype=np.int64)
    out[0] = 0
    for i in range(len(sizes)):
        out[i + 1] = out[i] + sizes[i]
    return out


TICK_OK, TICK_SINGULAR, TICK_NONFINITE, TICK_SOLVED = 0, 1, 2, 3  # tick_kernel's verdicts


@kernel
def tick_kernel(
    J_joint, oMf, fids, support, J_com, com, q, v,
    ref_x, ref_R, hand_p, hand_R, theta_d,
    hand_gains, com_gains, K_pose, D_pose, arm_floor, arm_U, arm_count,
    mode, M, parent, n_c, lam,
    g_u, D, z_d, lo_off, hi_off,
    off, buf, cols, G, r_sum, A, lb, ub, act, z,
):  # fmt: skip
    """The tick from pinocchio's passes to the rows of the wrench QP, in one call (the ~20 kernel
    calls and their Python glue cost more than their arithmetic): com_coordinates, the task wrenches
    (cartesian_wrench and arm_damping_floor (δ = arm_floor; arm_U (h, 6, 6) its eigenvectors, kept
    across ticks as the warm start, re-orthonormalized every ARM_RENORM_TICKS-th tick, counted in
    arm_count[0]) per interaction frame, cartesian_wrench for the CoM, posture_torque_parts), the hierarchy's
    columns (hierarchy_columns; HRO: null_space_torque and the unprojected columns), G (wrench_map),
    Σ r_k and the QP's rows (qp_rows). The same kernels in the same order as the separate calls.

    mode: 0 HRO, 1 interaction task on level 2, 2 CoM task on level 2. M: crba's M (unused by HRO).
    n_c contacts (nF = 6 n_c balancing rows); hand_p (h, 3), hand_R (h, 3, 3): the interaction
    frames' references. Writes buf at the offsets off (tick_layout), the task columns cols (nv, 3:
    level 2, level 3, posture; HRO: interaction, CoM, 0), G, r_sum and the QP rows A_top, lb, ub.
    Then the hard stage on the previous tick's active set act (qp_on_active_set, into z): if that
    is the optimum, F_bal and τ go into buf as tick_finish writes them and the QP is done.

    Returns TICK_SOLVED (F_bal, τ in buf), TICK_OK (the QP's rows are ready for the solver),
    TICK_SINGULAR if M or J_aug M̃⁻¹ J_augᵀ (HRO: J_θ J_θᵀ) is not positive definite,
    TICK_NONFINITE if q or v is not finite (finite (q, v) give finite QP data)."""
    nv = q.shape[0] - 1
    k = fids.shape[0]
    nF = 6 * n_c
    n_int = 6 * hand_p.shape[0]
    x_c = buf[off[0] : off[1]]
    R_c = buf[off[1] : off[2]].reshape(3, 3)
    xi = buf[off[2] : off[3]]
    T6 = buf[off[3] : off[4]].reshape(6, nv)
    T_inv6 = buf[off[4] : off[5]].reshape(6, nv)
    H = buf[off[5] : off[6]].reshape(k, 4, 4)
    tw = buf[off[6] : off[7]]
    J = buf[off[7] : off[8]].reshape(6 * k, nv)
    J_t = buf[off[8] : off[9]].reshape(6 * k, nv)
    F_int = buf[off[9] : off[10]]
    F_c = buf[off[10] : off[11]]
    stiff = buf[off[11] : off[12]]
    damp = buf[off[12] : off[13]]
    tau_after = buf[off[13] : off[14]]
    arm_cols = np.empty(nv, dtype=np.int64)
    arm_work = np.empty((6, 7 + nv))
    renorm = arm_count[0] % ARM_RENORM_TICKS == 0
    arm_count[0] += 1
    _com_coordinates_into(
        J_joint, oMf, fids, support, J_com, com, q, v, H, J, x_c, R_c, T6, T_inv6, J_t, tw, xi
    )
    for i in range(hand_p.shape[0]):
        f = n_c + i
        cartesian_wrench(
            H[f, :3, 3], H[f, :3, :3], tw[6 * f : 6 * f + 6], hand_p[i], hand_R[i], hand_gains,
            F_int[6 * i : 6 * i + 6],
        )  # fmt: skip
        nc = 0  # the hand's joint columns
        for c in range(6, nv):
            if support[f, c]:
                arm_cols[nc] = c
                nc += 1
        arm_damping_floor(
            J[6 * f : 6 * f + 6], arm_cols[:nc], H[f, :3, :3], tw[6 * f : 6 * f + 6], hand_gains, arm_floor,
            arm_U[i], renorm, arm_work, F_int[6 * i : 6 * i + 6],
        )  # fmt: skip
    cartesian_wrench(x_c, R_c, xi[:6], ref_x, ref_R, com_gains, F_c)
    s_, d_ = posture_torque_parts(q[7:], v[6:], theta_d, K_pose, D_pose)
    stiff[:] = s_
    damp[:] = d_
    if mode == 0:  # HRO: N_2 = N_3 = I, the posture through N_null after the QP (eq. 21)
        J_b = J_t[: nF + n_int]
        t_a, ok = null_space_torque(J_b, stiff, damp, nF, nF + n_int, lam)
        tau_after[:] = t_a
        cols[:] = 0.0
        cols[:, 0] = np.ascontiguousarray(J_b[nF:].T) @ F_int
        cols[:6, 1] = F_c  # J_c = [I 0]
        for i in range(nv):
            r_sum[i] = cols[i, 0] + cols[i, 1]
    else:
        F_2, F_3 = (F_int, F_c) if mode == 1 else (F_c, F_int)
        R, ok = hierarchy_columns(J, nF, n_int, mode == 1, T6, T_inv6, M, parent, F_2, F_3, stiff, damp, lam)
        tau_after[:] = 0.0
        cols[:] = R
        for i in range(nv):
            r_sum[i] = cols[i, 0] + cols[i, 1] + cols[i, 2]
    G[:] = wrench_map(J_t[:nF], H[:n_c, :3, :3])
    qp_rows(G, r_sum, g_u, D, z_d, lo_off, hi_off, A[:nv], lb, ub)
    if not ok:
        return TICK_SINGULAR
    s = 0.0  # a sum of finite numbers is finite (short of overflow at ~1e308)
    for i in range(q.shape[0]):
        s += q[i]
    for i in range(v.shape[0]):
        s += v[i]
    if not math.isfinite(s):
        return TICK_NONFINITE
    if qp_on_active_set(A, lb, ub, act, z) and _write_solution(z, z_d, D, G, r_sum, off, buf):
        return TICK_SOLVED
    return TICK_OK


HARD_OPTIMAL, HARD_FAILED, HARD_NONFINITE = 0, 1, 2  # tick_finish's verdicts


@kernel
def tick_finish(A, lb, ub, lbz, ubz, z, z_d, D, G, r_sum, tol, off, buf):
    """After the hard stage's solution z: qp_result, then F_bal and τ = −(Ξ F)_θ + τ_after into buf
    (tick_layout). HARD_OPTIMAL; HARD_FAILED if z is not feasible (the staged solver takes over);
    HARD_NONFINITE if τ is not finite."""
    if not feasible(A, lb, ub, lbz, ubz, z, z_d, tol):
        return HARD_FAILED
    return HARD_OPTIMAL if _write_solution(z, z_d, D, G, r_sum, off, buf) else HARD_NONFINITE


@kernel
def _write_solution(z, z_d, D, G, r_sum, off, buf):
    """F_bal = (z + z_d) / D and τ = −(G F_bal + Σ r_k)_θ + τ_after into buf (tick_layout), as
    qp_result maps them; False if τ is not finite."""
    F_bal = (z + z_d) / D
    Xi_F = G @ F_bal + r_sum
    buf[off[14] : off[15]] = F_bal
    tau = buf[off[15] : off[16]]
    tau_after = buf[off[13] : off[14]]
    s = 0.0
    for i in range(tau.shape[0]):
        tau[i] = -Xi_F[6 + i] + tau_after[i]
        s += tau[i]
    return math.isfinite(s)


# The kernels the Python side calls (the others are compiled into them).
ENTRY_POINTS = (tick_layout, tick_kernel, tick_finish, active_set_from_duals, com_coordinates, cartesian_wrench, arm_damping_floor, posture_torque_parts,
                hierarchy_columns, null_space_torque, wrench_map, scale_rows, qp_rows, feasible, qp_result)  # fmt: skip


def cached() -> bool | None:
    """Whether numba's disk cache holds compiled code of every entry point (None: unknown, numba's
    cache is not laid out as expected)."""
    try:
        caches: list[Any] = [getattr(k, "_cache") for k in ENTRY_POINTS]  # noqa: B009
        return all(bool(c._cache_file._load_index()) for c in caches)
    except Exception:  # internals of numba.core.caching; the answer is only used for a message
        return None
