"""``Simulator.step`` compiled with numba: the mode switches, the velocity law and the
motion of every robot in one loop, bit for bit the NumPy code.

Why it is the same bits: the NumPy step is elementwise arithmetic, minima, maxima, clips
and sums over a robot's legs; the loop below does the same operations on the same
operands in the same order. NumPy's ``minimum`` and ``maximum`` return their second
operand on a tie (which decides the sign of a zero), its ``min`` along the legs folds
from the first leg that way, its ``sum`` adds the legs one after the other from +0 and
its ``clip`` with scalar bounds keeps x unless x is below or above them:
``stability_jit.np_min``, ``np_max``, ``np_clip`` and the loops do the same (the values
are never NaN). The ground's height is its profile's step at the number of breakpoints
<= x (``searchsorted`` 'right'), the support polygon's margins are ``stability_jit``'s.
Compiled on first use and cached beside this file (numba's ``cache=True``).

The kernel fills the arrays that ``step_compiled`` allocates (one per dtype, the
state's fields their rows, and the searches' targets) rather than returning ten:
numba boxes each array it returns at about a microsecond, a NumPy ``empty`` is half
that.
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot.courses import Courses
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.stability import _others, _pairs
from gaitsynth.robot.stability_jit import exceeds_row, geometry_row, np_clip, np_max, np_min

SUPPORT, CANDIDATE, DESCEND, RECOVER, OFF = -2, -1, 1, 2, 0
_EPS = 1e-12


@numba.njit(cache=True)
def _count(xs, row, x):  # noqa: ANN001, ANN202
    """The number of breakpoints xs[row] (sorted, +inf padded) <= x."""
    lo, hi = 0, xs.shape[1]
    while lo < hi:
        mid = (lo + hi) // 2
        if xs[row, mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True)
def _kinematic(x, limited, robot_pep, pep):  # noqa: ANN001, ANN202
    """The smallest kinematic margins of the ``limited`` legs (tip x ``x``) to the PEP and
    to the stroke's PEP' (``stability.critical_margin``'s min along the legs: +inf where
    a leg is not limited, folded from the first leg)."""
    km, km_s = np.inf, np.inf
    for i in range(x.size):
        a, c = (x[i] - robot_pep, x[i] - pep) if limited[i] else (np.inf, np.inf)
        km = a if i == 0 else np_min(km, a)
        km_s = c if i == 0 else np_min(km_s, c)
    return km, km_s


@numba.njit(cache=True)
def _speed(vx, moving, n_st, cm, reserve, has_reserve, dt):  # noqa: ANN001, ANN202
    """The body's speed: eq. 3.39's mean over the moving legs, limited by cm."""
    total = 0.0
    for i in range(vx.size):
        total += vx[i] if moving[i] else 0.0
    v = total / max(n_st, 1) if n_st > 0 else 0.0
    if has_reserve:
        cm = cm - reserve
    return np_min(v, np_max(cm, 0.0) / dt) if cm > _EPS else 0.0


# fmt: off
@numba.njit(cache=True)
def step_jit(  # noqa: ANN201, PLR0913, PLR0912, PLR0915, C901
    tip, mode0, contact0, body_x, disabled, blocked0, desired,  # noqa: ANN001
    request, search0, search_x0, active,  # noqa: ANN001 - search requests, phases, targets
    aep, pep, has_stroke, reserve, has_reserve,  # noqa: ANN001 - (B,) each
    off_x, off_y, left, origin_z, off_target,  # noqa: ANN001 - the robot's legs
    xs_l, hs_l, xs_r, hs_r, per_robot,  # noqa: ANN001 - the ground's profiles
    robot_pep, robot_aep, z_top, z_bottom, rho, rho_z, dt, threshold, elevator,  # noqa: ANN001
    quarter, pi, pj, others,  # noqa: ANN001
    floats, rows, modes, flags, targets,  # noqa: ANN001 - the outputs, filled
):
    # fmt: on
    """One step of every robot, as ``Simulator.step`` after its events (its search
    requests too: ``Simulator._search``, the state's phases ``search0`` and targets
    ``search_x0`` and the requests (B, n) each, read only if ``active``: some request or
    search under way), written into the caller's arrays: ``floats`` (2, B, n, 3) the new tip and tip
    velocity, ``rows`` (4, B) body x, speed, Cm (>= 0) and Sm, ``modes`` (2, B, n) int8
    the mode and search phase, ``flags`` (2, B, n) bool contact and blocked, ``targets``
    (B, n) the searches' targets of this step (neither read nor written unless
    ``active``). The search phases' code runs with every phase 0 when no search is
    under way, which changes nothing (the NumPy code skips it)."""
    nb, n = mode0.shape
    tip_out, vel = floats[0], floats[1]
    bx_out, speed, cm_out, sm_out = rows[0], rows[1], rows[2], rows[3]
    mode_out, phase_out = modes[0], modes[1]
    contact, blocked = flags[0], flags[1]
    blocked[:] = False
    npairs = pi.size
    e_x, e_y, e_dx, e_dy = np.empty(npairs), np.empty(npairs), np.empty(npairs), np.empty(npairs)
    e_len, e_s = np.empty(npairs), np.empty(npairs)
    px, py = np.empty(n), np.empty(n)
    sup, support = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    swing, searching = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    lowering, moving = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    mode, vx, z_new = np.empty(n, dtype=np.int8), np.empty(n), np.empty(n)
    ph0 = np.empty(n, dtype=np.int8)
    for b in range(nb):
        row = b if per_robot else 0
        # ----- the search phases (Simulator._search): a lost leg stops searching; a
        # requested foot hanging at the bottom without contact (ahead of the PEP) starts
        ph0[:] = 0
        for i in range(n if active else 0):
            ph, to = (0 if disabled[b, i] else search0[b, i]), search_x0[b, i]
            x, z = tip[b, i, 0], tip[b, i, 2]
            hang = mode0[b, i] == DESCEND and not contact0[b, i] and z <= z_bottom + _EPS
            if request[b, i] and hang and x > robot_pep + _EPS and ph == 0:
                ph, to = 1, np_max(robot_pep, x - quarter)
            ph0[i], targets[b, i] = ph, to
        # ----- the mode switches (Simulator.switch_modes)
        any_cand = False
        for i in range(n):
            m, d = mode0[b, i], desired[b, i]
            new = m
            if m == SUPPORT or m == CANDIDATE:
                new = SUPPORT if d == SUPPORT else CANDIDATE
            if m == RECOVER or m == DESCEND:
                new = RECOVER if d == RECOVER else DESCEND
            if new == RECOVER and tip[b, i, 0] >= aep[b] - _EPS:
                new = DESCEND
            if new == DESCEND and contact0[b, i]:
                new = SUPPORT
            if elevator and new == DESCEND and blocked0[b, i] and not contact0[b, i]:
                new = RECOVER
            if disabled[b, i]:
                new = OFF
            mode[i] = new
            any_cand |= new == CANDIDATE
            px[i], py[i] = off_x[i] + tip[b, i, 0], off_y[i] + tip[b, i, 1]
        if any_cand:
            for i in range(n):
                sup[i] = mode[i] == SUPPORT and contact0[b, i]
            if exceeds_row(px, py, sup, threshold, pi, pj, others):
                for i in range(n):
                    if mode[i] == CANDIDATE:
                        mode[i] = RECOVER
        # ----- the motion (Simulator.step)
        n_st = 0
        for i in range(n):
            ph = ph0[i]
            searching[i] = ph > 0
            if searching[i]:
                mode[i] = DESCEND
            m = mode[i]
            support[i] = (m == SUPPORT or m == CANDIDATE) and contact0[b, i]
            swing[i] = (m == RECOVER or m == DESCEND) and not searching[i]
            n_st += support[i]
            x, z = tip[b, i, 0], tip[b, i, 2]
            vx[i] = np_clip((aep[b] - x) / dt, 0.0, rho) if swing[i] else 0.0
            z_new[i] = np_min(z + rho_z * dt, z_top) if m == RECOVER else z
            lowering[i] = m == DESCEND and not contact0[b, i]
            lowering[i] = lowering[i] and (not searching[i] or ph == 3)
            if ph == 1:
                z_new[i] = np_min(z + rho_z * dt, z_top)
            if lowering[i]:
                z_new[i] = np_max(z - rho_z * dt, z_bottom)
        sm, front, _, _ = geometry_row(
            px, py, support, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s
        )
        km, km_s = _kinematic(tip[b, :, 0], support, robot_pep, pep[b])
        cm_support = np_min(front, km)
        lim_support = np_min(front, km_s) if has_stroke else cm_support
        v1 = _speed(vx, swing, n_st, lim_support, reserve[b], has_reserve, dt)
        any_blocked = False
        for i in range(n):
            x = tip[b, i, 0]
            air = swing[i] or (searching[i] and ph0[i] != 2)
            if air and (vx[i] > 0 or v1 > 0):
                wx = body_x[b] + off_x[i] + x
                ahead = wx + (vx[i] + v1) * dt
                z_check = (z_new[i] if mode[i] == RECOVER else tip[b, i, 2]) + origin_z
                lo, hi = np_min(wx, ahead), np_max(wx, ahead)
                xs, hs = (xs_l, hs_l) if left[i] else (xs_r, hs_r)
                ia, ib = _count(xs, row, lo), _count(xs, row, hi)
                best = hs[row, ia]
                for k in range(ia + 1, ib + 1):
                    best = np_max(best, hs[row, k])
                blocked[b, i] = best > z_check + _EPS
                any_blocked |= blocked[b, i]
        if any_blocked:
            kb, kb_s = _kinematic(tip[b, :, 0], blocked[b], robot_pep, pep[b])
            for i in range(n):
                moving[i] = swing[i] and not blocked[b, i]
            cm = np_min(cm_support, kb)
            lim = np_min(lim_support, kb_s) if has_stroke else cm
            v_b = _speed(vx, moving, n_st, lim, reserve[b], has_reserve, dt)
        else:
            cm, v_b = cm_support, v1
        new_bx = body_x[b] + v_b * dt
        for i in range(n):
            x, z, ph = tip[b, i, 0], tip[b, i, 2], ph0[i]
            if support[i] or blocked[b, i]:
                v_eff = -v_b
            elif swing[i]:
                v_eff = vx[i]
            elif ph == 2:
                v_eff = -np_clip((x - targets[b, i]) / dt, 0.0, rho)
            else:
                v_eff = 0.0
            x_new = np_clip(x + v_eff * dt, robot_pep, robot_aep)
            xs, hs = (xs_l, hs_l) if left[i] else (xs_r, hs_r)
            g_new = hs[row, _count(xs, row, new_bx + off_x[i] + x_new)] - origin_z
            touch = lowering[i] and z_new[i] <= g_new + _EPS and g_new >= z_bottom - _EPS
            zn = g_new if touch else z_new[i]
            c = support[i] or touch or (mode[i] == DESCEND and contact0[b, i])
            off = mode[i] == OFF
            if off:  # a leg out of the gait moves to its pose (z first, then x)
                tx, tz = off_target[i, 0], off_target[i, 2]
                zn = np_min(z + rho_z * dt, tz)
                if zn >= tz - _EPS:
                    x_new = x + np_clip(tx - x, -rho * dt, rho * dt)
                c = False
                v_eff = (x_new - x) / dt
            # search phases: risen -> move back -> lower; touchdown ends it
            if ph == 1 and zn >= z_top - _EPS:
                ph = 2
            if ph == 2 and x_new <= targets[b, i] + _EPS:
                ph = 3
            if touch or off or (ph == 3 and zn <= z_bottom + _EPS):
                ph = 0
            phase_out[b, i] = ph
            tip_out[b, i, 0], tip_out[b, i, 1], tip_out[b, i, 2] = x_new, tip[b, i, 1], zn
            vel[b, i, 0], vel[b, i, 1], vel[b, i, 2] = v_eff, 0.0, (zn - z) / dt
            mode_out[b, i], contact[b, i] = mode[i], c
        bx_out[b], speed[b], cm_out[b], sm_out[b] = new_bx, v_b, np_max(cm, 0.0), sm


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` as a read-only view. numba compiles one specialization per read-only flag
    of an argument: the simulator's tables reach the kernel read-only, from this module
    and from the compiled loops alike (they share ``_tables``)."""
    if not a.flags.writeable:
        return a
    v = a.view()
    v.flags.writeable = False
    return v


