"""Compiled (numba) pure-array kernels of the control step and of the closed-loop mission.

Every kernel mirrors one function of the NumPy reference, formula for formula, so that the
fast path agrees with it to round-off (the tests ask for 1e-10 on the system velocity):

================================  ================================================
kernel                            reference
================================  ================================================
:func:`rotation_from_euler`       :func:`uvms.model.rotations.rotation_from_euler`
:func:`euler_rate_matrix`         :func:`uvms.model.rotations.euler_rate_matrix`
:func:`euler_from_rotation`       :func:`uvms.model.rotations.euler_from_rotation`
:func:`wrap_angle`                :func:`uvms.model.rotations.wrap_angle`
:func:`kinematics`                :class:`uvms.model.state.State` (eqs. 1-3, 26-29)
:func:`weighted_rows`             ``task.jacobian(state) @ C^{-T}``
:func:`jacobi_svd`                ``np.linalg.svd(A, full_matrices=False)``
:func:`inverse_gains`             the five :mod:`uvms.control.damping` rules
:func:`priority_solve`            :mod:`uvms.control.priority` (three methods)
:func:`se3_step`                  :func:`uvms.simulation.integrate.se3_step`
:func:`simulate_kernel`           :func:`uvms.simulation.simulate`
================================  ================================================

Sizes are small (task dimension m <= 6, dof = 10 for RobCutt II), so matrix products are
written as loops (no BLAS call overhead) and the SVD is a one-sided (Hestenes) Jacobi SVD of
the m rows: it works on the rows themselves, never on ``J J^T``, so it keeps full accuracy
for singular values down to round-off (a Gram-matrix eigen-decomposition would lose half the
digits, which the rank tolerance ``1e-10`` of the projectors cannot afford).

Speed (docs/benchmarks.md): no allocation and few array views in the per-step path (one
scratch array, index arithmetic, small helpers inlined); with a diagonal W every task works
only on its Jacobian's non-zero columns (:func:`task_support`: the skipped terms are exact
zeros); the augmented method keeps a Gram-Schmidt row basis of the stack and falls back to
the SVD of the whole stack when the stack is not certainly of full rank
(:func:`_certainly_full_rank`), so its rank decisions are the reference's.

Packed problem description (built by :mod:`uvms.fast.step`): an int64 array ``ip`` and a
float64 array ``fp``; :func:`layout` gives the offsets. Codes:

- task types: :data:`HEADING` .. :data:`VEHICLE_ATTITUDE`;
- methods: :data:`PAPER`, :data:`AUGMENTED`, :data:`CLASSICAL`;
- damping rules: :data:`D_NONE`, :data:`D_CONSTANT`, :data:`D_BELL`, :data:`D_NAKAMURA`,
  :data:`D_CHIAVERINI`, with their parameters in ``dparams`` (see :func:`inverse_gains`).

Units: metres, radians, seconds throughout (CONVENTIONS.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# -- codes ------------------------------------------------------------------------------------
HEADING = 0
GRASPER_POSITION = 1
ROLL_PITCH = 2
JOINT_CONFIGURATION = 3
VEHICLE_POSITION = 4
DEPTH = 5
VEHICLE_ATTITUDE = 6

PAPER = 0
AUGMENTED = 1
CLASSICAL = 2

D_NONE = 0
D_CONSTANT = 1
D_BELL = 2
D_NAKAMURA = 3
D_CHIAVERINI = 4

#: Activation codes (:class:`uvms.simulation.activation.Activation`).
ACT_START = 0
ACT_AFTER = 1
ACT_NEAR = 2

#: Profile codes (:class:`uvms.simulation.profiles.Profile`).
PROF_STEP = 0
PROF_QUINTIC = 1
PROF_TRAPEZOIDAL = 2

#: Ocean-current codes (the drift of :class:`uvms.simulation.disturbances.Disturbances`).
DRIFT_NONE = 0
DRIFT_CONSTANT = 1
DRIFT_VARYING = 2

#: Same value as :data:`uvms.model.rotations.PITCH_SINGULARITY_TOL`.
PITCH_SINGULARITY_TOL = 1e-3

#: Status codes returned by the kernels.
OK = 0
SINGULAR = 1

# ip header: [n_joints, n_tasks, method, damping, m_total, diag_w, then types, dims, offsets]
IP_N, IP_T, IP_METHOD, IP_DAMP, IP_M, IP_DIAG = 0, 1, 2, 3, 4, 5
IP_HEADER = 6

#: Jacobi SVD: off-diagonal tolerance (relative) and sweep limit.
JACOBI_TOL = 1e-15
JACOBI_MAX_SWEEPS = 60

#: Augmented method, Gram-Schmidt row basis of the stack: used only when the lower bound of
#: the stack's smallest singular value exceeds ``GS_RANK_MARGIN * rtol`` (so the reference's
#: rank decision is certainly "full rank") and ``GS_MIN_RCOND`` (well conditioned), both
#: relative to ``max(1, ||stack||_F)``; otherwise the SVD of the whole stack decides.
GS_RANK_MARGIN = 1e3
GS_MIN_RCOND = 1e-4

_PI = math.pi
_TWO_PI = 2.0 * math.pi


# -- rotations ---------------------------------------------------------------------------------
@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def wrap_angle(a):  # type: ignore[no-untyped-def]
    """Wrap an angle (rad) to (-pi, pi], exactly as :func:`uvms.model.rotations.wrap_angle`."""
    # Python's float modulo: fmod, then moved to the divisor's sign (numpy's np.mod too).
    r = (_PI - a) % _TWO_PI
    w = _PI - r
    if w <= -_PI:
        w += _TWO_PI
    return w


@njit(cache=True, fastmath=False, error_model="numpy")
def rotation_from_euler(roll, pitch, yaw, R):  # type: ignore[no-untyped-def]
    """Fill ``R`` (3, 3) with ``Rz(yaw) Ry(pitch) Rx(roll)`` (angles in rad)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R[0, 0] = cy * cp
    R[0, 1] = cy * sp * sr - sy * cr
    R[0, 2] = cy * sp * cr + sy * sr
    R[1, 0] = sy * cp
    R[1, 1] = sy * sp * sr + cy * cr
    R[1, 2] = sy * sp * cr - cy * sr
    R[2, 0] = -sp
    R[2, 1] = cp * sr
    R[2, 2] = cp * cr


@njit(cache=True, fastmath=False, error_model="numpy")
def euler_rate_matrix(roll, pitch, T):  # type: ignore[no-untyped-def]
    """Fill ``T`` (3, 3) with Fossen's ``T(Theta) = J_ko^-1`` (erratum 5).

    Returns:
        True when ``|cos(pitch)| < PITCH_SINGULARITY_TOL`` (``T`` is then left as zeros): the
        reference raises :class:`uvms.errors.SingularityError` there; the caller does.
    """
    cp = math.cos(pitch)
    if abs(cp) < PITCH_SINGULARITY_TOL:
        T[:, :] = 0.0
        return True
    cr, sr = math.cos(roll), math.sin(roll)
    tp = math.tan(pitch)
    T[0, 0] = 1.0
    T[0, 1] = sr * tp
    T[0, 2] = cr * tp
    T[1, 0] = 0.0
    T[1, 1] = cr
    T[1, 2] = -sr
    T[2, 0] = 0.0
    T[2, 1] = sr / cp
    T[2, 2] = cr / cp
    return False


