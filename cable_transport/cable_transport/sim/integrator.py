"""Fixed-step RK4 with the unilateral cable handling and constraint projection.

One :func:`step`: (1) the onboard controllers turn the inputs into saturated motor commands
(zero-order hold over the step); (2) classical RK4 on the flat state with the cable tensions
solved as an LCP at every stage (dynamics.evaluate) for the cables taut at the step start;
(3) rotations are re-orthonormalised (one Newton polar step, the drift is O(dt^5)); (4)
cables.post_step: cables that reached their length jerk taut (impulse LCP, restitution e;
inelastic below the settling speed), taut cables get the position + velocity projection with
an active set recomputed as it moves (no cable ends a step longer than its length), separating
cables go slack. A slack cable reaching its length inside the step splits the step there
(quadratic crossing estimate + one refinement); one resting on its length joins at the start.

:func:`_step_with` is the readable form of one step (engine = numpy reference or the
per-call kernel pieces); with numba, :func:`advance` (and :func:`step` = advance with one
step) runs the same loop for all n steps in one compiled call, kernel_step._advance.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ..model import Team
from . import cables as _cables
from . import checks as _checks
from . import dynamics as _dyn
from . import kernel
from .onboard import commands
from .params import SimParams, sim_params
from .state import SimConfig, SimState, StepInfo, UavInputs

Array = NDArray[np.float64]
E3 = np.array([0.0, 0.0, 1.0])


def _polar_step(R: Array) -> Array:
    """One Newton-Schulz step towards the closest rotation, batched (...,3,3)."""
    RtR = np.swapaxes(R, -1, -2) @ R
    return R @ (1.5 * np.eye(3) - 0.5 * RtR)


_FIELDS = ("p_W", "R_WL", "v_W", "omega_W", "a_W", "R_WB", "v_uav_W", "omega_B",
           "thrust_actual", "torque_actual")


def _own_buffer(state: SimState) -> Array | None:
    """The private read-only buffer of a state produced by :func:`step` (None otherwise)."""
    base = state.p_W.base
    if base is not None and base.ndim == 1 and not base.flags.writeable and base.shape[0] == _dyn.state_size(state.m):
        if all(getattr(state, f).base is base for f in _FIELDS[1:]):
            return base
    return None


def pack_state(state: SimState, base: Array | None = None) -> Array:
    """Flat state vector (dynamics.unpack layout). States produced by :func:`step` are views
    of one private buffer, which is reused (read-only) instead of copied (``base``: that
    buffer when the caller already looked it up)."""
    base = _own_buffer(state) if base is None else base
    if base is not None:
        return base
    return _dyn.pack(state.p_W, state.R_WL, state.v_W, state.omega_W, state.a_W, state.R_WB,
                     state.v_uav_W, state.omega_B, state.thrust_actual, state.torque_actual)


def unpack_state(y: Array, m: int, t: float, taut: NDArray[np.bool_], tension: Array) -> SimState:
    y = np.array(y) if y.flags.writeable else y
    y.setflags(write=False)  # the state's arrays are read-only views of this buffer
    p, R, v, w, a, RB, va, wB, thr, tq = _dyn.unpack(y, m)
    return SimState(t=t, p_W=p, R_WL=R, v_W=v, omega_W=w, a_W=a, R_WB=RB, v_uav_W=va,
                    omega_B=wB, thrust_actual=thr, torque_actual=tq, taut=taut, tension=tension)


def _grasp_W(P: SimParams, state_p: Array, R: Array) -> Array:
    return state_p + P.grasp_L @ R.T


def _use_kernel(cfg: SimConfig) -> bool:
    if cfg.use_kernel == "off":
        return False
    if cfg.use_kernel == "on" and not kernel.AVAILABLE:
        raise RuntimeError("SimConfig.use_kernel='on' but numba is not installed")
    return kernel.AVAILABLE


def rk4(P: SimParams, cfg: SimConfig, y: Array, h: float, thr_cmd: Array, tq_cmd: Array,
        taut: NDArray[np.bool_], u_g: Array | None, warm: NDArray[np.bool_], bias: Array | None = None):
    """One classical RK4 step of length h (numpy reference). Returns (y_new, mean tension (m,),
    mean grasp wrench (G,6), active set, LCP iterations, residual (m,)); rotations
    re-orthonormalised."""
    ks, ts, hs = [], [], []
    yi = y
    iters = 0
    for c in (0.0, 0.5, 0.5, 1.0):
        if c:
            yi = y + (c * h) * ks[-1]
        dy, t, hg, warm, iters = _dyn.evaluate(P, cfg, yi, thr_cmd, tq_cmd, taut, u_g, warm, bias)
        ks.append(dy); ts.append(t); hs.append(hg)
    y = y + (h / 6.0) * (ks[0] + 2.0 * ks[1] + 2.0 * ks[2] + ks[3])
    _, R, _, _, _, RB, _, _, thr, tq = _dyn.unpack(y, P.m)
    R[:] = _polar_step(R)
    RB[:] = _polar_step(RB)
    lag = P.tau > 0.0
    thr[~lag] = thr_cmd[~lag]
    tq[~lag] = tq_cmd[~lag]
    return (y, (ts[0] + 2.0 * ts[1] + 2.0 * ts[2] + ts[3]) / 6.0,
            (hs[0] + 2.0 * hs[1] + 2.0 * hs[2] + hs[3]) / 6.0, warm, iters, _residual(P, y))


def _residual(P: SimParams, y: Array) -> Array:
    p, R, v, w, a, RB, va, wB, thr, tq = _dyn.unpack(y, P.m)
    return _cables.cable_state(P, p, R, v, w, a, va)[2]


def _rates(P: SimParams, y: Array) -> tuple[Array, Array]:
    """(phi (m,) [m], phid (m,) [m/s]) of the cables at the flat state y."""
    p, R, v, w, a, RB, va, wB, thr, tq = _dyn.unpack(y, P.m)
    return _cables.cable_state(P, p, R, v, w, a, va)[2:]


class _NumpyEngine:
    commands = staticmethod(commands)
    rk4 = staticmethod(rk4)
    post_step = staticmethod(_cables.post_step)
    residual = staticmethod(_residual)
    rates = staticmethod(_rates)


MAX_EVENTS_PER_STEP = 8
START_CONTACT_TIME = 1e-9  # [s] a crossing located this close to the segment start is at it


def crossing_fraction(phi0: float, b: float, phi1: float) -> float:
    """Fraction s in [0, 1] of a segment at which a slack cable reaches its length, from the
    quadratic ``phi(s) = phi0 + b s + c s^2`` through phi(0) = phi0, phi'(0) = b = phid0 h and
    phi(1) = phi1 >= 0 (constant relative acceleration over the segment; a linear estimate
    puts the crossing of a cable that starts at its length and first shortens at s = 0).

    The upward root (phi' >= 0 there) is ``-2 phi0 / (b + sqrt(b^2 - 4 c phi0))``; a cable at
    or beyond its length at the start that is not separating crosses at s = 0."""
    if phi0 >= 0.0:
        if b >= 0.0 or phi0 > 0.0:
            return 0.0
    c = phi1 - phi0 - b
    disc = max(b * b - 4.0 * c * phi0, 0.0)
    sq = disc ** 0.5
    if b + sq > 0.0:
        s = -2.0 * phi0 / (b + sq)
    elif c != 0.0:
        s = (-b + sq) / (2.0 * c)
    else:
        s = 1.0
    return min(1.0, max(0.0, s))


def contact_bias(taut: NDArray[np.bool_], phid0: Array, tol: float, h: float) -> Array:
    """Right-hand-side bias (m,) [m/s^2] of the tension LCP (dynamics.evaluate) over a segment
    of length h: ``min(phid0 + tol, 0) / h`` for taut cables, 0 otherwise.

    A contact kept in the taut set while it still shortens slowly (below its settling speed,
    cables.post_step) may accelerate back to zero speed over the segment before its tension
    engages; without it the tension would hold it shortening at constant speed. Zero on the
    smooth taut motion (|phid0| < slack_velocity_tol after the velocity projection), so that
    motion is integrated exactly as before."""
    return np.where(taut, np.minimum(phid0 + tol, 0.0) / h, 0.0)


def _refit(phi0: float, b: float, s: float, pa: float) -> float:
    """Crossing fraction from the quadratic through phi(0) = phi0, phi'(0) = b, phi(s) = pa
    (one refinement with the residual pa of an integration to s), as a quadratic whose
    value at 1 is phi1 for :func:`crossing_fraction`."""
    c = (pa - phi0 - b * s) / (s * s)
    return crossing_fraction(phi0, b, phi0 + b + c)


def step(
    team: Team, cfg: SimConfig, state: SimState, inputs: UavInputs,
    ground_wrench: Array | None = None,
) -> tuple[SimState, StepInfo]:
    """Advance one physics step of cfg.dt (see module docstring).

    ground_wrench (G,6): u_g of paper 2, eq. (1), [force_W, torque_W] at each grasp point.
    A slack cable that reaches its length inside the step is located (quadratic estimate of
    the crossing time from phi, phid at the segment start and phi at its end, one
    refinement: :func:`crossing_fraction`), the step is split there, the jerk is applied at
    the contact configuration and the rest of the step is integrated with the new taut set.
    (Paper 1 models taut cables, Sec. III: J_R of eq. (12) is the constraint Jacobian of the
    taut set; the unilateral slack/taut handling is the simulator's.)
    A slack cable resting on its length joins the taut set; contacts slower than the settling
    speed are inelastic (cables.post_step). Reported tension = force delivered over the step,
    impulses included (StepInfo.tension).
    """
    return advance(team, cfg, state, inputs, 1, ground_wrench)


def _warm_start(state: SimState) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(taut, LCP warm start) at the step start: cables taut that carried tension."""
    taut = np.array(state.taut, dtype=bool)
    warm = taut & ((state.tension > 0.0) if state.tension is not None else True)
    return taut, warm


def _ground(P: SimParams, ground_wrench: Array | None) -> Array | None:
    return None if ground_wrench is None or P.G == 0 else np.asarray(ground_wrench, float).reshape(P.G, 6)


def _step_with(E, P: SimParams, team: Team, cfg: SimConfig, state: SimState, inputs: UavInputs,
               u_g: Array | None) -> tuple[SimState, StepInfo]:
    """One step with the engine E (the readable reference of kernel_step._step; see step).

    Event loop: integrate the rest of the step with the current taut set; if slack cables end
    it at or beyond their length, locate the first crossing (:func:`crossing_fraction`, one
    refinement), split the step there and apply the contact (cables.post_step); a crossing at
    the segment start (a slack cable resting on its length) is applied before integrating.
    Settling speed of each contact: ``dt * max(g, a_rel)`` with a_rel the relative approach
    acceleration of the cable over the trial segment (what its free motion adds to the
    approach speed in one step, as gravity does to a resting load).
    Reported tension = delivered force over the step: ``(integral of t dt + impulses) / dt``.
    """
    m = P.m
    thr_cmd, tq_cmd = E.commands(P, state, inputs)
    taut, warm = _warm_start(state)
    y = pack_state(state)
    dt = cfg.dt
    h_left = dt
    t_acc = np.zeros(m)
    hg_acc = np.zeros((P.G, 6))
    impulse = np.zeros(m)
    n_slack = n_taut = 0
    phi_end = None
    for event in range(MAX_EVENTS_PER_STEP + 1):
        phi0, phid0 = E.rates(P, y)
        bias = contact_bias(taut, phid0, cfg.slack_velocity_tol, h_left)
        y1, tm, hm, warm1, iters, phi1 = E.rk4(P, cfg, y, h_left, thr_cmd, tq_cmd, taut, u_g, warm, bias)
        h_used = h_left
        v_settle = P.gravity * dt
        newly = ~taut & (phi1 >= 0.0)
        if newly.any():
            v_settle = dt * np.maximum(P.gravity, (E.rates(P, y1)[1] - phid0) / h_left)
        if event < MAX_EVENTS_PER_STEP and newly.any():
            s_all = [crossing_fraction(phi0[i], phid0[i] * h_left, phi1[i]) if newly[i] else 2.0
                     for i in range(m)]
            j = int(np.argmin(s_all))
            sj = float(s_all[j])
            if sj * h_left <= START_CONTACT_TIME:
                # contact at the segment start: apply it, then integrate the segment again
                y, taut_new, imp, ns, nt, phi_end = E.post_step(
                    P, cfg.restitution, cfg.projection, cfg.projection_tol, cfg.slack_velocity_tol,
                    y.copy(), taut, 1e-6, v_settle)
                impulse += imp
                n_slack += ns
                n_taut += nt
                warm = (warm | taut_new) & taut_new
                taut = taut_new
                continue
            # one refinement of the crossing time of cable j
            ya, tma, hma, wa, ia, pha = E.rk4(P, cfg, y, sj * h_left, thr_cmd, tq_cmd, taut, u_g, warm, bias)
            pa = pha[j]
            if abs(pa) > 1e-12:
                s2 = _refit(phi0[j], phid0[j] * h_left, sj, pa)
                if s2 * h_left > START_CONTACT_TIME:
                    ya, tma, hma, wa, ia, pha = E.rk4(P, cfg, y, s2 * h_left, thr_cmd, tq_cmd, taut, u_g, warm, bias)
                    sj = s2
            if sj < 1.0 - 1e-9:
                y1, tm, hm, warm1, iters, phi1 = ya, tma, hma, wa, ia, pha
                h_used = sj * h_left
        t_acc += tm * h_used
        hg_acc += hm * h_used
        contact_tol = 1e-6 if h_used < h_left else 0.0
        y, taut_new, imp, ns, nt, phi_end = E.post_step(
            P, cfg.restitution, cfg.projection, cfg.projection_tol, cfg.slack_velocity_tol, y1,
            taut, contact_tol, v_settle)
        impulse += imp
        n_slack += ns
        n_taut += nt
        taut = taut_new
        warm = warm1 & taut
        h_left -= h_used
        if h_left <= 1e-12:
            break
    t_mean = (t_acc + impulse) / dt
    new_state = unpack_state(y, m, state.t + dt, taut, t_mean)
    info = StepInfo(
        tension=t_mean, taut=taut.copy(), residual=phi_end, slack_events=int(n_slack),
        taut_events=int(n_taut), impulse=impulse, grasp_wrench=hg_acc / dt,
        grasp_W=_grasp_W(P, new_state.p_W, new_state.R_WL), lcp_iterations=int(iters),
    )
    return new_state, info


def advance(
    team: Team, cfg: SimConfig, state: SimState, inputs: UavInputs, n_steps: int,
    ground_wrench: Array | None = None,
) -> tuple[SimState, StepInfo]:
    """n_steps >= 1 steps with constant inputs; info of the last step, events summed.

    Raises ConfigError("dt") when cfg.dt is not below the team's attitude-loop bound
    (params.attitude_dt_max) and checks.SimInputError (naming the field) for malformed
    inputs or a malformed caller-built state (NaN/inf, wrong shapes, unknown modes, R_d of a
    mode-0 UAV, R_WL or R_WB not a proper rotation).

    With the compiled kernel the whole loop (onboard attitude loop, RK4, crossing search,
    post-step) runs in one call of kernel_step._advance on the flat state and the
    SimState/StepInfo are built once per call; the numpy reference runs :func:`_step_with`
    n_steps times (same arithmetic)."""
    if n_steps < 1:
        raise ValueError("n_steps must be >= 1")
    P = sim_params(team)
    # both engines see only validated inputs (sim/checks.py): same answer, or SimInputError
    _checks.check_dt(P, cfg)
    _checks.check_inputs(P, inputs, ground_wrench)
    own = _own_buffer(state)
    if own is None:
        _checks.check_state(P, state)
    u_g = _ground(P, ground_wrench)
    if not _use_kernel(cfg):
        n_slack = n_taut = 0
        for _ in range(n_steps):
            state, info = _step_with(_NumpyEngine, P, team, cfg, state, inputs, u_g)
            n_slack += info.slack_events
            n_taut += info.taut_events
        return state, replace(info, slack_events=n_slack, taut_events=n_taut)
    return _advance_kernel(P, team, cfg, state, inputs, n_steps, u_g, own)


def _advance_kernel(P: SimParams, team: Team, cfg: SimConfig, state: SimState,
                    inputs: UavInputs, n_steps: int, u_g: Array | None,
                    own: Array | None = None) -> tuple[SimState, StepInfo]:
    m = P.m
    taut, warm = _warm_start(state)
    y = pack_state(state, own)
    t = state.t
    n_slack = n_taut = 0
    left = n_steps
    info = None
    while left > 0:
        done, y, taut, t_mean, hg, imp, phi, ns, nt, iters = kernel.Engine.advance(
            P, cfg, y, taut, warm, left, inputs, u_g)
        for _ in range(done):
            t = t + cfg.dt  # same accumulation as state.t + cfg.dt per step
        n_slack += int(ns)
        n_taut += int(nt)
        left -= done
        if done:
            info = (t_mean, taut, phi, imp, hg, iters)
        if left == 0:
            break
        # rotation error near pi in the attitude loop: this step with the reference log
        state, si = _step_with(kernel.Engine, P, team, cfg, unpack_state(y, m, t, taut, t_mean if done else state.tension),
                               inputs, u_g)
        n_slack += si.slack_events
        n_taut += si.taut_events
        left -= 1
        if left == 0:
            return state, replace(si, slack_events=n_slack, taut_events=n_taut)
        taut, warm = _warm_start(state)
        y, t = pack_state(state), state.t
    t_mean, taut, phi, imp, hg, iters = info
    new_state = unpack_state(y, m, t, taut, t_mean)
    return new_state, StepInfo(
        tension=t_mean, taut=taut.copy(), residual=phi, slack_events=n_slack, taut_events=n_taut,
        impulse=imp, grasp_wrench=hg, grasp_W=_grasp_W(P, new_state.p_W, new_state.R_WL),
        lcp_iterations=int(iters))


# ---------------------------------------------------------------------------------------------
# equilibrium, initial state, diagnostics
# ---------------------------------------------------------------------------------------------
def _align_z(f_W: Array, yaw: float = 0.0) -> Array:
    """Rotation (m,3,3) with body z along f_W (m,3) and body x as close to the yaw heading."""
    nf = np.linalg.norm(f_W, axis=1, keepdims=True)
    z = np.where(nf > 1e-9, f_W / np.where(nf > 1e-9, nf, 1.0), np.array([0.0, 0.0, 1.0]))
    xc = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    y = np.cross(z, xc)
    ny = np.linalg.norm(y, axis=1, keepdims=True)
    alt = np.cross(z, np.array([-np.sin(yaw), np.cos(yaw), 0.0]))  # thrust along the heading
    y = np.where(ny > 1e-6, y, alt)
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1)


def static_tensions(team: Team, p_W: Array, R_WL: Array, n_W: Array) -> Array:
    """Static tensions (m,) [N] holding the payload: the solution of paper 1, eq. (24)
    ``J_R^T t = [0, 0, m_L g, c x (m_L g e3)]`` (wrench about O_L, CoM offset c = R ^L c_L)
    closest to t_m = (t_min + t_max)/2, i.e. (26) with lambda chosen to minimise
    |t - t_m| (no bound handling: the default formations keep it inside (25))."""
    b_W = team.payload.attachments_L @ R_WL.T
    W = np.vstack([n_W.T, np.cross(b_W, n_W).T])  # J_R^T (6,m)
    c = R_WL @ team.payload.com_L
    fg = team.payload.mass * team.gravity * E3
    f = np.concatenate([fg, np.cross(c, fg)])
    t_m = team.bounds.t_mid
    return t_m + np.linalg.pinv(W) @ (f - W @ t_m)


def _anchors_and_dirs(team: Team, p_W: Array, R_WL: Array, a_W: Array) -> tuple[Array, Array]:
    b_W = team.payload.attachments_L @ R_WL.T
    l = a_W - p_W - b_W
    return l / np.linalg.norm(l, axis=1, keepdims=True), b_W


def hover_inputs(team: Team, state: SimState) -> UavInputs:
    """Static-equilibrium inputs at the current configuration (mode 0): tensions from
    :func:`static_tensions`, thrust vector ``m_i g e3 + n_i t_i`` (paper 1, eq. (20) at rest),
    attitude setpoint with body z along it (zero yaw), zero rate setpoint."""
    n_W, _ = _anchors_and_dirs(team, state.p_W, state.R_WL, state.a_W)
    t = static_tensions(team, state.p_W, state.R_WL, n_W)
    mu = np.array([u.mass for u in team.uavs])
    f = mu[:, None] * team.gravity * E3 + n_W * t[:, None]
    m = team.m
    return UavInputs(mode=np.zeros(m, dtype=int), thrust=np.linalg.norm(f, axis=1),
                     R_d=_align_z(f), omega_d_B=np.zeros((m, 3)), torque_B=np.zeros((m, 3)))


def initial_state(team: Team) -> SimState:
    """Everything at rest in team.initial (pose, cable directions), cables taut, UAV attitudes
    and motor states at the hover equilibrium of :func:`hover_inputs`."""
    m = team.m
    p, R = np.array(team.initial.p_W), np.array(team.initial.R_WL)
    a = team.initial_anchors_W()
    t = static_tensions(team, p, R, np.array(team.initial.n_W))
    mu = np.array([u.mass for u in team.uavs])
    f = mu[:, None] * team.gravity * E3 + team.initial.n_W * t[:, None]
    return SimState(
        t=0.0, p_W=p, R_WL=R, v_W=np.zeros(3), omega_W=np.zeros(3), a_W=a, R_WB=_align_z(f),
        v_uav_W=np.zeros((m, 3)), omega_B=np.zeros((m, 3)),
        thrust_actual=np.linalg.norm(f, axis=1), torque_actual=np.zeros((m, 3)),
        taut=np.ones(m, dtype=bool), tension=np.maximum(t, 0.0),
    )


def constrain_velocities(team: Team, state: SimState) -> SimState:
    """Copy of ``state`` whose velocities satisfy phi_dot = 0 on every taut cable (bilateral
    minimum-kinetic-energy projection, the e = 0 impulse without the sign condition). Use it
    to build consistent initial conditions."""
    P = sim_params(team)
    y = pack_state(state)
    p, R, v, w, a, RB, va, wB, thr, tq = _dyn.unpack(y, P.m)
    S = np.flatnonzero(np.asarray(state.taut, dtype=bool))
    if S.size:
        n, bW, _, phid = _cables.cable_state(P, p, R, v, w, a, va)
        A, MiJt = _cables.compliance(P, _cables.mass_matrix(P, R), n, bW, S)
        lam = np.linalg.solve(A, phid[S])
        dv = MiJt @ lam
        v += dv[:3]
        w += dv[3:]
        va[S] -= n[S] * (lam / P.mu[S])[:, None]
    return unpack_state(y, P.m, state.t, np.array(state.taut, dtype=bool), state.tension)


def _payload_velocity_terms(team: Team, state: SimState):
    c = state.R_WL @ team.payload.com_L
    Ic = state.R_WL @ team.payload.inertia_com_L @ state.R_WL.T
    v_c = state.v_W + np.cross(state.omega_W, c)
    return c, Ic, v_c


def _ground_twists(team: Team, state: SimState) -> list[tuple[Array, Array, Array]]:
    out = []
    for g in team.ground:
        r = state.R_WL @ g.grasp_L
        vg = np.concatenate([state.v_W + np.cross(state.omega_W, r), state.omega_W])
        out.append((state.p_W + r, vg, np.asarray(g.inertia)))
    return out


def total_energy(team: Team, state: SimState) -> float:
    """Kinetic + gravitational potential energy [J] of payload, UAVs and the imposed
    end-effector inertia (1/2 v_g^T M_g v_g; the imposed dynamics (1) have no gravity)."""
    g = team.gravity
    mL = team.payload.mass
    c, Ic, v_c = _payload_velocity_terms(team, state)
    E = 0.5 * mL * v_c @ v_c + 0.5 * state.omega_W @ Ic @ state.omega_W + mL * g * (state.p_W[2] + c[2])
    mu = np.array([u.mass for u in team.uavs])
    J = np.array([u.inertia_diag for u in team.uavs])
    E += 0.5 * float(np.sum(mu * np.sum(state.v_uav_W ** 2, axis=1)))
    E += 0.5 * float(np.sum(J * state.omega_B ** 2))
    E += g * float(np.sum(mu * state.a_W[:, 2]))
    for _, vg, Mg in _ground_twists(team, state):
        E += 0.5 * vg @ Mg @ vg
    return float(E)


def momentum(team: Team, state: SimState) -> tuple[Array, Array]:
    """(linear momentum (3,) [kg m/s], angular momentum about the world origin (3,) [kg m^2/s]).

    Ground end-effectors contribute (M_g v_g) as a momentum screw at their grasp point."""
    mL = team.payload.mass
    c, Ic, v_c = _payload_velocity_terms(team, state)
    P = mL * v_c
    L = np.cross(state.p_W + c, P) + Ic @ state.omega_W
    mu = np.array([u.mass for u in team.uavs])
    J = np.array([u.inertia_diag for u in team.uavs])
    Pu = mu[:, None] * state.v_uav_W
    P = P + Pu.sum(axis=0)
    L = L + np.cross(state.a_W, Pu).sum(axis=0)
    L = L + np.einsum("mij,mj->i", state.R_WB, J * state.omega_B)
    for pos, vg, Mg in _ground_twists(team, state):
        h = Mg @ vg
        P = P + h[:3]
        L = L + np.cross(pos, h[:3]) + h[3:]
    return P, L


__all__ = ["step", "advance", "initial_state", "constrain_velocities", "hover_inputs", "static_tensions",
           "total_energy", "momentum", "pack_state", "unpack_state"]
