"""The mission loop (compiled): the twin of :class:`uvms.simulation.loop.ReferenceRunner`.

:class:`NumbaRunner` packs a mission once -- the control problem (:func:`.pack.pack_problem`)
and the loop's own data (activations, profiles, limits, disturbances, the log layout) -- and
runs it a chunk of rows at a time with :func:`run_chunk`, step for step what the reference
does. Its state (pose, joints, assignments) lives in two arrays between chunks, so a run can
stream to disk, report progress and stop on Ctrl-C without changing a single number. Sensor
noise is drawn in Python per chunk from the same generator and in the same order as the
reference, so noisy logs agree too.

Named offsets: mission floats ``mf`` and ints ``mi``, state ``sf``/``si`` and the loop's
scratch ``lw`` each have their segments listed below (``MF_*``, ``MI_*``, ``SF_*``, ``SI_*``,
``LW_*``); the offset of segment k is ``mi[k + <its base>]``.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms._validation import FloatArray
from uvms.backends.numba._jit import jit
from uvms.backends.numba.controller import raise_for_status
from uvms.backends.numba.dynloop import (
    current_at,
    dynamic_advance,
    dynamic_observe,
    dynamic_row,
    pack_dynamic,
)
from uvms.backends.numba.integrate import se3_step
from uvms.backends.numba.layout import (
    F_LOWER,
    F_TARGET,
    F_UPPER,
    FS,
    G_ROTATION,
    H_MT,
    H_N,
    H_NT,
    I_GRP_DIM,
    I_GRP_KIND,
    I_GRP_ROW,
    I_ROW_ANG,
    I_TASK_GRP,
    I_TASK_INEQ,
    I_TASK_ROW,
    IS,
    IW_LEVEL,
    IW_NLEV,
    IWS,
    OK,
    SINGULAR,
    W_ACTROW,
    W_GRASPER,
    W_INCS,
    W_R,
    W_RG,
    W_SIGMA,
    WS,
)
from uvms.backends.numba.pack import pack_problem
from uvms.backends.numba.profiles import PROFILE_CODES, profile_timing
from uvms.backends.numba.rotations import (
    euler_from_rotation,
    rotation_from_euler,
    so3_exp,
    so3_log,
    wrap_angle,
)
from uvms.backends.numba.saturation import saturate_levels
from uvms.backends.numba.step import KERNELS, evaluate, solve
from uvms.backends.numba.tasks import task_error
from uvms.backends.numba.views import fview, fview2, iview
from uvms.control.damping import DEFAULT_RTOL
from uvms.simulation.loop import DIVERGENCE_BOUND, divergence, layout_of, state_divergence
from uvms.simulation.mission import Mission
from uvms.simulation.observer import observer_gain
from uvms.simulation.summary import RunInfo

__all__ = ["NumbaRunner", "run_chunk"]

IntArray = NDArray[np.int64]

# -- activation codes (uvms.simulation.activation.Activation) -------------------------------
ACT_START = 0
ACT_AFTER = 1
ACT_NEAR = 2
ACTIVATION_CODES = {"start": ACT_START, "after": ACT_AFTER, "near": ACT_NEAR}

# -- ocean-current codes (uvms.simulation.disturbances.Disturbances) --------------------------
DRIFT_NONE = 0
DRIFT_CONSTANT = 1
DRIFT_VARYING = 2

# -- saturation modes (uvms.simulation.mission.Mission.saturation) ---------------------------
SAT_LEVELS = 0
SAT_UNIFORM = 1
SATURATION_CODES = {"levels": SAT_LEVELS, "uniform": SAT_UNIFORM}

# -- why a run stopped ----------------------------------------------------------------------
STOP_NONE = 0
STOP_SINGULAR = 1  # an active task needed T(Theta) at pitch +-90 deg
STOP_DIVERGED = 2  # uvms.simulation.loop.divergence: a non-finite zeta, command or grasper
STOP_DIVERGED_STATE = 5  # uvms.simulation.loop.state_divergence: q beyond DIVERGENCE_BOUND
STOP_SINGULAR_START = 3  # ... at the very first step (the reference raises)
STOP_BAD_CODE = 4  # a packing bug

# -- mi header: scalars, then the offsets of the segments -----------------------------------
MI_STEPS = 0
MI_MOVING = 1
MI_ENFORCE = 2
MI_DRIFT = 3
MI_STUCK = 4  # 0-based stuck joint, -1: none
MI_NOISY = 5
MI_SATURATION = 6  # SAT_LEVELS or SAT_UNIFORM
MI_SCALARS = 7
# float segments of mf (offsets at mi[MI_SCALARS + k])
MF_DT = 0
MF_OBJ0 = 1
MF_OBJV = 2
MF_VLIM = 3
MF_JLIM = 4
MF_ACTP = 5
MF_PROFP = 6
MF_CURRENT = 7
MF_AMPL = 8
MF_PERIOD = 9
MF_STUCK_FROM = 10
MF_TRANS = 11  # (nt,) transition times, s
MF_RELEASE = 12  # (nt,) release times, s (NaN: never)
MF_KI = 13  # (mt,) each row's integral gain ki (0: none)
MF_ILIM = 14  # (mt,) each row's integral bound (inf: none)
MF_OBS = 15  # (1,) the current observer's step gain 1 - exp(-dt/T) (0: no observer)
MF_COUNT = 16
# int segments of mi (offsets at mi[MI_SCALARS + MF_COUNT + k])
MI_ACT = 0
MI_PROF = 1
MI_FOLLOW = 2
MI_LAYOUT = 3
MI_COUNT = 4
# state floats sf, state ints si (offsets at mi[MI_SCALARS + MF_COUNT + MI_COUNT + k])
SF_P = 0
SF_R = 1
SF_JOINTS = 2
SF_START = 3
SF_ACTIVATED = 4
SF_ABORT_PITCH = 5
SF_INT = 6  # (mt,) each row's error integral
SF_OBS = 7  # (9,) the observer: c_hat, the last measured position, the last commanded velocity
SF_COUNT = 8
SI_K = 0
SI_STOP = 1
SI_ACTIVE = 2
SI_COUNT = 3
# loop scratch lw
LW_SD = 0
LW_RATE = 1
LW_ACT = 2
LW_SIGMA = 3
LW_G = 4
LW_RG = 5
LW_Q = 6
LW_QN = 7
LW_CMD = 8
LW_ZETA = 9
LW_P2 = 10
LW_R2 = 11
LW_TRG = 12
LW_TRATE = 13
LW_GEO = 14
LW_OBJ = 15
LW_BOXLO = 16
LW_BOXHI = 17
LW_SCALES = 18
LW_BIAS = 19  # (mt,) the integral term ki I of each row
LW_EI = 20  # (mt,) the error the integral takes
LW_TSCALE = 21  # (nt,) each task's saturation scale this step
LW_COUNT = 22

_FB = MI_SCALARS
_IB = MI_SCALARS + MF_COUNT
_SFB = _IB + MI_COUNT
_SIB = _SFB + SF_COUNT
_LWB = _SIB + SI_COUNT
MI_HEADER = _LWB + LW_COUNT

# the layout's offsets (uvms.simulation.layout.LogLayout.offsets)
LO_Q, LO_ZETA, LO_GRASPER, LO_CMD, LO_SAT, LO_OBJ, LO_WIDTH, LO_TASKS = 0, 1, 2, 3, 4, 5, 6, 7


@jit
def _geodesic(sd, rate, start, target, a, s, s_dot, geo):  # type: ignore[no-untyped-def]
    """Rows ``a..a+2`` of the SO(3) geodesic reference (:func:`..grasper_orientation.
    geodesic_reference`): ZYX angles of ``R_0 exp(s w)``, rate ``s_dot R_0 w``."""
    R0 = fview2(geo, 0, 3, 3)
    Rd = fview2(geo, 9, 3, 3)
    M = fview2(geo, 18, 3, 3)
    E = fview2(geo, 27, 3, 3)
    wv = fview(geo, 36, 3)
    rotation_from_euler(start[a], start[a + 1], start[a + 2], R0)
    rotation_from_euler(target[a], target[a + 1], target[a + 2], Rd)
    for r in range(3):
        for c in range(3):
            M[r, c] = R0[0, r] * Rd[0, c] + R0[1, r] * Rd[1, c] + R0[2, r] * Rd[2, c]
    so3_log(M, wv)
    so3_exp(s * wv[0], s * wv[1], s * wv[2], E)
    for r in range(3):
        for c in range(3):
            M[r, c] = R0[r, 0] * E[0, c] + R0[r, 1] * E[1, c] + R0[r, 2] * E[2, c]
    euler_from_rotation(M, fview(sd, a, 3))
    for r in range(3):
        rate[a + r] = s_dot * (R0[r, 0] * wv[0] + R0[r, 1] * wv[1] + R0[r, 2] * wv[2])


@jit
def _level(t, assigned_at, transition_s, release_at):  # type: ignore[no-untyped-def]
    """:meth:`uvms.simulation.activation.Activation.level` (NaN ``release_at``: never)."""
    if transition_s == 0.0:
        up = 1.0
    else:
        c = min(max((t - assigned_at) / transition_s, 0.0), 1.0)
        up = math.sin(0.5 * math.pi * c) ** 2
    if math.isnan(release_at) or t < release_at - 1e-12:
        return up
    if transition_s == 0.0:
        return 0.0
    c = min(max((t - release_at) / transition_s, 0.0), 1.0)
    return up * (1.0 - math.sin(0.5 * math.pi * c) ** 2)


@jit
def _integral_bias(integ, kir, bias):  # type: ignore[no-untyped-def]
    """``bias = ki I`` row by row (:mod:`uvms.simulation.observer`)."""
    for r in range(integ.shape[0]):
        bias[r] = kir[r] * integ[r]


@jit
def _advance_integrals(sd, act, tscale, dt, fp, ip, w, kir, ilim, integ, ei, scratch):  # type: ignore[no-untyped-def]
    """One step of the error integrals after the solve (:func:`uvms.simulation.observer.
    integrate_error`): frozen on the rows of a task at activation 0 or whose contribution was
    saturated this step (``tscale[i] < 1``); ``e`` is the error the controller used."""
    nt = ip[H_NT]
    mt = ip[H_MT]
    sigma = fview(w, ip[WS + W_SIGMA], mt)
    Rg = fview2(w, ip[WS + W_RG], 3, 3)
    o_trow = ip[IS + I_TASK_ROW]
    ineq = iview(ip, ip[IS + I_TASK_INEQ], nt)
    for i in range(nt):
        a, b = ip[o_trow + i], ip[o_trow + i + 1]
        if ineq[i] != 0 or b == a or kir[a] == 0.0 or act[a] == 0.0 or tscale[i] < 1.0:
            continue
        task_error(i, sd, sigma, Rg, ip, scratch, ei, 0)
        for r in range(a, b):
            x = integ[r] + ei[r] * dt
            integ[r] = min(max(x, -ilim[r]), ilim[r])


@jit
def _observe(obs, pm, dt, gain, k):  # type: ignore[no-untyped-def]
    """The observer's update with the measured position ``pm`` (:class:`uvms.simulation.
    observer.CurrentObserver.update`); ``obs`` = [c_hat, last position, last command]."""
    if k > 0:
        for r in range(3):
            vm = (pm[r] - obs[3 + r]) / dt
            obs[r] = obs[r] + gain * (vm - obs[6 + r] - obs[r])
    for r in range(3):
        obs[3 + r] = pm[r]


@jit
def _feed_forward(obs, zeta, Rm, vlim):  # type: ignore[no-untyped-def]
    """``zeta[:3] <- clip(zeta[:3] - R^T c_hat, -L, L)``; remember ``R zeta[:3]``
    (:meth:`uvms.simulation.observer.CurrentObserver.feed_forward`)."""
    u0 = zeta[0] - (Rm[0, 0] * obs[0] + Rm[1, 0] * obs[1] + Rm[2, 0] * obs[2])
    u1 = zeta[1] - (Rm[0, 1] * obs[0] + Rm[1, 1] * obs[1] + Rm[2, 1] * obs[2])
    u2 = zeta[2] - (Rm[0, 2] * obs[0] + Rm[1, 2] * obs[1] + Rm[2, 2] * obs[2])
    zeta[0] = min(max(u0, -vlim[0]), vlim[0])
    zeta[1] = min(max(u1, -vlim[1]), vlim[1])
    zeta[2] = min(max(u2, -vlim[2]), vlim[2])
    for r in range(3):
        obs[6 + r] = Rm[r, 0] * zeta[0] + Rm[r, 1] * zeta[1] + Rm[r, 2] * zeta[2]


@jit
def run_chunk(fp, ip, mf, mi, sf, si, noise, out, w, iw, lw, dyn_f, dyn_p, dyn_i, dyn_s, dyn_w):  # type: ignore[no-untyped-def]
    """Run steps of the mission until ``out`` (rows, width) is full or the run ends.

    ``dyn_*``: the dynamic model (:func:`.dynloop.pack_dynamic`); when ``dyn_i[0]`` is set
    zeta commands the dynamics instead of being integrated.

    Step for step :meth:`uvms.simulation.loop.ReferenceRunner._step` (read q, assign, refer,
    solve, limit, log, integrate). ``noise`` (rows, 6+n): the measurement noise of each step
    (zeros when noiseless). Returns the number of rows written; the state in ``sf``/``si``
    (step index, why it stopped) carries over to the next call.
    """
    n = ip[H_N]
    dof = 6 + n
    nt = ip[H_NT]
    mt = ip[H_MT]
    steps = mi[MI_STEPS]
    moving = mi[MI_MOVING] != 0
    noisy = mi[MI_NOISY] != 0
    stuck = mi[MI_STUCK]
    dt = mf[mi[_FB + MF_DT]]
    obj0 = fview(mf, mi[_FB + MF_OBJ0], 3)
    objv = fview(mf, mi[_FB + MF_OBJV], 3)
    vlim = fview(mf, mi[_FB + MF_VLIM], dof)
    jlim = fview2(mf, mi[_FB + MF_JLIM], n, 2)
    actp = fview(mf, mi[_FB + MF_ACTP], nt)
    profp = fview2(mf, mi[_FB + MF_PROFP], nt, 2)
    current = fview(mf, mi[_FB + MF_CURRENT], 3)
    ampl = fview(mf, mi[_FB + MF_AMPL], 3)
    period = mf[mi[_FB + MF_PERIOD]]
    stuck_from = mf[mi[_FB + MF_STUCK_FROM]]
    actc = iview(mi, mi[_IB + MI_ACT], nt)
    profc = iview(mi, mi[_IB + MI_PROF], nt)
    follow = iview(mi, mi[_IB + MI_FOLLOW], mt)
    lay = iview(mi, mi[_IB + MI_LAYOUT], LO_TASKS + nt + 1)
    kir = fview(mf, mi[_FB + MF_KI], mt)
    ilim = fview(mf, mi[_FB + MF_ILIM], mt)
    obs_gain = mf[mi[_FB + MF_OBS]]
    integ = fview(sf, mi[_SFB + SF_INT], mt)
    obs = fview(sf, mi[_SFB + SF_OBS], 9)
    bias = fview(lw, mi[_LWB + LW_BIAS], mt)
    ei = fview(lw, mi[_LWB + LW_EI], mt)
    Rm = fview2(w, ip[WS + W_R], 3, 3)
    tscale = fview(lw, mi[_LWB + LW_TSCALE], nt)
    level_task = iview(iw, ip[IWS + IW_LEVEL], nt)
    p = fview(sf, mi[_SFB + SF_P], 3)
    R = fview2(sf, mi[_SFB + SF_R], 3, 3)
    joints = fview(sf, mi[_SFB + SF_JOINTS], n)
    start = fview(sf, mi[_SFB + SF_START], mt)
    activated = fview(sf, mi[_SFB + SF_ACTIVATED], nt)
    active = iview(si, mi[_SIB + SI_ACTIVE], nt)
    sd = fview(lw, mi[_LWB + LW_SD], mt)
    rate = fview(lw, mi[_LWB + LW_RATE], mt)
    act = fview(lw, mi[_LWB + LW_ACT], mt)
    sig_true = fview(lw, mi[_LWB + LW_SIGMA], mt)
    g_true = fview(lw, mi[_LWB + LW_G], 3)
    Rg_true = fview2(lw, mi[_LWB + LW_RG], 3, 3)
    q = fview(lw, mi[_LWB + LW_Q], dof)
    qn = fview(lw, mi[_LWB + LW_QN], dof)
    cmd = fview(lw, mi[_LWB + LW_CMD], dof)
    zeta = fview(lw, mi[_LWB + LW_ZETA], dof)
    p2 = fview(lw, mi[_LWB + LW_P2], 3)
    R2 = fview2(lw, mi[_LWB + LW_R2], 3, 3)
    trg = fview(lw, mi[_LWB + LW_TRG], mt)
    trate = fview(lw, mi[_LWB + LW_TRATE], mt)
    geo = fview(lw, mi[_LWB + LW_GEO], 40)
    sigma = fview(w, ip[WS + W_SIGMA], mt)
    incs = fview2(w, ip[WS + W_INCS], nt, dof)
    actrow = fview(w, ip[WS + W_ACTROW], mt)
    lower = fview(fp, ip[FS + F_LOWER], mt)
    upper = fview(fp, ip[FS + F_UPPER], mt)
    ineq = iview(ip, ip[IS + I_TASK_INEQ], nt)
    trans = fview(mf, mi[_FB + MF_TRANS], nt)
    release = fview(mf, mi[_FB + MF_RELEASE], nt)
    box_lo = fview(lw, mi[_LWB + LW_BOXLO], dof)
    box_hi = fview(lw, mi[_LWB + LW_BOXHI], dof)
    scales = fview(lw, mi[_LWB + LW_SCALES], nt)
    grasper = fview(w, ip[WS + W_GRASPER], 3)
    Rg = fview2(w, ip[WS + W_RG], 3, 3)
    target = fview(fp, ip[FS + F_TARGET], mt)
    o_trow = ip[IS + I_TASK_ROW]
    o_tgrp = ip[IS + I_TASK_GRP]
    o_gkind = ip[IS + I_GRP_KIND]
    o_grow = ip[IS + I_GRP_ROW]
    o_gdim = ip[IS + I_GRP_DIM]
    o_ang = ip[IS + I_ROW_ANG]
    obj = fview(lw, mi[_LWB + LW_OBJ], 3)
    dynamic = dyn_i[0] != 0
    # Scalars the steps read, loaded once: kept in registers (a store into a float array
    # would otherwise make the compiled code reload them from the int arrays every step).
    lay_q, lay_zeta, lay_cmd = lay[LO_Q], lay[LO_ZETA], lay[LO_CMD]
    lay_grasper, lay_sat, lay_obj = lay[LO_GRASPER], lay[LO_SAT], lay[LO_OBJ]
    lay_current = lay[LO_TASKS + nt]
    levels = mi[MI_SATURATION] == SAT_LEVELS
    enforce = mi[MI_ENFORCE] != 0
    drift = mi[MI_DRIFT]
    at_nlev = ip[IWS + IW_NLEV]
    at_abort_pitch = mi[_SFB + SF_ABORT_PITCH]
    integral = False  # some row has integral action (else the bias stays 0 and I is unused)
    for r in range(mt):
        if kir[r] != 0.0:
            integral = True
    # The true state the log reads: w's own segments (evaluated at q), or, when the step
    # evaluates again at the measured q, the copies taken before.
    log_sigma = sig_true if noisy else sigma
    log_g = g_true if noisy else grasper
    log_Rg = Rg_true if noisy else Rg
    rows = out.shape[0]
    written = 0
    while written < rows and si[SI_STOP] == STOP_NONE and si[SI_K] <= steps:
        k = si[SI_K]
        t = k * dt
        row = out[written]
        q[0], q[1], q[2] = p[0], p[1], p[2]
        euler_from_rotation(R, fview(q, 3, 3))
        for j in range(n):
            q[6 + j] = joints[j]
        diverged = False  # the test of uvms.simulation.loop.state_divergence
        for j in range(dof):
            if not abs(q[j]) <= DIVERGENCE_BOUND:  # also NaN
                diverged = True
        if diverged:
            si[SI_STOP] = STOP_DIVERGED_STATE
            break
        for r in range(3):
            obj[r] = obj0[r] + objv[r] * t if moving else obj0[r]
        singular, ok = evaluate(q, obj, fp, ip, w)
        if not ok:
            si[SI_STOP] = STOP_BAD_CODE
            break
        if noisy:  # what the log needs of the true state, before w holds the measured one
            for r in range(mt):
                sig_true[r] = sigma[r]
            for r in range(3):
                g_true[r] = grasper[r]
                for c in range(3):
                    Rg_true[r, c] = Rg[r, c]
            for j in range(dof):
                qn[j] = q[j] + noise[written, j]
            singular, ok = evaluate(qn, obj, fp, ip, w)
        d0, d1, d2 = grasper[0] - obj[0], grasper[1] - obj[1], grasper[2] - obj[2]
        distance = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        for i in range(nt):
            a, b = ip[o_trow + i], ip[o_trow + i + 1]
            if active[i] == 0:
                code = actc[i]
                met = (
                    code == ACT_START
                    or (code == ACT_AFTER and t >= actp[i] - 1e-12)
                    or (code == ACT_NEAR and distance <= actp[i])
                )
                if met:
                    active[i] = 1
                    for r in range(a, b):
                        start[r] = sigma[r]
                        integ[r] = 0.0
                    activated[i] = t
            for r in range(a, b):
                if moving and follow[r] >= 0:
                    trg[r] = obj[follow[r]]
                    trate[r] = objv[follow[r]]
                else:
                    trg[r] = target[r]
                    trate[r] = 0.0
            if active[i] != 0:
                s, s_dot = profile_timing(profc[i], profp[i, 0], profp[i, 1], t - activated[i])
                for gi in range(ip[o_tgrp + i], ip[o_tgrp + i + 1]):
                    r0 = ip[o_grow + gi]
                    if ip[o_gkind + gi] == G_ROTATION:
                        _geodesic(sd, rate, start, trg, r0, s, s_dot, geo)
                    else:
                        for r in range(r0, r0 + ip[o_gdim + gi]):
                            delta = trg[r] - start[r]
                            if ip[o_ang + r] != 0:
                                delta = wrap_angle(delta)
                            sd[r] = start[r] + s * delta
                            rate[r] = s_dot * delta + s * trate[r]
                level = _level(t, activated[i], trans[i], release[i])
                for r in range(a, b):
                    act[r] = level
            else:
                for r in range(a, b):
                    sd[r] = 0.0
                    rate[r] = 0.0
                    act[r] = 0.0
        if obs_gain > 0.0 and dynamic:
            dynamic_observe(obs, R, obs_gain, dt, dyn_f, dyn_p, dyn_s)
        elif obs_gain > 0.0:
            _observe(obs, qn if noisy else q, dt, obs_gain, k)
        if integral:
            _integral_bias(integ, kir, bias)
        status = solve(sd, rate, bias, act, singular, fp, ip, w, iw, cmd)
        if status != OK:
            if status == SINGULAR:
                si[SI_STOP] = STOP_SINGULAR_START if k == 0 else STOP_SINGULAR
                sf[at_abort_pitch] = qn[4] if noisy else q[4]
            else:
                si[SI_STOP] = STOP_BAD_CODE
            break
        # the velocity limits and the joint ranges
        if levels:
            for j in range(dof):
                box_lo[j] = -vlim[j]
                box_hi[j] = vlim[j]
            if enforce:
                for j in range(n):
                    lo = min((jlim[j, 0] - joints[j]) / dt, 0.0)
                    hi = max((jlim[j, 1] - joints[j]) / dt, 0.0)
                    box_lo[6 + j] = max(box_lo[6 + j], lo)
                    box_hi[6 + j] = min(box_hi[6 + j], hi)
            nlev = iw[at_nlev]
            saturate_levels(incs, nlev, box_lo, box_hi, zeta, scales)
            scale = 1.0
            for i in range(nt):
                tscale[i] = 1.0
            for lv in range(nlev):
                tscale[level_task[lv]] = scales[lv]
                if scales[lv] < scale:
                    scale = scales[lv]
        else:  # uvms 0.1: one scale for the whole zeta, then the joint-range clip
            worst = 0.0
            for j in range(dof):
                ratio = abs(cmd[j]) / vlim[j]
                if ratio > worst:
                    worst = ratio
            scale = 1.0
            for j in range(dof):
                zeta[j] = cmd[j]
            if worst > 1.0:
                for j in range(dof):
                    zeta[j] = cmd[j] / worst
                scale = 1.0 / worst
            for i in range(nt):
                tscale[i] = scale
            if enforce:
                for j in range(n):
                    lo = min((jlim[j, 0] - joints[j]) / dt, 0.0)
                    hi = max((jlim[j, 1] - joints[j]) / dt, 0.0)
                    zeta[6 + j] = min(max(zeta[6 + j], lo), hi)
        if stuck >= 0 and t >= stuck_from - 1e-12:
            zeta[6 + stuck] = 0.0
        if obs_gain > 0.0 and not dynamic:
            _feed_forward(obs, zeta, Rm, vlim)
        if integral:
            _advance_integrals(sd, act, tscale, dt, fp, ip, w, kir, ilim, integ, ei, geo)
        # the row
        row[0] = t
        for j in range(dof):
            row[lay_q + j] = q[j]
            row[lay_zeta + j] = zeta[j]
            row[lay_cmd + j] = cmd[j]
        for r in range(3):
            row[lay_grasper + r] = log_g[r]
        row[lay_sat] = scale
        for i in range(nt):
            a, b = ip[o_trow + i], ip[o_trow + i + 1]
            col = lay[LO_TASKS + i]
            m = b - a
            if ineq[i] != 0:
                for r in range(a, b):
                    row[col + r - a] = min(log_sigma[r] - lower[r], upper[r] - log_sigma[r])
            elif active[i] != 0:
                task_error(i, trg, log_sigma, log_Rg, ip, geo, row, col - a)
            else:
                for r in range(m):
                    row[col + r] = 0.0
            for r in range(a, b):
                row[col + m + r - a] = actrow[r]
            row[col + 2 * m] = 1.0 if active[i] != 0 else 0.0
        if lay_obj >= 0:
            for r in range(3):
                row[lay_obj + r] = obj[r]
        cur = lay_current
        if cur >= 0:
            sw = math.sin(2.0 * math.pi * t / period) if drift == DRIFT_VARYING else 0.0
            for r in range(3):
                row[cur + r] = current[r] + ampl[r] * sw if drift != DRIFT_NONE else 0.0
                row[cur + 3 + r] = obs[r]
        if dynamic:
            current_at(
                drift != DRIFT_NONE, drift == DRIFT_VARYING, current, ampl,
                period, t, dyn_s, n, dyn_p[1],
            )  # fmt: skip
            dynamic_row(row, zeta, dyn_f, dyn_p, dyn_i, dyn_s, dyn_w)
        written += 1
        si[SI_K] = k + 1
        diverged = False  # the test of uvms.simulation.loop.divergence
        for j in range(dof):
            if not (math.isfinite(zeta[j]) and math.isfinite(cmd[j])):
                diverged = True
        for r in range(3):
            if not math.isfinite(log_g[r]):
                diverged = True
        if diverged:
            si[SI_STOP] = STOP_DIVERGED
            break
        if k < steps and dynamic:
            dynamic_advance(p, R, joints, zeta, dt, dyn_f, dyn_p, dyn_i, dyn_s, dyn_w)
        elif k < steps:
            se3_step(p, R, zeta, dt, p2, R2)
            for r in range(3):
                p[r] = p2[r]
                for c in range(3):
                    R[r, c] = R2[r, c]
            if drift == DRIFT_CONSTANT:
                for r in range(3):
                    p[r] = p[r] + current[r] * dt
            elif drift == DRIFT_VARYING:
                sw = math.sin(2.0 * math.pi * t / period)
                for r in range(3):
                    p[r] = p[r] + (current[r] + ampl[r] * sw) * dt
            for j in range(n):
                joints[j] = joints[j] + zeta[6 + j] * dt
    return written


def _segments(parts: Sequence[ArrayLike], dtype: type) -> tuple[NDArray[np.generic], list[int]]:
    """Concatenate ``parts``; return the array and the offset of each part."""
    arrays: list[NDArray[np.generic]] = [np.asarray(p, dtype=dtype).ravel() for p in parts]
    flat = np.concatenate(arrays) if arrays else np.zeros(0, dtype=dtype)
    return np.ascontiguousarray(flat, dtype=dtype), _starts([a.shape[0] for a in arrays])


def _starts(sizes: Sequence[int]) -> list[int]:
    """The start of each of consecutive segments of ``sizes``: ``[0, s0, s0 + s1, ...]``."""
    return [0, *itertools.accumulate(sizes)][: len(sizes)]


class NumbaRunner:
    """A mission on the compiled backend, advanced a chunk of rows at a time.

    Args:
        mission: The mission.

    Raises:
        UnsupportedError: A task, damping rule or method the backend cannot run (named).
    """

    backend = "numba"

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.layout = layout_of(mission)
        robot = mission.robot
        tasks = [s.task for s in mission.tasks]
        packed = pack_problem(
            robot, tasks, mission.method, mission.damping, mission.weights, DEFAULT_RTOL, KERNELS
        )
        self._packed = packed
        n = robot.n_joints
        dof = robot.dof
        nt = len(tasks)
        mt = packed.m_total
        dist = mission.disturbances
        drift, current, ampl, period = DRIFT_NONE, np.zeros(3), np.zeros(3), math.inf
        if dist is not None and dist.has_current:
            current = np.array(dist.current)
            if math.isinf(dist.variation_period) or not np.any(dist.variation_amplitude):
                drift = DRIFT_CONSTANT
            else:
                drift, ampl, period = (
                    DRIFT_VARYING,
                    np.array(dist.variation_amplitude),
                    float(dist.variation_period),
                )
        follow = np.full(mt, -1, dtype=np.int64)
        for spec, sl in zip(mission.tasks, packed.slices.values(), strict=True):
            if spec.follows_object:
                follow[sl.start : sl.start + 3] = [0, 1, 2]
        act_param = [
            s.activation.after_s if s.activation.when == "after" else s.activation.within_m
            for s in mission.tasks
        ]
        mf, fo = _segments(
            [
                [mission.dt],
                mission.object_position,
                np.zeros(3) if mission.object_velocity is None else mission.object_velocity,
                np.asarray(mission.velocity_limits, dtype=np.float64),
                np.asarray(robot.joint_limits, dtype=np.float64),
                act_param,
                [[s.profile.duration_s, s.profile.accel_fraction] for s in mission.tasks],
                current,
                ampl,
                [period],
                [dist.stuck_from if dist is not None else 0.0],
                [s.activation.transition_s for s in mission.tasks],
                [
                    np.nan if s.activation.release_after_s is None else s.activation.release_after_s
                    for s in mission.tasks
                ],
                np.concatenate([np.full(t.dim, t.ki) for t in tasks]),
                np.concatenate([np.full(t.dim, t.integral_limit) for t in tasks]),
                [
                    0.0
                    if mission.observer_time_constant is None
                    else observer_gain(mission.dt, mission.observer_time_constant)
                ],
            ],
            np.float64,
        )
        stuck = -1 if dist is None or dist.stuck_joint is None else int(dist.stuck_joint)
        noisy = dist is not None and dist.has_noise
        ints, io = _segments(
            [
                [ACTIVATION_CODES[s.activation.when] for s in mission.tasks],
                [PROFILE_CODES[s.profile.shape] for s in mission.tasks],
                follow,
                self.layout.offsets(),
            ],
            np.int64,
        )
        sf_sizes = [3, 9, n, mt, nt, 1, mt, 9]
        si_sizes = [1, 1, nt]
        lw_sizes = [mt, mt, mt, mt, 3, 9, dof, dof, dof, dof, 3, 9, mt, mt, 40, 3, dof, dof, nt]
        lw_sizes += [mt, mt, nt]
        head = np.zeros(MI_HEADER, dtype=np.int64)
        head[MI_STEPS] = mission.steps
        head[MI_MOVING] = int(mission.object_velocity is not None)
        head[MI_ENFORCE] = int(mission.enforce_joint_limits)
        head[MI_DRIFT] = drift
        head[MI_STUCK] = stuck
        head[MI_NOISY] = int(noisy)
        head[MI_SATURATION] = SATURATION_CODES[mission.saturation]
        head[_FB : _FB + MF_COUNT] = fo
        head[_IB : _IB + MI_COUNT] = np.asarray(io) + MI_HEADER
        head[_SFB : _SFB + SF_COUNT] = _starts(sf_sizes)
        head[_SIB : _SIB + SI_COUNT] = _starts(si_sizes)
        head[_LWB : _LWB + LW_COUNT] = _starts(lw_sizes)
        self._mf = mf
        self._mi: IntArray = np.ascontiguousarray(np.concatenate([head, ints]), dtype=np.int64)
        sf = np.zeros(sum(sf_sizes))
        self._sf = sf
        self._sf_seg(SF_P)[:] = mission.q0[:3]
        R0 = np.empty((3, 3))
        rotation_from_euler(*mission.q0[3:6], R0)
        self._sf_seg(SF_R)[:] = R0.ravel()
        self._sf_seg(SF_JOINTS)[:] = mission.q0[6:]
        self._sf_seg(SF_ACTIVATED)[:] = np.nan
        self._si = np.zeros(sum(si_sizes), dtype=np.int64)
        self._lw = np.zeros(sum(lw_sizes))
        self._w = np.zeros(packed.work_size)
        self._iw = np.zeros(packed.iwork_size, dtype=np.int64)
        self._noisy = noisy
        self._rng = np.random.default_rng(dist.seed) if dist is not None else None
        self._sigma_q = dist.noise_sigma(n) if dist is not None else None
        self._quiet = np.zeros((0, dof))
        self._steps = mission.steps
        self._dof = dof
        self._nt = nt
        self.info = RunInfo(backend=self.backend, activated_at=[None] * nt)
        self.info.wall = 0.0
        self._dyn = pack_dynamic(mission, self.layout)

    def _sf_seg(self, k: int) -> FloatArray:
        """State float segment ``k`` (a view of ``sf``)."""
        start = int(self._mi[_SFB + k])
        stop = int(self._mi[_SFB + k + 1]) if k + 1 < SF_COUNT else self._sf.shape[0]
        return self._sf[start:stop]

    @property
    def done(self) -> bool:
        return bool(self._si[SI_STOP] != STOP_NONE or self._si[SI_K] > self._steps)

    def advance(self, out: FloatArray) -> int:
        if self.done:
            return 0
        k0 = int(self._si[SI_K])
        rows = min(out.shape[0], self._steps + 1 - k0)
        if self._noisy and self._rng is not None and self._sigma_q is not None:
            noise = self._rng.standard_normal((rows, self._dof)) * self._sigma_q
        else:
            noise = np.zeros((rows, self._dof)) if rows > self._quiet.shape[0] else self._quiet
            self._quiet = noise
        wall = time.perf_counter()
        written = int(
            run_chunk(
                self._packed.fp,
                self._packed.ip,
                self._mf,
                self._mi,
                self._sf,
                self._si,
                noise,
                out[:rows],
                self._w,
                self._iw,
                self._lw,
                *self._dyn,
            )
        )
        self.info.wall += time.perf_counter() - wall
        self.info.rows += written
        self._finish_chunk(out[written - 1] if written else None)
        return written

    def _finish_chunk(self, last: FloatArray | None) -> None:
        at = self._sf_seg(SF_ACTIVATED)
        self.info.activated_at = [None if math.isnan(a) else float(a) for a in at]
        stop = int(self._si[SI_STOP])
        if stop == STOP_NONE:
            return
        k = int(self._si[SI_K])
        t = k * self.mission.dt
        pitch = float(self._sf_seg(SF_ABORT_PITCH)[0])
        q = np.zeros(self._dof)
        q[4] = pitch
        if stop == STOP_SINGULAR_START:
            raise_for_status(SINGULAR, q)
        if stop == STOP_SINGULAR:
            try:
                raise_for_status(SINGULAR, q)
            except Exception as exc:
                self.info.aborted_at = t
                self.info.abort_reason = f"representation singularity at t = {t:.4g} s: {exc}"
        elif stop == STOP_DIVERGED and last is not None:
            t = (k - 1) * self.mission.dt
            self.info.aborted_at = t
            self.info.abort_reason = divergence(last, self.layout, t)
        elif stop == STOP_DIVERGED_STATE:
            self.info.aborted_at = t
            self.info.abort_reason = state_divergence(np.full(1, np.inf), t)
        else:
            raise_for_status(2, q)