@njit(cache=True, fastmath=False, error_model="numpy")
def euler_from_rotation(R, out):  # type: ignore[no-untyped-def]
    """Write ZYX ``[roll, pitch, yaw]`` (rad) of ``R`` into ``out[0:3]`` (gimbal lock: roll 0)."""
    sp = -R[2, 0]
    pitch = math.asin(max(-1.0, min(1.0, sp)))
    cp = math.hypot(R[0, 0], R[1, 0])
    if cp > 1e-12:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    out[0] = wrap_angle(roll)
    out[1] = pitch
    out[2] = wrap_angle(yaw)


# -- kinematics -----------------------------------------------------------------------------
@njit(cache=True, fastmath=False, error_model="numpy")
def kinematics(q, dh, mount, R, T, grasper, Jlin, F, P, ks):  # type: ignore[no-untyped-def]
    """Forward kinematics and the Jacobian pieces of every task at configuration ``q``.

    Mirrors :class:`uvms.model.state.State`: ``R = Rz Ry Rx`` from q's Euler angles,
    ``0T_n = A_1 ... A_n`` (eqs. 1-2, errata 1-2), ``IT_n = IT_B BT_0 0T_n`` (eq. 3), and the
    grasper linear Jacobian of eq. (28) corrected (erratum 6)
    ``[R_B, -S(R_B r_B0 + R_0 r_0e) R_B, R_0 J_pos,man]``.

    Args:
        q: (6+n,) configuration, m and rad.
        dh: (n, 4) DH table ``[offset, d, a, alpha]`` (rad, m, m, rad).
        mount: (4, 4) ``BT_0``.
        R: (3, 3) output, body-to-world rotation.
        T: (3, 3) output, Euler-rate matrix ``T(Theta)``.
        grasper: (3,) output, grasper centre in the world frame, m.
        Jlin: (3, 6+n) output, grasper linear-velocity Jacobian (m/s per unit of zeta).
        F: (n+1, 3, 3) output, rotations of the arm frames ``0T_i`` in frame 0.
        P: (n+1, 3) output, origins of the arm frames in frame 0, m.
        ks: (27,) scratch.

    Returns:
        True if ``T(Theta)`` is singular (pitch near +-90 deg).
    """
    n = dh.shape[0]
    rotation_from_euler(q[3], q[4], q[5], R)
    singular = euler_rate_matrix(q[3], q[4], T)
    # Arm frames 0T_i, i = 0..n, kept as rotation (F) and origin (P).
    for r in range(3):
        for c in range(3):
            F[0, r, c] = 1.0 if r == c else 0.0
        P[0, r] = 0.0
    for i in range(n):
        th = q[6 + i] + dh[i, 0]
        d, a, al = dh[i, 1], dh[i, 2], dh[i, 3]
        ct, st = math.cos(th), math.sin(th)
        ca, sa = math.cos(al), math.sin(al)
        # A_i = [[ct, -st ca, st sa], [st, ct ca, -ct sa], [0, sa, ca]] (no scratch)
        a01, a02 = -st * ca, st * sa
        a11, a12 = ct * ca, -ct * sa
        at0, at1, at2 = a * ct, a * st, d
        for r in range(3):
            f0, f1, f2 = F[i, r, 0], F[i, r, 1], F[i, r, 2]
            F[i + 1, r, 0] = f0 * ct + f1 * st + f2 * 0.0
            F[i + 1, r, 1] = f0 * a01 + f1 * a11 + f2 * sa
            F[i + 1, r, 2] = f0 * a02 + f1 * a12 + f2 * ca
            P[i + 1, r] = f0 * at0 + f1 * at1 + f2 * at2 + P[i, r]
    # World pose of frame 0 (R_w0, p_w0) and the grasper position: (T_wb @ mount) @ 0T_n.
    Rw0 = ks[9:18]  # row major, Rw0[3 r + c]
    pw0 = ks[18:21]
    rb = ks[21:24]  # R_B r_B0
    for r in range(3):
        for c in range(3):
            Rw0[3 * r + c] = R[r, 0] * mount[0, c] + R[r, 1] * mount[1, c] + R[r, 2] * mount[2, c]
        rb[r] = R[r, 0] * mount[0, 3] + R[r, 1] * mount[1, 3] + R[r, 2] * mount[2, 3]
        pw0[r] = rb[r] + q[r]
    tip = P[n]
    rr = ks[24:27]  # R_B r_B0 + R_0 r_0e
    for r in range(3):
        r0e = Rw0[3 * r] * tip[0] + Rw0[3 * r + 1] * tip[1] + Rw0[3 * r + 2] * tip[2]
        grasper[r] = r0e + pw0[r]
        rr[r] = rb[r] + r0e
    dof = 6 + n
    for r in range(3):
        for c in range(dof):
            Jlin[r, c] = 0.0
        for c in range(3):
            Jlin[r, c] = R[r, c]
    # -S(rr) @ R_B
    for c in range(3):
        x0, x1, x2 = R[0, c], R[1, c], R[2, c]
        Jlin[0, 3 + c] = -(-rr[2] * x1 + rr[1] * x2)
        Jlin[1, 3 + c] = -(rr[2] * x0 - rr[0] * x2)
        Jlin[2, 3 + c] = -(-rr[1] * x0 + rr[0] * x1)
    # R_0 J_pos,man: column i = R_w0 (z_{i-1} x (tip - p_{i-1}))
    for i in range(n):
        z0, z1, z2 = F[i, 0, 2], F[i, 1, 2], F[i, 2, 2]
        d0, d1, d2 = tip[0] - P[i, 0], tip[1] - P[i, 1], tip[2] - P[i, 2]
        c0 = z1 * d2 - z2 * d1
        c1 = z2 * d0 - z0 * d2
        c2 = z0 * d1 - z1 * d0
        for r in range(3):
            Jlin[r, 6 + i] = Rw0[3 * r] * c0 + Rw0[3 * r + 1] * c1 + Rw0[3 * r + 2] * c2
    return singular


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def task_value(ttype, q, grasper, out, o, m):  # type: ignore[no-untyped-def]
    """Write the task variable ``sigma(q)`` of a task of type ``ttype`` into ``out[o:o+m]``."""
    if ttype == HEADING:
        out[o] = q[5]
    elif ttype == GRASPER_POSITION:
        out[o], out[o + 1], out[o + 2] = grasper[0], grasper[1], grasper[2]
    elif ttype == ROLL_PITCH:
        out[o], out[o + 1] = q[3], q[4]
    elif ttype == JOINT_CONFIGURATION:
        for i in range(m):
            out[o + i] = q[6 + i]
    elif ttype == VEHICLE_POSITION:
        out[o], out[o + 1], out[o + 2] = q[0], q[1], q[2]
    elif ttype == DEPTH:
        out[o] = q[2]
    else:  # VEHICLE_ATTITUDE
        out[o], out[o + 1], out[o + 2] = q[3], q[4], q[5]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def task_support(ttype, dof):  # type: ignore[no-untyped-def]
    """``(lo, hi)``: the task Jacobian's entries outside columns ``lo..hi-1`` are exact zeros.

    With a diagonal W the weighted Jacobian ``J C^{-T}`` is a column scaling of ``J`` and has
    the same zero columns, so every product, SVD and projector update of the task can skip
    them: the terms left out are exact zeros (the results are the same floats).
    """
    if ttype == HEADING or ttype == ROLL_PITCH or ttype == VEHICLE_ATTITUDE:
        return 3, 6
    if ttype == JOINT_CONFIGURATION:
        return 6, dof
    if ttype == VEHICLE_POSITION or ttype == DEPTH:
        return 0, 3
    return 0, dof  # GRASPER_POSITION