def writable(a: np.ndarray) -> np.ndarray:
    """``a``, or a writable copy of it: the per-step inputs (requests, AEP'/PEP' rows)
    reach the kernel writable, as the compiled loops make theirs, so both share one
    specialization."""
    return a if a.flags.writeable else a.copy()


def _tables(sim: Simulator) -> tuple:
    """The simulator's constants as the kernel reads them (its arguments from ``off_x``
    to ``others``), worked out once per simulator: the legs' offsets, sides and
    out-of-gait poses, the ground's profiles (one per robot with courses, else one for
    all), the robot's and the configuration's numbers and the support polygon's pairs."""
    cached = sim.__dict__.get("_jit_tables")
    if cached is not None:
        return cached
    ground = sim._ground
    if isinstance(ground, Courses):
        prof = [ground._tables[side] for side in ("left", "right")]
        per_robot = True
    else:
        prof = [tuple(a[None] for a in ground._profile(side)) for side in ("left", "right")]
        per_robot = False
    c = np.ascontiguousarray
    legs = (c(sim._offset[:, 0]), c(sim._offset[:, 1]), c(sim._left), float(sim._origin_z),
            c(sim._off_targets()))  # fmt: skip
    ground_t = (*(read_only(c(a)) for a in (*prof[0], *prof[1])), per_robot)
    r, cfg, n = sim.robot, sim.config, sim.robot.n_legs
    numbers = (r.pep, r.aep, r.z_top, r.z_bottom, r.swing_speed, r.vertical_speed, cfg.dt,
               cfg.stability_threshold + 1e-9, cfg.elevator_reflex, r.stroke / 4)  # fmt: skip
    out = (*legs, *ground_t, *numbers, *_pairs(n), _others(n))
    sim.__dict__["_jit_tables"] = out
    return out