@njit(cache=True, fastmath=False, error_model="numpy")
def weighted_rows(ttype, m, R, T, Jlin, fp, o_cinv, diag_w, Jt, row, tmp):  # type: ignore[no-untyped-def]
    """Write the task's weighted Jacobian ``J~ = J C^{-T}`` (eqs. 26-29) into ``Jt[row:row+m]``.

    ``C^{-T}`` is read from ``fp[o_cinv:]`` (dof x dof, row major); with ``diag_w`` it is
    diagonal and ``J~`` is a column scaling of ``J``. ``tmp`` (dof,) scratch.
    """
    dof = Jt.shape[1]
    for r in range(m):
        for c in range(dof):
            tmp[c] = 0.0
        if ttype == HEADING:
            for c in range(3):
                tmp[3 + c] = T[2, c]
        elif ttype == GRASPER_POSITION:
            for c in range(dof):
                tmp[c] = Jlin[r, c]
        elif ttype == ROLL_PITCH or ttype == VEHICLE_ATTITUDE:
            for c in range(3):
                tmp[3 + c] = T[r, c]
        elif ttype == JOINT_CONFIGURATION:
            tmp[6 + r] = 1.0
        elif ttype == VEHICLE_POSITION:
            for c in range(3):
                tmp[c] = R[r, c]
        else:  # DEPTH
            for c in range(3):
                tmp[c] = R[2, c]
        if diag_w:
            for c in range(dof):
                Jt[row + r, c] = tmp[c] * fp[o_cinv + c * (dof + 1)]
        else:
            for c in range(dof):
                acc = 0.0
                for j in range(dof):
                    acc += tmp[j] * fp[o_cinv + j * dof + c]
                Jt[row + r, c] = acc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def uses_euler_rates(ttype):  # type: ignore[no-untyped-def]
    """Whether a task's Jacobian needs ``T(Theta)`` (and so fails at its singularity)."""
    return ttype == HEADING or ttype == ROLL_PITCH or ttype == VEHICLE_ATTITUDE


# -- SVD and damping ---------------------------------------------------------------------------
@njit(cache=True, fastmath=False, error_model="numpy")
def jacobi_svd(B, m, lo, hi, U, s, Vt, with_u):  # type: ignore[no-untyped-def]
    """Thin SVD of the rows ``B[:m]`` (columns ``lo..hi-1``; the others must be zeros), in place.

    One-sided (Hestenes) Jacobi with de Rijk's running row norms: the rows are rotated in
    pairs (rotations accumulated in ``U[:m, :m]`` when ``with_u``) until every pair is
    orthogonal to ``JACOBI_TOL`` relative; the row norms are the singular values, the
    normalised rows the right singular vectors. It works on the rows themselves, never on
    ``B B^T``, so it keeps full accuracy for singular values down to round-off. Sorted in
    decreasing order; ``k = min(m, B.shape[1])`` (as LAPACK's thin SVD). Zero rows give
    ``s = 0`` and a zero row of ``Vt``.

    On return ``B[:m]`` holds the orthogonal rows ``U^T B`` (sorted), ``s[:m]`` the singular
    values (zero past ``k``), ``Vt[:k, lo:hi]`` the right singular vectors (``Vt`` is not
    written outside ``lo..hi-1``: every consumer reads only those columns).

    Returns:
        ``k``.
    """
    n = B.shape[1]
    if with_u:
        for i in range(m):
            for j in range(m):
                U[i, j] = 0.0
            U[i, i] = 1.0
    d = s  # running squared row norms
    if m > 1:
        for _sweep in range(JACOBI_MAX_SWEEPS):
            for i in range(m):
                acc = 0.0
                for j in range(lo, hi):
                    acc += B[i, j] * B[i, j]
                d[i] = acc
            rotated = False
            for p in range(m - 1):
                for r in range(p + 1, m):
                    alpha = d[p]
                    beta = d[r]
                    gamma = 0.0
                    for j in range(lo, hi):
                        gamma += B[p, j] * B[r, j]
                    if gamma == 0.0 or abs(gamma) <= JACOBI_TOL * math.sqrt(alpha * beta):
                        continue
                    rotated = True
                    zeta = (beta - alpha) / (2.0 * gamma)
                    t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                    c = 1.0 / math.sqrt(1.0 + t * t)
                    sn = c * t
                    d[p] = alpha - t * gamma
                    d[r] = beta + t * gamma
                    for j in range(lo, hi):
                        bp = B[p, j]
                        br = B[r, j]
                        B[p, j] = c * bp - sn * br
                        B[r, j] = sn * bp + c * br
                    if with_u:
                        for j in range(m):
                            up = U[j, p]
                            ur = U[j, r]
                            U[j, p] = c * up - sn * ur
                            U[j, r] = sn * up + c * ur
            if not rotated:
                break
    for i in range(m):
        acc = 0.0
        for j in range(lo, hi):
            acc += B[i, j] * B[i, j]
        s[i] = math.sqrt(acc)
    # Selection sort, decreasing.
    for i in range(m - 1):
        best = i
        for j in range(i + 1, m):
            if s[j] > s[best]:
                best = j
        if best != i:
            s[i], s[best] = s[best], s[i]
            for j in range(lo, hi):
                B[i, j], B[best, j] = B[best, j], B[i, j]
            if with_u:
                for j in range(m):
                    U[j, i], U[j, best] = U[j, best], U[j, i]
    k = min(m, n)
    for i in range(m):
        if i >= k:
            s[i] = 0.0
        elif s[i] > 0.0:
            inv = 1.0 / s[i]
            for j in range(lo, hi):
                Vt[i, j] = B[i, j] * inv
        else:
            for j in range(lo, hi):
                Vt[i, j] = 0.0
    return k


@njit(cache=True, fastmath=False, error_model="numpy")
def svd_small(A, U, s, Vt, B, with_u):  # type: ignore[no-untyped-def]
    """Thin SVD ``A = U[:, :k] diag(s[:k]) Vt[:k]`` of a small (m, n) matrix (all columns).

    :func:`jacobi_svd` on a copy ``B`` of ``A``; ``A`` may be ``B``. Returns ``k``.
    """
    m, n = A.shape
    B[:, :] = A
    k = jacobi_svd(B, m, 0, n, U, s, Vt, with_u)
    return k


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def rank_threshold(s, k, rtol):  # type: ignore[no-untyped-def]
    """``rtol * max(1, max(s[:k]))`` (:func:`uvms.control.damping.rank_threshold`)."""
    smax = 0.0
    for i in range(k):
        if s[i] > smax:
            smax = s[i]
    return rtol * max(1.0, smax)


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _damped(si, lam2):  # type: ignore[no-untyped-def]
    """``s / (s^2 + lam2)``, exactly ``1/s`` where ``lam2 = 0`` and 0 where ``s = 0``."""
    if lam2 == 0.0:
        return 1.0 / si if si > 0.0 else 0.0
    return si / (si * si + lam2)


@njit(cache=True, fastmath=False, error_model="numpy")
def inverse_gains(s, k, code, dp, g):  # type: ignore[no-untyped-def]
    """Inverse gains ``g[:k]`` of the damping rule ``code`` (:mod:`uvms.control.damping`).

    Parameters ``dp`` by rule: none ``[rtol]``; constant ``[lam]``; bell
    ``[epsilon, lambda_max]``; nakamura ``[w0, lambda0]``; chiaverini ``[epsilon, lambda_max]``
    (all in the units of the Jacobian, ``w0`` a product of singular values).
    """
    if code == D_NONE:
        thr = rank_threshold(s, k, dp[0])
        for i in range(k):
            g[i] = 1.0 / s[i] if s[i] > thr else 0.0
    elif code == D_CONSTANT:
        lam2 = dp[0] * dp[0]
        for i in range(k):
            g[i] = _damped(s[i], lam2)
    elif code == D_BELL:
        eps, lmax = dp[0], dp[1]
        for i in range(k):
            u = (s[i] / eps) ** 2
            lam2 = lmax**2 * (1.0 - u) ** 2 if u < 1.0 else 0.0
            g[i] = _damped(s[i], lam2)
    elif code == D_NAKAMURA:
        lam2 = 0.0
        if k > 0:
            w = 1.0
            for i in range(k):
                w *= s[i]
            if w < dp[0]:
                lam2 = dp[1] ** 2 * (1.0 - w / dp[0]) ** 2
        for i in range(k):
            g[i] = _damped(s[i], lam2)
    else:  # D_CHIAVERINI
        lam2 = 0.0
        if k > 0:
            smin = s[0]
            for i in range(k):
                if s[i] < smin:
                    smin = s[i]
            if smin < dp[0]:
                lam2 = dp[1] ** 2 * (1.0 - (smin / dp[0]) ** 2)
        for i in range(k):
            g[i] = _damped(s[i], lam2)


# -- priority schemes --------------------------------------------------------------------------
@njit(cache=True, fastmath=False, error_model="numpy")
def _solve_apply(M, U, g, Vt, k, m, x, xo, lo, hi, y, out):  # type: ignore[no-untyped-def]
    """``out = M @ (Vt[:k].T @ (g * (U[:m, :k].T @ x[xo:xo+m])))``, columns ``lo..hi-1``.

    ``M`` (n, n); ``y`` (n,) scratch. Entries of ``Vt`` outside ``lo..hi-1`` are zeros (so
    are the skipped terms).
    """
    n = M.shape[0]
    for j in range(lo, hi):
        y[j] = 0.0
    for i in range(k):
        acc = 0.0
        for r in range(m):
            acc += U[r, i] * x[xo + r]
        acc *= g[i]
        for j in range(lo, hi):
            y[j] += Vt[i, j] * acc
    for r in range(n):
        acc = 0.0
        for j in range(lo, hi):
            acc += M[r, j] * y[j]
        out[r] = acc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _add_from_tilde(fp, o_cinv, diag_w, inc, zeta):  # type: ignore[no-untyped-def]
    """``zeta += C^{-T} inc`` (diagonal shortcut: same result, products with zeros skipped)."""
    n = zeta.shape[0]
    if diag_w:
        for r in range(n):
            zeta[r] = zeta[r] + fp[o_cinv + r * (n + 1)] * inc[r]
    else:
        for r in range(n):
            acc = 0.0
            for j in range(n):
                acc += fp[o_cinv + r * n + j] * inc[j]
            zeta[r] = zeta[r] + acc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _carve(w, o, r, c):  # type: ignore[no-untyped-def]
    """A C-contiguous (r, c) view of ``w[o:o + r c]``."""
    return w[o : o + r * c].reshape((r, c))


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _rank(s, k, rtol):  # type: ignore[no-untyped-def]
    """Number of singular values above :func:`rank_threshold`."""
    thr = rank_threshold(s, k, rtol)
    rk = 0
    for j in range(k):
        if s[j] > thr:
            rk += 1
    return rk


@njit(cache=True, fastmath=False, error_model="numpy")
def _certainly_full_rank(L, p, rtol, x):  # type: ignore[no-untyped-def]
    """Whether ``L[:p, :p]`` (lower triangular) is safely of full rank under the rtol rule.

    ``sigma_min(L) >= 1 / ||L^{-1}||_F`` (within a factor ``sqrt(p)``) and
    ``sigma_max(L) <= ||L||_F``. True when that lower bound exceeds both
    ``GS_RANK_MARGIN * rtol * max(1, ||L||_F)`` -- so every singular value is far above the
    reference's threshold ``rtol * max(1, s_max)`` and its rank decision is "full rank" --
    and ``GS_MIN_RCOND * max(1, ||L||_F)`` (the stack is well conditioned, so the projector
    from the Gram-Schmidt basis agrees with the SVD's to round-off). ``x`` (>= p,) scratch.
    """
    nrm2 = 0.0
    for i in range(p):
        for j in range(i + 1):
            nrm2 += L[i, j] * L[i, j]
    inv2 = 0.0
    for col in range(p):
        for i in range(col, p):
            acc = 1.0 if i == col else 0.0
            for j in range(col, i):
                acc -= L[i, j] * x[j]
            x[i] = acc / L[i, i]
            inv2 += x[i] * x[i]
    if not inv2 < math.inf:
        return False
    lower = 1.0 / math.sqrt(inv2)
    scale = max(1.0, math.sqrt(nrm2))
    return lower > max(GS_RANK_MARGIN * rtol, GS_MIN_RCOND) * scale