def _constants(sim: Simulator, b: int, n: int) -> tuple[np.ndarray, ...]:
    """The kernel's inputs that are the same every step for B = b robots of n legs (it
    reads them, never writes them), kept on the simulator: no search requests, phases
    or targets (zeros), a row of zeros (no reserve), and the robot's AEP and PEP per
    robot (no gait stroke)."""
    cache = sim.__dict__.setdefault("_jit_constants", {})
    hit = cache.get((b, n))
    if hit is None:
        r = sim.robot
        hit = (np.zeros((b, n), np.bool_), np.zeros((b, n), np.int8), np.zeros((b, n)),
               np.zeros(b), np.full(b, float(r.aep)), np.full(b, float(r.pep)))  # fmt: skip
        cache[(b, n)] = hit
    return hit


def step_compiled(
    sim: Simulator,
    state: HexapodState,
    desired: np.ndarray,
    request: np.ndarray | None,
    aep: np.ndarray | float,
    pep: np.ndarray | float,
    reserve: np.ndarray | None,
    stroke: bool,
) -> HexapodState:
    """``Simulator.step`` after its events, by ``step_jit`` (the search requests too)."""
    b, n = state.mode.shape
    c = np.ascontiguousarray
    no_request, zeros_i8, zeros_f, row, aep_row, pep_row = _constants(sim, b, n)  # read only
    if request is not None:  # (B, n) bool, as the NumPy code broadcasts it
        request = np.asarray(request, dtype=bool)
        if request.shape != (b, n):
            request = np.broadcast_to(request, (b, n))
    if stroke:  # one AEP' and PEP' per robot, (B, 1)
        aep_row = writable(c(np.broadcast_to(np.reshape(aep, -1), (b,)), dtype=float))
        pep_row = writable(c(np.broadcast_to(np.reshape(pep, -1), (b,)), dtype=float))
    floats, rows = np.empty((2, b, n, 3)), np.empty((4, b))
    modes, flags = np.empty((2, b, n), np.int8), np.empty((2, b, n), np.bool_)
    active = request is not None or state.search is not None
    targets = np.empty((b, n)) if active else zeros_f  # zeros_f: neither read nor written
    step_jit(
        c(state.tip, dtype=float), c(state.mode, dtype=np.int8), c(state.contact),
        c(state.body_x, dtype=float), c(state.disabled), c(state.blocked),
        c(np.asarray(desired), dtype=np.int64),
        no_request if request is None else writable(c(request)),
        zeros_i8 if state.search is None else c(state.search, dtype=np.int8),
        zeros_f if state.search_x is None else c(state.search_x, dtype=float), active,
        aep_row, pep_row, stroke,
        row if reserve is None else c(reserve, dtype=float), reserve is not None,
        *_tables(sim), floats, rows, modes, flags, targets,
    )  # fmt: skip
    ph = modes[1]
    searching = active and (any(ph.ravel().tolist()) if ph.size < 64 else bool(ph.any()))
    # a HexapodState made as its __init__ makes it, every field set, without the frozen
    # dataclass's __setattr__ per field (4 us of a 30 us step at B = 1)
    nxt = object.__new__(HexapodState)
    nxt.__dict__.update(
        tip=floats[0],
        mode=modes[0],
        contact=flags[0],
        body_x=rows[0],
        disabled=state.disabled,
        blocked=flags[1],
        tip_velocity=floats[1],
        speed=rows[1],
        cm=rows[2],
        sm=rows[3],
        step=state.step + 1,
        search=ph if searching else None,
        search_x=targets if searching else None,
        swing_end=None if not stroke else np.asarray(aep)[:, 0],
    )
    return nxt