@njit(cache=True, fastmath=False, error_model="numpy")
def priority_solve(  # type: ignore[no-untyped-def]
    Jt, v, aoffs, asupp, n_act, method, code, dp, rtol, fp, o_cinv, diag_w, zeta, w, o
):
    """Solve a task-priority stack in weighted coordinates (:mod:`uvms.control.priority`).

    Args:
        Jt: (m_total, n) stacked weighted Jacobians ``J~_i = J_i C^{-T}`` of the active tasks,
            highest priority first.
        v: (m_total,) stacked task velocities ``v_i``.
        aoffs: row offsets of the tasks in ``Jt``: task i is rows ``aoffs[i]..aoffs[i+1]-1``
            (stored as floats in ``w``).
        asupp: column supports, ``asupp[2i]..asupp[2i+1]-1`` (floats, :func:`task_support`).
        n_act: Number of active tasks.
        method: :data:`PAPER`, :data:`AUGMENTED` or :data:`CLASSICAL`.
        code: Damping rule code; ``dp`` its parameters (:func:`inverse_gains`).
        rtol: Rank tolerance of the exact projectors.
        fp, o_cinv: ``C^{-T}`` at ``fp[o_cinv:]``; ``diag_w``: whether it is diagonal.
        zeta: (n,) output, ``sum_i C^{-T} dzeta~_i`` (the in-order sum, as the reference).
        w, o: Scratch ``w[o:]`` of at least :func:`priority_work_size` floats.
    """
    n = Jt.shape[1]
    mt = Jt.shape[0]
    for j in range(n):
        zeta[j] = 0.0
    if n_act == 0:
        return
    U = _carve(w, o, mt, mt)
    o += mt * mt
    s = w[o : o + mt]
    o += mt
    g = w[o : o + mt]
    o += mt
    Vt = _carve(w, o, mt, n)
    o += mt * n
    B = _carve(w, o, mt, n)
    o += mt * n
    Bst = _carve(w, o, mt, n)
    o += mt * n
    Q = _carve(w, o, n, n)
    o += n * n
    y = w[o : o + n]
    o += n
    inc = w[o : o + n]
    o += n
    x = w[o : o + n]
    o += n
    for r in range(n):
        for c in range(n):
            Q[r, c] = 0.0
        Q[r, r] = 1.0
    last = n_act - 1
    if method == PAPER:
        for i in range(n_act):
            a, b = int(aoffs[i]), int(aoffs[i + 1])
            lo, hi = int(asupp[2 * i]), int(asupp[2 * i + 1])
            m = b - a
            for r in range(m):
                for c in range(lo, hi):
                    B[r, c] = Jt[a + r, c]
            k = jacobi_svd(B, m, lo, hi, U, s, Vt, True)
            inverse_gains(s, k, code, dp, g)
            _solve_apply(Q, U, g, Vt, k, m, v, a, lo, hi, y, inc)
            _add_from_tilde(fp, o_cinv, diag_w, inc, zeta)
            if i < last:
                # Q = Q - ((Q @ V) * (g s)) @ Vt
                for r in range(n):
                    for j in range(k):
                        acc = 0.0
                        for c in range(lo, hi):
                            acc += Q[r, c] * Vt[j, c]
                        y[j] = acc * (g[j] * s[j])
                    for c in range(lo, hi):
                        acc = 0.0
                        for j in range(k):
                            acc += y[j] * Vt[j, c]
                        Q[r, c] = Q[r, c] - acc
    elif method == AUGMENTED:
        G = _carve(w, o, n, n)  # orthonormal rows spanning the stack (Gram-Schmidt)
        o += n * n
        L = _carve(w, o, n, n)  # stack = L @ G[:p], L lower triangular
        o += n * n
        tmp = w[o : o + n]
        o += n
        p = 0
        gs = True  # the stack so far is certainly of full row rank and N = I - G^T G
        hlo, hhi = n, 0  # hull of the supports of the stacked tasks
        for i in range(n_act):
            a, b = int(aoffs[i]), int(aoffs[i + 1])
            lo, hi = int(asupp[2 * i]), int(asupp[2 * i + 1])
            m = b - a
            hlo, hhi = min(hlo, lo), max(hhi, hi)
            for r in range(m):
                for c in range(lo, hi):
                    B[r, c] = Jt[a + r, c]
            k = jacobi_svd(B, m, lo, hi, U, s, Vt, True)
            inverse_gains(s, k, code, dp, g)
            _solve_apply(Q, U, g, Vt, k, m, v, a, lo, hi, y, inc)
            _add_from_tilde(fp, o_cinv, diag_w, inc, zeta)
            if i == last:
                break
            # N = I - V_r V_r^T of the stack [J~_1; ..; J~_i] (exact, rank by the rtol rule).
            if gs:
                # Modified Gram-Schmidt with one re-orthogonalisation: append the new rows.
                p0 = p
                for r in range(m):
                    if p >= n:
                        gs = False
                        break
                    for c in range(n):
                        tmp[c] = Jt[a + r, c]
                    for j in range(p):
                        L[p, j] = 0.0
                    for _pass in range(2):
                        for j in range(p):
                            acc = 0.0
                            for c in range(n):
                                acc += tmp[c] * G[j, c]
                            L[p, j] += acc
                            for c in range(n):
                                tmp[c] -= acc * G[j, c]
                    acc = 0.0
                    for c in range(n):
                        acc += tmp[c] * tmp[c]
                    nr = math.sqrt(acc)
                    if not nr > 0.0:
                        gs = False
                        break
                    L[p, p] = nr
                    inv = 1.0 / nr
                    for c in range(n):
                        G[p, c] = tmp[c] * inv
                    p += 1
                if gs:
                    gs = _certainly_full_rank(L, p, rtol, x)
                if gs:
                    for j in range(p0, p):
                        for r in range(n):
                            gr = G[j, r]
                            for c in range(n):
                                Q[r, c] = Q[r, c] - gr * G[j, c]
                    continue
                # Not certainly of full rank: the SVD of the whole stack from here on.
                for r in range(b):
                    for c in range(n):
                        Bst[r, c] = Jt[r, c]
            else:
                # Start from the orthogonal rows U^T [J~_1; ..; J~_{i-1}] of the previous
                # stacked SVD (same singular values and right vectors, fewer rotations).
                for r in range(a, b):
                    for c in range(n):
                        Bst[r, c] = Jt[r, c]
            kk = jacobi_svd(Bst, b, hlo, hhi, U, s, Vt, False)
            rk = _rank(s, kk, rtol)
            for r in range(n):
                for c in range(n):
                    Q[r, c] = 1.0 if r == c else 0.0
            for r in range(hlo, hhi):
                for c in range(hlo, hhi):
                    acc = 0.0
                    for j in range(rk):
                        acc += Vt[j, r] * Vt[j, c]
                    Q[r, c] = (1.0 if r == c else 0.0) - acc
    else:  # CLASSICAL
        rho = w[o : o + n]
        o += n
        res = w[o : o + mt]
        o += mt
        for j in range(n):
            rho[j] = 0.0
        hlo, hhi = n, 0  # hull of the supports so far: Q = I outside it
        for i in range(n_act):
            a, b = int(aoffs[i]), int(aoffs[i + 1])
            lo, hi = int(asupp[2 * i]), int(asupp[2 * i + 1])
            m = b - a
            slo, shi = min(hlo, lo), max(hhi, hi)  # support of Jhat = J~_i Q
            # Jhat = J~_i Q ; residual = v_i - J~_i rho
            # Q = I outside the block hlo..hhi: outside it J~_i Q is J~_i, and inside it only
            # the rows hlo..hhi of Q are non-zero (the terms skipped are exact zeros).
            jlo, jhi = max(lo, hlo), min(hi, hhi)
            for r in range(m):
                acc2 = 0.0
                for c in range(slo, shi):
                    if hlo <= c < hhi:
                        acc = 0.0
                        for j in range(jlo, jhi):
                            acc += Jt[a + r, j] * Q[j, c]
                        B[r, c] = acc
                    elif lo <= c < hi:
                        B[r, c] = Jt[a + r, c]
                    else:
                        B[r, c] = 0.0
                for c in range(lo, hi):
                    acc2 += Jt[a + r, c] * rho[c]
                res[r] = v[a + r] - acc2
            k = jacobi_svd(B, m, slo, shi, U, s, Vt, True)
            inverse_gains(s, k, code, dp, g)
            _solve_apply(Q, U, g, Vt, k, m, res, 0, slo, shi, y, inc)
            for c in range(n):
                rho[c] = rho[c] + inc[c]
            _add_from_tilde(fp, o_cinv, diag_w, inc, zeta)
            if i < last:
                rk = _rank(s, k, rtol)
                # Q = Q - (Q @ V_r) @ V_r^T (rows outside slo..shi: Q V_r = 0, unchanged)
                for r in range(slo, shi):
                    for j in range(rk):
                        acc = 0.0
                        for c in range(slo, shi):
                            acc += Q[r, c] * Vt[j, c]
                        y[j] = acc
                    for c in range(slo, shi):
                        acc = 0.0
                        for j in range(rk):
                            acc += y[j] * Vt[j, c]
                        Q[r, c] = Q[r, c] - acc
            hlo, hhi = slo, shi


@njit(cache=True, fastmath=False, error_model="numpy")
def priority_work_size(mt, n):  # type: ignore[no-untyped-def]
    """Floats of scratch :func:`priority_solve` needs for ``m_total`` rows and ``n`` columns."""
    return mt * mt + 3 * mt + 3 * mt * n + 5 * n + 3 * n * n + 2 * n


# -- the control step -------------------------------------------------------------------------
@njit(cache=True, fastmath=False, error_model="numpy")
def layout(ip):  # type: ignore[no-untyped-def]
    """Offsets into ``fp`` of the packed problem.

    Returns:
        ``(o_dh, o_mount, o_cinv, o_dp, o_rtol, o_target, o_k1, o_k2, o_ang, o_zero, end)``;
        ``fp[o_zero:end]`` is ``m_total`` zeros (the default reference rates).
    """
    n = ip[IP_N]
    nt = ip[IP_T]
    mt = ip[IP_M]
    dof = 6 + n
    o_dh = 0
    o_mount = o_dh + 4 * n
    o_cinv = o_mount + 16
    o_dp = o_cinv + dof * dof
    o_rtol = o_dp + 4
    o_target = o_rtol + 1
    o_k1 = o_target + mt
    o_k2 = o_k1 + nt
    o_ang = o_k2 + nt
    o_zero = o_ang + mt
    end = o_zero + mt
    return o_dh, o_mount, o_cinv, o_dp, o_rtol, o_target, o_k1, o_k2, o_ang, o_zero, end


@njit(cache=True, fastmath=False, error_model="numpy")
def work_size(ip):  # type: ignore[no-untyped-def]
    """Floats of scratch one control step needs (:func:`step_kernel`'s ``work``)."""
    n = ip[IP_N]
    nt = ip[IP_T]
    mt = ip[IP_M]
    dof = 6 + n
    kin = 9 * (n + 1) + 3 * (n + 1) + 27 + 9 + 9 + 3 * dof + 3
    stack = mt * dof + mt + (nt + 1) + 2 * nt + dof
    return mt + kin + stack + priority_work_size(mt, dof)


@njit(cache=True, fastmath=False, error_model="numpy")
def _kinematics_and_values(q, fp, ip, work):  # type: ignore[no-untyped-def]
    """Kinematics and every task's value at ``q`` into ``work`` (layout of :func:`_step_core`).

    Returns:
        True if ``T(Theta)`` is singular at ``q``.
    """
    n = ip[IP_N]
    nt = ip[IP_T]
    mt = ip[IP_M]
    dof = 6 + n
    dh = _carve(fp, 0, n, 4)  # layout(ip): o_dh = 0, o_mount = 4 n
    mount = _carve(fp, 4 * n, 4, 4)
    o = mt
    grasper = work[o : o + 3]
    o += 3
    R = _carve(work, o, 3, 3)
    o += 9
    T = _carve(work, o, 3, 3)
    o += 9
    Jlin = _carve(work, o, 3, dof)
    o += 3 * dof
    F = work[o : o + 9 * (n + 1)].reshape((n + 1, 3, 3))
    o += 9 * (n + 1)
    P = _carve(work, o, n + 1, 3)
    o += 3 * (n + 1)
    ks = work[o : o + 27]
    singular = kinematics(q, dh, mount, R, T, grasper, Jlin, F, P, ks)
    b = IP_HEADER + 2 * nt
    for i in range(nt):
        a = ip[b + i]
        task_value(ip[IP_HEADER + i], q, grasper, work, a, ip[b + i + 1] - a)
    return singular


@njit(cache=True, fastmath=False, error_model="numpy")
def _step_core(q, sigma_d, sigma_dot_d, active, fp, ip, zeta, work, prepared):  # type: ignore[no-untyped-def]
    """One control step: kinematics, task stack, priority resolution. Returns a status code.

    Inactive tasks (``active[i] == 0``) are left out of the stack
    (:meth:`uvms.control.Controller.stack`). On return ``work`` holds (first) ``sigma``
    (m_total,), every task's value, then the grasper position (3,). With ``prepared``, the
    kinematics of ``q`` are taken as already in ``work`` (an earlier call of
    :func:`_kinematics_and_values` with the same ``q``).
    """
    n = ip[IP_N]
    nt = ip[IP_T]
    method = ip[IP_METHOD]
    code = ip[IP_DAMP]
    mt = ip[IP_M]
    diag_w = ip[IP_DIAG] != 0
    _o_dh, _o_m, o_cinv, o_dp, o_rtol, _o_t, o_k1, o_k2, o_ang, _o_z, _end = layout(ip)
    dof = 6 + n
    if prepared:
        singular = abs(math.cos(q[4])) < PITCH_SINGULARITY_TOL
    else:
        singular = _kinematics_and_values(q, fp, ip, work)
    o = mt + 3
    R = _carve(work, o, 3, 3)
    o += 9
    T = _carve(work, o, 3, 3)
    o += 9
    Jlin = _carve(work, o, 3, dof)
    o += 3 * dof
    o += 9 * (n + 1) + 3 * (n + 1) + 27
    Jt = _carve(work, o, mt, dof)
    o += mt * dof
    v = work[o : o + mt]
    o += mt
    aoffs = work[o : o + nt + 1]
    o += nt + 1
    asupp = work[o : o + 2 * nt]
    o += 2 * nt
    tmp = work[o : o + dof]
    o += dof
    aoffs[0] = 0.0
    na = 0
    row = 0
    b0 = IP_HEADER + 2 * nt
    for i in range(nt):
        if active[i] == 0:
            continue
        ttype = ip[IP_HEADER + i]
        if singular and uses_euler_rates(ttype):
            return SINGULAR
        a = ip[b0 + i]
        m = ip[b0 + i + 1] - a
        weighted_rows(ttype, m, R, T, Jlin, fp, o_cinv, diag_w, Jt, row, tmp)
        ki1, ki2 = fp[o_k1 + i], fp[o_k2 + i]
        for r in range(m):
            e = sigma_d[a + r] - work[a + r]
            if fp[o_ang + a + r] != 0.0:
                e = wrap_angle(e)
            v[row + r] = ki2 * e + ki1 * sigma_dot_d[a + r]
        if diag_w:
            lo, hi = task_support(ttype, dof)
        else:
            lo, hi = 0, dof
        asupp[2 * na] = lo
        asupp[2 * na + 1] = hi
        row += m
        na += 1
        aoffs[na] = row
    priority_solve(
        Jt[:row],
        v,
        aoffs,
        asupp,
        na,
        method,
        code,
        fp[o_dp:o_rtol],
        fp[o_rtol],
        fp,
        o_cinv,
        diag_w,
        zeta,
        work,
        o,
    )
    return OK


@njit(cache=True, fastmath=False, error_model="numpy")
def step_kernel(q, sigma_d, sigma_dot_d, active, fp, ip, zeta, work):  # type: ignore[no-untyped-def]
    """One control step into ``zeta`` (6+n,); returns :data:`OK` or :data:`SINGULAR`.

    ``active`` (n_tasks,) int64 flags; ``work`` a scratch array of :func:`work_size` floats
    (reused across calls).
    """
    return _step_core(q, sigma_d, sigma_dot_d, active, fp, ip, zeta, work, False)


@njit(cache=True, fastmath=False, error_model="numpy")
def step_default_kernel(q, fp, ip, zeta, work):  # type: ignore[no-untyped-def]
    """:func:`step_kernel` with the packed defaults: targets, zero rates, every task active.

    Fewer arguments than :func:`step_kernel`, so a cheaper call from Python.
    """
    nt = ip[IP_T]
    mt = ip[IP_M]
    lay = layout(ip)
    o_t, o_z = lay[5], lay[9]
    o_act = IP_HEADER + 3 * nt + 1
    return _step_core(
        q,
        fp[o_t : o_t + mt],
        fp[o_z : o_z + mt],
        ip[o_act : o_act + nt],
        fp,
        ip,
        zeta,
        work,
        False,
    )


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def step_batch_kernel(Q, sigma_d, sigma_dot_d, active, fp, ip, Z, status, chunks):  # type: ignore[no-untyped-def]
    """:func:`step_kernel` for every row of ``Q`` (B, 6+n), in parallel (numba prange).

    ``sigma_d``/``sigma_dot_d`` are (B, m_total), ``Z`` (B, 6+n) and ``status`` (B,) outputs.
    The states are split into ``chunks`` contiguous chunks. Each chunk works on its own
    copies of everything it reads (problem, flags, one state at a time) and its own
    scratch, so the threads share no array in the loop but the outputs: no reference-count
    traffic on a shared array, no false sharing.
    """
    B = Q.shape[0]
    dof = Q.shape[1]
    mt = sigma_d.shape[1]
    size = work_size(ip)
    for c in prange(chunks):
        work = np.empty(size)
        fpl = fp.copy()
        ipl = ip.copy()
        act = active.copy()
        q = np.empty(dof)
        sd = np.empty(mt)
        sr = np.empty(mt)
        z = np.empty(dof)
        lo = (B * c) // chunks
        hi = (B * (c + 1)) // chunks
        for b in range(lo, hi):
            for j in range(dof):
                q[j] = Q[b, j]
            for j in range(mt):
                sd[j] = sigma_d[b, j]
                sr[j] = sigma_dot_d[b, j]
            status[b] = _step_core(q, sd, sr, act, fpl, ipl, z, work, False)
            for j in range(dof):
                Z[b, j] = z[j]


# -- the closed loop ---------------------------------------------------------------------------
@njit(cache=True, fastmath=False, error_model="numpy")
def se3_step(p, R, nu, dt, p_out, R_out):  # type: ignore[no-untyped-def]
    """Exact SE(3) step of the body twist ``nu`` held ``dt`` s (:func:`..integrate.se3_step`).

    ``R_out = R exp(K)``, ``p_out = p + R V lin`` with ``K = S(phi)``, ``phi = omega dt``;
    written with scalars (no scratch): the same operations as the matrix form.
    """
    ph0, ph1, ph2 = nu[3] * dt, nu[4] * dt, nu[5] * dt
    theta = math.sqrt(ph0 * ph0 + ph1 * ph1 + ph2 * ph2)
    # K = [[0, -ph2, ph1], [ph2, 0, -ph0], [-ph1, ph0, 0]]
    k00, k01, k02 = 0.0, -ph2, ph1
    k10, k11, k12 = ph2, 0.0, -ph0
    k20, k21, k22 = -ph1, ph0, 0.0
    # K2 = K @ K, row by row, products in the order of the matrix loop
    q00 = k00 * k00 + k01 * k10 + k02 * k20
    q01 = k00 * k01 + k01 * k11 + k02 * k21
    q02 = k00 * k02 + k01 * k12 + k02 * k22
    q10 = k10 * k00 + k11 * k10 + k12 * k20
    q11 = k10 * k01 + k11 * k11 + k12 * k21
    q12 = k10 * k02 + k11 * k12 + k12 * k22
    q20 = k20 * k00 + k21 * k10 + k22 * k20
    q21 = k20 * k01 + k21 * k11 + k22 * k21
    q22 = k20 * k02 + k21 * k12 + k22 * k22
    if theta < 1e-6:
        A = 1.0 - theta**2 / 6.0
        B = 0.5 - theta**2 / 24.0
        C = 1.0 / 6.0 - theta**2 / 120.0
    else:
        A = math.sin(theta) / theta
        B = (1.0 - math.cos(theta)) / theta**2
        C = (theta - math.sin(theta)) / theta**3
    e00, e01, e02 = 1.0 + A * k00 + B * q00, A * k01 + B * q01, A * k02 + B * q02
    e10, e11, e12 = A * k10 + B * q10, 1.0 + A * k11 + B * q11, A * k12 + B * q12
    e20, e21, e22 = A * k20 + B * q20, A * k21 + B * q21, 1.0 + A * k22 + B * q22
    l0, l1, l2 = nu[0] * dt, nu[1] * dt, nu[2] * dt
    lin0 = (1.0 + B * k00 + C * q00) * l0 + (B * k01 + C * q01) * l1 + (B * k02 + C * q02) * l2
    lin1 = (B * k10 + C * q10) * l0 + (1.0 + B * k11 + C * q11) * l1 + (B * k12 + C * q12) * l2
    lin2 = (B * k20 + C * q20) * l0 + (B * k21 + C * q21) * l1 + (1.0 + B * k22 + C * q22) * l2
    for r in range(3):
        r0, r1, r2 = R[r, 0], R[r, 1], R[r, 2]
        p_out[r] = p[r] + (r0 * lin0 + r1 * lin1 + r2 * lin2)
        R_out[r, 0] = r0 * e00 + r1 * e10 + r2 * e20
        R_out[r, 1] = r0 * e01 + r1 * e11 + r2 * e21
        R_out[r, 2] = r0 * e02 + r1 * e12 + r2 * e22


@njit(cache=True, fastmath=False, error_model="numpy")
def profile_timing(shape, duration, accel, tau):  # type: ignore[no-untyped-def]
    """``(s, s_dot)`` of a profile (:meth:`uvms.simulation.profiles.Profile.timing`)."""
    if shape == PROF_STEP or tau >= duration:
        return 1.0, 0.0
    if tau <= 0.0:
        return 0.0, 0.0
    T = duration
    x = tau / T
    if shape == PROF_QUINTIC:
        s = x**3 * (10.0 + x * (-15.0 + 6.0 * x))
        s_dot = 30.0 * x**2 * (1.0 - x) ** 2 / T
        return s, s_dot
    f = accel
    peak = 1.0 / (1.0 - f)
    if x < f:
        return 0.5 * peak * x * x / f, peak * x / f / T
    if x <= 1.0 - f:
        return peak * (x - 0.5 * f), peak / T
    r = 1.0 - x
    return 1.0 - 0.5 * peak * r * r / f, peak * r / f / T


@njit(cache=True, fastmath=False, error_model="numpy")
def simulate_kernel(  # type: ignore[no-untyped-def]
    fp,
    ip,
    q0,
    obj,
    dt,
    steps,
    vel_limits,
    joint_limits,
    enforce,
    act_code,
    act_param,
    prof_code,
    prof_param,
    drift_code,
    current,
    amplitude,
    period,
    data,
    activated_at,
    saturation,
):
    """The closed-loop mission of :func:`uvms.simulation.simulate`, step for step.

    Args:
        fp, ip: The packed problem (:func:`layout`).
        q0: (6+n,) initial configuration.
        obj: (3,) object position, m.
        dt: Step, s. ``steps``: number of steps (the log has ``steps + 1`` rows).
        vel_limits: (6+n,) bounds of |zeta|. ``joint_limits``: (n, 2), rad.
        enforce: Clip joint rates at the position limits.
        act_code, act_param: (T,) activation codes and their parameter (s or m).
        prof_code: (T,) profile codes; ``prof_param`` (T, 2) ``[duration_s, accel_fraction]``.
        drift_code: :data:`DRIFT_NONE`, :data:`DRIFT_CONSTANT` (``c = current``) or
            :data:`DRIFT_VARYING` (``c(t) = current + amplitude sin(2 pi t / period)``): the
            ocean current added to ``p`` after each SE(3) step, ``p += c(t) dt``
            (:meth:`uvms.simulation.disturbances.Disturbances.current_at`, evaluated at the
            step's time ``t = k dt``, and :func:`uvms.simulation.integrate.drift`).
        current, amplitude: (3,) world-frame current and amplitude of its variation, m/s.
        period: Period of the variation, s.
        data: (steps+1, columns) output log (:func:`uvms.simulation.result.log_columns`).
        activated_at: (T,) output assignment times (NaN if never).
        saturation: (steps+1,) output saturation factors.

    Returns:
        ``(status, step)``: :data:`OK`, or :data:`SINGULAR` and the step where ``T(Theta)``
        was singular.
    """
    n = ip[IP_N]
    nt = ip[IP_T]
    mt = ip[IP_M]
    dof = 6 + n
    offs = ip[IP_HEADER + 2 * nt : IP_HEADER + 3 * nt + 1]
    o_target = layout(ip)[5]
    target = fp[o_target : o_target + mt]
    o_ang = layout(ip)[8]
    ang = fp[o_ang : o_ang + mt]
    p = q0[:3].copy()
    R = np.empty((3, 3))
    rotation_from_euler(q0[3], q0[4], q0[5], R)
    joints = q0[6:].copy()
    p2 = np.empty(3)
    R2 = np.empty((3, 3))
    q = np.empty(dof)
    active = np.zeros(nt, dtype=np.int64)
    start = np.zeros(mt)
    work = np.empty(work_size(ip))
    sigma = work[0:mt]  # task values, written by _step_core
    sigma_d = np.empty(mt)
    sigma_dot_d = np.empty(mt)
    zeta = np.empty(dof)
    activated_at[:] = np.nan
    for k in range(steps + 1):
        t = k * dt
        q[0:3] = p
        euler_from_rotation(R, q[3:6])
        q[6:] = joints
        # grasper position and task values at q (State(robot, q)), kept for the solve below
        _kinematics_and_values(q, fp, ip, work)
        grasper = work[mt : mt + 3]
        d0, d1, d2 = grasper[0] - obj[0], grasper[1] - obj[1], grasper[2] - obj[2]
        distance = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        for i in range(nt):
            a, b = offs[i], offs[i + 1]
            if not active[i]:
                code = act_code[i]
                met = (
                    code == ACT_START
                    or (code == ACT_AFTER and t >= act_param[i] - 1e-12)
                    or (code == ACT_NEAR and distance <= act_param[i])
                )
                if met:
                    active[i] = 1
                    start[a:b] = sigma[a:b]
                    activated_at[i] = t
            if active[i]:
                s, s_dot = profile_timing(
                    prof_code[i], prof_param[i, 0], prof_param[i, 1], t - activated_at[i]
                )
                for r in range(a, b):
                    delta = target[r] - start[r]
                    if ang[r] != 0.0:
                        delta = wrap_angle(delta)
                    sigma_d[r] = start[r] + s * delta
                    sigma_dot_d[r] = s_dot * delta
            else:
                for r in range(a, b):
                    sigma_d[r] = 0.0
                    sigma_dot_d[r] = 0.0
        status = _step_core(q, sigma_d, sigma_dot_d, active, fp, ip, zeta, work, True)
        if status != OK:
            return status, k
        # saturate
        worst = 0.0
        for j in range(dof):
            ratio = abs(zeta[j]) / vel_limits[j]
            if ratio > worst:
                worst = ratio
        if worst <= 1.0:
            saturation[k] = 1.0
        else:
            for j in range(dof):
                zeta[j] = zeta[j] / worst
            saturation[k] = 1.0 / worst
        if enforce:
            for j in range(n):
                lo = (joint_limits[j, 0] - joints[j]) / dt
                hi = (joint_limits[j, 1] - joints[j]) / dt
                lo = min(lo, 0.0)
                hi = max(hi, 0.0)
                zeta[6 + j] = min(max(zeta[6 + j], lo), hi)
        row = data[k]
        row[0] = t
        row[1 : 1 + dof] = q
        row[1 + dof : 1 + 2 * dof] = zeta
        row[1 + 2 * dof : 4 + 2 * dof] = grasper
        col = 4 + 2 * dof
        for i in range(nt):
            a, b = offs[i], offs[i + 1]
            m = b - a
            if active[i]:
                for r in range(m):
                    e = target[a + r] - sigma[a + r]
                    if ang[a + r] != 0.0:
                        e = wrap_angle(e)
                    row[col + r] = e
                row[col + m] = 1.0
            else:
                for r in range(m + 1):
                    row[col + r] = 0.0
            col += m + 1
        if k < steps:
            se3_step(p, R, zeta, dt, p2, R2)
            p[:] = p2
            R[:, :] = R2
            if drift_code == DRIFT_CONSTANT:
                for r in range(3):
                    p[r] = p[r] + current[r] * dt
            elif drift_code == DRIFT_VARYING:
                w = math.sin(2.0 * math.pi * t / period)
                for r in range(3):
                    c = current[r] + amplitude[r] * w
                    p[r] = p[r] + c * dt
            for j in range(n):
                joints[j] = joints[j] + zeta[6 + j] * dt
    return OK, steps
