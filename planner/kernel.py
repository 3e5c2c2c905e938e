"""The compiled game core: ``BoutGame``'s rules and ``Searcher``'s alpha-beta over packed rows.

Everything numba compiles lives in this one module: numba's on-disk cache (``cache=True``)
checks only the source file of the function it caches, so a compiled callee in another module
could change without its callers being recompiled.

The arithmetic follows planner.game operation by operation (the same sums in the same order),
so values agree with the reference to the last bits but for ``exp``: numpy's SIMD ``exp`` and
the C library's differ by an ulp now and then, which is why equality is checked within 1e-9.
``math.hypot`` is CPython's own algorithm, so it is written out here (C's hypot differs).

A state is one float64 row (layout below, packing in planner.packed); a search keeps one row
per ply in ``stack`` and one set of candidate moves per ply, so nothing is allocated while it
runs. The transposition table is bounded: rows of a fixed-size block (``TB_*`` fields), a
64-bit hash of the row as key, slots reused by later decisions through a generation number.
"""

from __future__ import annotations

import math
import time
import types

import numba
import numpy as np
from numba import njit

INF = math.inf
PI = math.pi
TWO_PI = 2 * math.pi

# Row layout: SCORE, then a Body's fields at BODY + 14 * side, then usage at USAGE + n * side.
SCORE, BODY, BODY_WIDTH = 0, 1, 14
LABEL, START, END, X0, Z0, YAW0, X1, Z1, YAW1, IMPACT, ALERT, DAMAGE, HITS, DEFENSES = range(14)
USAGE = BODY + 2 * BODY_WIDTH
# kind[side, label, field]; K_ALERTABLE: a defense may cut it short to answer a strike
# K_SHARE: of the action's displacement done at its impact (nan: interpolate in time)
(K_DURATION, K_DX, K_DZ, K_DYAW, K_IMPACT, K_REACH, K_DAMAGE, K_REACTION, K_STRIKE, K_DEFENSE,
 K_ALERTABLE, K_SHARE) = range(12)
N_KIND = 12
# move[side, label, j, field]: the j-th successor as BoutGame._choices_table has it
M_BRIDGE, M_DURATION, M_DX, M_DZ, M_DYAW, M_IMPACT, M_REACH, M_DAMAGE = range(8)
# style[side, field]
S_HORIZON, S_RANGE, S_WL, S_WF, S_WC, S_HALF_LIFE = range(6)
# rules[field]
(R_MIN_SEP, R_MIN_SEP_SQ, R_MAX_TURN, R_COS_BACK, R_LAND, R_REACH_SOFT, R_RANGE_SD, R_FACE,
 R_OVERLAP, R_DURATION_COST, R_USAGE_COST, R_PERCEPTION, R_THEIRS, R_CHANCE, R_CHANCE_LO,
 R_CHANCE_HI, R_SETTLE, R_HORIZON_END, R_T0, R_HALF_LIFE, R_RING, R_FIRST,
 R_REPLY_CAP) = range(23)
# R_HORIZON_END, R_T0 (the searched decision's time) and R_HALF_LIFE (the decider's) are set
# per search
# cand[ply, j, field]: one decision's candidates; the last j of each ply is carrying on
# C_STILL: the distance at the end had the mover stood where it is
C_END, C_EX, C_EZ, C_EYAW, C_D, C_COS, C_GAIN, C_RANK, C_IMPACT, C_STILL = range(10)
N_CAND = 10
# meta[ply, field]: the decision's time, the mover's heading after re-facing, where it is,
# and whether the decision is an answer (1.0) to the opponent's strike
T_TIME, T_YAW, T_X, T_Z, T_ANSWER = range(5)
N_META = 5
# ctl[field] (float64): the searched decision (PLY0: decisions taken before it); a nested
# reply's search (opponent_model nested) also keeps its node budget and whether it deepens
CTL_HORIZON_END, CTL_ROOT_SIDE, CTL_DEADLINE, CTL_PLY0, CTL_BUDGET, CTL_DEEPEN = range(6)
MAX_DEPTH = 64  # decisions a search may look ahead (planner.decide's _MAX_DEPTH)
# ctr[field] (int64): what a search did, and its limits
# N_HINTS: try the previous decision's best move first (its table, generation N_GEN - 1)
(N_NODES, N_LEAVES, N_CUTOFFS, N_TABLE_HITS, N_CUTS, N_BUDGET, N_OUT, N_GEN, N_DEEPEST,
 N_USE_TABLE, N_HINTS) = range(11)
N_COUNTERS = 11
EXACT, LOWER, UPPER = 0, 1, 2
WHOLE = 2**62  # table depth of a subtree searched to its end
PROBE = 8  # slots tried per key before the shallowest is replaced
# A table is one (slots, 8) block of 64-byte rows seen three ways (int64, uint64 for the key,
# float64 for the value), so a probe reads one cache line, not one per field: with a field
# per array, the 15-MB tables cost a cache miss for each.
TB_KEY, TB_GEN, TB_DEPTH, TB_FLAG, TB_BEST, TB_SLOT, TB_VALUE = range(7)
TB_WIDTH = 8


# Every function here: cached on disk; division as numpy has it (no Python-style zero checks
# in the hot loops; the reference raises where a zero would reach one); and no runtime
# reference counting (numba's internal _nrt flag, the version pinned by the lock): nothing
# here allocates, and the atomic increments numba adds for each array a function passes
# on were 45% of a search's time (perf: NRT_incref/NRT_decref).
_jit = njit(cache=True, error_model="numpy", _nrt=False)


# -- geometry (planner.game's position, _at, _wrap, _geom and facing_error)

@_jit
def _wrap(angle: float) -> float:
    return (angle + PI) % TWO_PI - PI


@_jit
def _npmax(a: float, b: float) -> float:
    return a if a >= b else b  # numpy.maximum on finite numbers


@_jit
def _npmin(a: float, b: float) -> float:
    return a if a <= b else b


@_jit
def _position(row, b: int, t: float):  # type: ignore[no-untyped-def]
    """(x, z, yaw) of the body at row offset ``b`` at time ``t`` (game.position)."""
    span = row[b + END] - row[b + START]
    return _along(row, b, 1.0 if span <= 0 else min(max((t - row[b + START]) / span, 0.0), 1.0))


@_jit
def _striking(row, b: int, share: float, t: float):  # type: ignore[no-untyped-def]
    """(x, z, yaw) of a striker at its impact (game.striking)."""
    return _position(row, b, t) if share != share else _along(row, b, share)


@_jit
def _along(row, b: int, f: float):  # type: ignore[no-untyped-def]
    """(x, z, yaw) the share ``f`` of the way through the body's action (game._along)."""
    return (row[b + X0] + (row[b + X1] - row[b + X0]) * f,
            row[b + Z0] + (row[b + Z1] - row[b + Z0]) * f,
            row[b + YAW0] + (row[b + YAW1] - row[b + YAW0]) * f)


@_jit
def _at(row, b: int, t: float):  # type: ignore[no-untyped-def]
    """(x, z) as game._at has it (the end point itself for an empty span)."""
    span = row[b + END] - row[b + START]
    if span <= 0:
        return row[b + X1] + 0.0 * t, row[b + Z1] + 0.0 * t
    f = _npmin(_npmax((t - row[b + START]) / span, 0.0), 1.0)
    return (row[b + X0] + (row[b + X1] - row[b + X0]) * f,
            row[b + Z0] + (row[b + Z1] - row[b + Z0]) * f)


@_jit
def _geom(reach: float, ax: float, az: float, ayaw: float, vx: float, vz: float,
          soft: float) -> float:
    rx, rz = vx - ax, vz - az
    dd = np.sqrt(rx * rx + rz * rz)
    inside = _npmin(_npmax(1.0 - (dd - reach) / soft, 0.0), 1.0)
    aim = (rx * np.sin(ayaw) + rz * np.cos(ayaw)) / _npmax(dd, 1e-9)
    return inside * _npmax(aim, 0.0)


@_jit
def _dl_mul(x: float, y: float):  # type: ignore[no-untyped-def]
    """x * y as an exact pair (Dekker's split product, CPython 3.11's dl_mul)."""
    t = x * 134217729.0
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@_jit
def pyhypot(x: float, y: float) -> float:
    """Python's math.hypot of two finite numbers (CPython's vector_norm)."""
    a, b = abs(x), abs(y)
    top = a if a > b else b
    if top == 0.0:
        return top
    _, top_e = math.frexp(top)
    scale = math.ldexp(1.0, -top_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (a, b):
        s = v * scale
        hi, lo = _dl_mul(s, s)
        sm = csum + hi
        frac2 += (csum - sm) + hi
        csum = sm
        frac1 += lo
    h = np.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _dl_mul(-h, h)
    sm = csum + hi
    frac2 += (csum - sm) + hi
    csum = sm
    frac1 += lo
    s = csum - 1.0 + (frac1 + frac2)
    h += s / (2.0 * h)
    return h / scale


# -- temporal expansion (BoutGame._body, _chance, _resolve, _advance, _child)

@_jit
def _start_body(row, b: int, kind, side: int, label: int, t: float, x: float, z: float,
                yaw: float) -> None:
    """BoutGame._body into the row at offset ``b`` (damage, hits, defenses, usage kept)."""
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dz = kind[side, label, K_DX], kind[side, label, K_DZ]
    row[b + LABEL] = label
    row[b + START] = t
    row[b + END] = t + kind[side, label, K_DURATION]
    row[b + X0], row[b + Z0], row[b + YAW0] = x, z, yaw
    row[b + X1] = x + c * dx + s * dz
    row[b + Z1] = z - s * dx + c * dz
    row[b + YAW1] = yaw + kind[side, label, K_DYAW]
    row[b + IMPACT] = t + kind[side, label, K_IMPACT]
    row[b + ALERT] = INF


@_jit
def _chance(row, att: int, vic: int, reach: float, share: float, t: float, answer, latest,  # type: ignore[no-untyped-def]
            soft: float):
    ax, az, ayaw = _striking(row, att, share, t)
    vx, vz, _ = _position(row, vic, t)
    d = pyhypot(vx - ax, vz - az)
    if d <= reach:
        geom = 1.0
    else:
        g = 1.0 - (d - reach) / soft
        geom = g if g > 0.0 else 0.0
    if geom > 0.0:
        c = math.cos(abs(_wrap(math.atan2(vx - ax, vz - az) - ayaw)))
        geom *= c if c > 0.0 else 0.0
    stop = 0.0
    if row[vic + START] <= t < row[vic + END]:
        al, vl = int(row[att + LABEL]), int(row[vic + LABEL])
        s = answer[al, vl]
        if s != 0.0 and row[vic + START] - row[att + START] <= latest[al, vl] + 1e-9:
            stop = s
    return geom * (1.0 - stop), geom


@_jit
def _weight(t: float, rules) -> float:  # type: ignore[no-untyped-def]
    """What an effect at ``t`` counts in this search (BoutGame._weight)."""
    hl = rules[R_HALF_LIFE]
    return 1.0 if hl <= 0.0 else 0.5 ** (max(t - rules[R_T0], 0.0) / hl)


@_jit
def resolve(row, side: int, ti: float, landed_by, g, p: float, geom: float) -> bool:  # type: ignore[no-untyped-def]
    """A strike of ``side`` at ``ti`` against what the victim does then (BoutGame._resolve),
    of chance ``p`` and geometry ``geom`` as ``pending`` found them (computed once: the
    chance is a good part of a node's cost). ``landed_by`` < 0: the planner's model (lands
    when likely enough); else a drawn number in [0, 1) (the world: lands when below the
    chance). Returns whether it landed."""
    kind, reaction, style, rules = g[0], g[7], g[8], g[10]
    att, vic = BODY + BODY_WIDTH * side, BODY + BODY_WIDTH * (1 - side)
    alab, vlab = int(row[att + LABEL]), int(row[vic + LABEL])
    dmg = kind[side, alab, K_DAMAGE]
    gain_att = style[side, S_WF] * p * dmg
    gain_def = style[1 - side, S_WF] * (geom - p) * dmg
    if landed_by < 0:
        landed = p > 0.0 and p >= rules[R_LAND]
    else:
        landed = p > 0.0 and landed_by < p
    row[att + IMPACT] = INF
    if landed:
        row[att + HITS] += 1.0
    if landed and kind[1 - side, vlab, K_REACTION] == 0.0:  # cut: a forced reaction
        vx, vz, vyaw = _position(row, vic, ti)
        _start_body(row, vic, kind, 1 - side, reaction[1 - side, alab], ti, vx, vz, vyaw)
        row[vic + DAMAGE] = row[vic + DAMAGE] + p * dmg
        row[vic + IMPACT] = INF
    else:
        row[vic + DAMAGE] = row[vic + DAMAGE] + p * dmg
        if geom > p:
            row[vic + DEFENSES] += 1.0
    row[SCORE] = row[SCORE] + (1.0 if side == 0 else -1.0) * (gain_att - gain_def) * _weight(
        ti, rules)
    return landed


@_jit
def pending(row, g):  # type: ignore[no-untyped-def]
    """(attacker side, impact time, chance, geometry) of the strike due before the next
    decision (BoutGame._pending); side -1: none."""
    kind, answer, latest, rules = g[0], g[5], g[6], g[10]
    a, b = BODY, BODY + BODY_WIDTH
    t_dec = min(_due(row, a), _due(row, b))
    ti = min(row[a + IMPACT], row[b + IMPACT])
    if ti > t_dec or ti == INF:
        return -1, 0.0, 0.0, 0.0
    side = _first(row[a + IMPACT], row[b + IMPACT], rules)
    att, vic = BODY + BODY_WIDTH * side, BODY + BODY_WIDTH * (1 - side)
    p, geom = _chance(row, att, vic, kind[side, int(row[att + LABEL]), K_REACH],
                      kind[side, int(row[att + LABEL]), K_SHARE], ti, answer, latest,
                      rules[R_REACH_SOFT])
    return side, ti, p, geom


@_jit
def _chancy(p: float, rules) -> bool:  # type: ignore[no-untyped-def]
    """Whether a strike of chance ``p`` is a chance node (landing_model "chance")."""
    return rules[R_CHANCE] != 0.0 and rules[R_CHANCE_LO] < p < rules[R_CHANCE_HI]


@_jit
def advance(row, g) -> None:  # type: ignore[no-untyped-def]
    """Resolve every strike that lands before the next decision, in time order, up to the
    first that is a chance node (BoutGame._advance)."""
    rules = g[10]
    while True:
        side, ti, p, geom = pending(row, g)
        if side < 0:
            if rules[R_SETTLE] != 0.0 and time_of(row) >= rules[R_HORIZON_END] - 1e-9:
                settle(row, g)
            return
        if _chancy(p, rules):
            return
        resolve(row, side, ti, -1.0, g, p, geom)


@_jit
def settle(row, g) -> None:  # type: ignore[no-untyped-def]
    """The expected effect of the strikes in flight at the horizon, added to the score
    (BoutGame._settled)."""
    kind, answer, latest, style, rules = g[0], g[5], g[6], g[8], g[10]
    for side in range(2):
        att, vic = BODY + BODY_WIDTH * side, BODY + BODY_WIDTH * (1 - side)
        ti = row[att + IMPACT]
        if ti < INF:
            alab = int(row[att + LABEL])
            p, geom = _chance(row, att, vic, kind[side, alab, K_REACH],
                              kind[side, alab, K_SHARE], ti, answer, latest,
                              rules[R_REACH_SOFT])
            dmg = kind[side, alab, K_DAMAGE]
            gain_att = style[side, S_WF] * p * dmg
            gain_def = style[1 - side, S_WF] * (geom - p) * dmg
            row[SCORE] = row[SCORE] + (1.0 if side == 0 else -1.0) * (
                gain_att - gain_def) * _weight(ti, rules)


@_jit
def chance_play(stack, ply: int, k: int, g) -> None:  # type: ignore[no-untyped-def]
    """Outcome ``k`` (0: lands, 1: misses) of stack[ply]'s pending strike into stack[ply + 1]
    (BoutGame.chances)."""
    src, dst = stack[ply], stack[ply + 1]
    for i in range(src.shape[0]):
        dst[i] = src[i]
    side, ti, p, geom = pending(dst, g)
    resolve(dst, side, ti, 0.0 if k == 0 else 1.0, g, p, geom)
    advance(dst, g)


@_jit
def _due(row, b: int) -> float:  # type: ignore[no-untyped-def]
    """game.due: the body's next decision (its end, or an answer before it)."""
    return row[b + ALERT] if row[b + ALERT] < row[b + END] else row[b + END]


@_jit
def _first(ta: float, tb: float, rules) -> int:  # type: ignore[no-untyped-def]
    """game.earlier: the side whose time ``ta`` (A's) or ``tb`` comes first; at a tie,
    R_FIRST's."""
    return 0 if ta < tb or (ta == tb and rules[R_FIRST] == 0.0) else 1


@_jit
def side_of(row, rules) -> int:  # type: ignore[no-untyped-def]
    """BoutGame.side: who decides at ``row``."""
    return _first(_due(row, BODY), _due(row, BODY + BODY_WIDTH), rules)


@_jit
def time_of(row) -> float:
    return min(_due(row, BODY), _due(row, BODY + BODY_WIDTH))


# -- a decision's moves (BoutGame._candidates, _screen, order)

@_jit
def candidates(row, side: int, g, cand, meta, ply: int, n_labels: int) -> int:  # type: ignore[no-untyped-def]
    """Every action ``side`` may start when its current one ends, into cand[ply]; returns
    how many."""
    kind, succ, n_succ, move, any_strike, answer, latest, style, rules = (
        g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[8], g[10])
    me, o = BODY + BODY_WIDTH * side, BODY + BODY_WIDTH * (1 - side)
    cur = int(row[me + LABEL])
    mid = row[me + ALERT] < row[me + END]  # an answer decision
    if mid:  # cutting the current action short where it has got to
        t = row[me + ALERT]
        x1, z1, y1 = _position(row, me, t)
    else:
        t, x1, z1, y1 = row[me + END], row[me + X1], row[me + Z1], row[me + YAW1]
    ox, oz, _ = _position(row, o, t)
    turn = _wrap(math.atan2(ox - x1, oz - z1) - y1)
    mt = rules[R_MAX_TURN]
    yaw = y1 + max(-mt, min(mt, turn))
    c, s = math.cos(yaw), math.sin(yaw)
    meta[ply, T_TIME], meta[ply, T_YAW], meta[ply, T_X], meta[ply, T_Z] = t, yaw, x1, z1
    meta[ply, T_ANSWER] = 1.0 if mid else 0.0
    range_m, wl, wf, wc = style[side, S_RANGE], style[side, S_WL], style[side, S_WF], style[
        side, S_WC]
    sd, face, overlap, sep = rules[R_RANGE_SD], rules[R_FACE], rules[R_OVERLAP], rules[R_MIN_SEP]
    dcost, ucost, soft = rules[R_DURATION_COST], rules[R_USAGE_COST], rules[R_REACH_SOFT]
    ring = rules[R_RING]
    strikes = any_strike[side, cur]
    olab = int(row[o + LABEL])
    o_start, o_end = row[o + START], row[o + END]
    n = n_succ[side, cur]
    for j in range(n):
        lb = succ[side, cur, j]
        bridge, duration = move[side, cur, j, M_BRIDGE], move[side, cur, j, M_DURATION]
        dx, dz, dyaw = move[side, cur, j, M_DX], move[side, cur, j, M_DZ], move[side, cur, j, M_DYAW]
        begin = t + bridge
        end = begin + duration
        total = end - t
        ex = x1 + c * dx + s * dz
        ez = z1 - s * dx + c * dz
        eyaw = yaw + dyaw
        oex, oez = _at(row, o, end)
        rx, rz = oex - ex, oez - ez
        d = np.sqrt(rx * rx + rz * rz)
        cos_err = (rx * np.sin(eyaw) + rz * np.cos(eyaw)) / _npmax(d, 1e-9)
        q = (d - range_m) / sd
        loc = np.exp(-(q * q)) + face * cos_err
        loc -= overlap * _npmax(sep - d, 0.0) / sep
        if ring > 0.0:  # the ropes (BoutGame._candidates)
            loc -= overlap * _npmax(np.sqrt(ex * ex + ez * ez) - ring, 0.0) / sep
        usage = row[USAGE + n_labels * side + lb]
        control = -(dcost * total + ucost * usage)
        gain = wc * control + wl * loc * total
        impact = begin + move[side, cur, j, M_IMPACT]
        damage = move[side, cur, j, M_DAMAGE]
        prospect = 0.0
        if strikes and damage != 0.0:  # a non-strike's prospect is 0 * a finite chance
            share = kind[side, lb, K_SHARE]
            f = (impact - t) / total if share != share else share
            vx, vz = _at(row, o, impact)
            geom = _geom(move[side, cur, j, M_REACH], x1 + (ex - x1) * f, z1 + (ez - z1) * f,
                         yaw + dyaw * f, vx, vz, soft)
            stop = answer[lb, olab] if (o_start <= impact and impact < o_end
                                        and o_start - t <= latest[lb, olab]) else 0.0
            prospect = wf * geom * (1.0 - stop) * damage
        cand[ply, j, C_END], cand[ply, j, C_EX], cand[ply, j, C_EZ] = end, ex, ez
        cand[ply, j, C_EYAW], cand[ply, j, C_D], cand[ply, j, C_COS] = eyaw, d, cos_err
        cand[ply, j, C_GAIN] = gain
        cand[ply, j, C_RANK] = wl * loc + wc * control + prospect
        cand[ply, j, C_IMPACT] = impact
        sx, sz = oex - x1, oez - z1
        cand[ply, j, C_STILL] = np.sqrt(sx * sx + sz * sz)
    return n


@_jit
def _sort_ints(a, n: int) -> None:  # type: ignore[no-untyped-def]
    """a[:n] in ascending order (an insertion sort: numpy's needs the allocator)."""
    for i in range(1, n):
        v = a[i]
        j = i - 1
        while j >= 0 and a[j] > v:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = v


@_jit
def screen(row, side: int, g, cand, meta, ply: int, n: int, width: int, keep, out) -> int:  # type: ignore[no-untyped-def]
    """The candidates that survive pruning and the beam, in label order, into ``out``;
    returns how many (BoutGame._screen)."""
    kind, succ, answer, latest, rules = g[0], g[1], g[5], g[6], g[10]
    me, o = BODY + BODY_WIDTH * side, BODY + BODY_WIDTH * (1 - side)
    cur = int(row[me + LABEL])
    t = meta[ply, T_TIME]
    x1, z1 = meta[ply, T_X], meta[ply, T_Z]
    reply = meta[ply, T_ANSWER] != 0.0  # an answer decision
    sep, sep_sq = rules[R_MIN_SEP], rules[R_MIN_SEP_SQ]
    any_keep = False
    cos_back = rules[R_COS_BACK]
    for j in range(n):
        mid = (t + cand[ply, j, C_END]) / 2
        omx, omz = _at(row, o, mid)
        mx, mz = omx - (x1 + cand[ply, j, C_EX]) / 2, omz - (z1 + cand[ply, j, C_EZ]) / 2
        # interpenetration the move itself brings about (BoutGame._screen)
        smx, smz = omx - x1, omz - z1
        mid_sq = mx * mx + mz * mz
        d = cand[ply, j, C_D]
        k = (cand[ply, j, C_COS] >= cos_back) and (d >= sep or d >= cand[ply, j, C_STILL]) \
            and (mid_sq >= sep_sq or mid_sq >= smx * smx + smz * smz)
        if reply:  # an answer: a defense, or carrying on (added below)
            k = k and kind[side, succ[side, cur, j], K_DEFENSE] != 0.0
        keep[j] = k
        any_keep |= k
    o_impact = row[o + IMPACT]
    if reply:
        any_keep = True  # carrying on is always a move
    elif t < o_impact < INF:  # ignoring an incoming strike: drop moves under which it lands
        olab = int(row[o + LABEL])
        ax, az, ayaw = _striking(row, o, kind[1 - side, olab, K_SHARE], o_impact)
        reach, soft, land = kind[1 - side, olab, K_REACH], rules[R_REACH_SOFT], rules[R_LAND]
        o_start = row[o + START]
        avoid = False
        for j in range(n):
            lb = succ[side, cur, j]
            end = cand[ply, j, C_END]
            f = _npmin((o_impact - t) / (end - t), 1.0)
            geom = _geom(reach, ax, az, ayaw, x1 + (cand[ply, j, C_EX] - x1) * f,
                         z1 + (cand[ply, j, C_EZ] - z1) * f, soft)
            stop = answer[olab, lb] if (o_impact < end
                                        and t - o_start <= latest[olab, lb]) else 0.0
            lands = geom * (1.0 - stop) >= land
            keep[n + j] = lands
            avoid |= keep[j] and not lands
        if avoid:
            any_keep = False
            for j in range(n):
                keep[j] = keep[j] and not keep[n + j]
                any_keep |= keep[j]
    count = 0
    for j in range(n):
        if keep[j] or not any_keep:  # a fighter always has a move
            out[count] = j
            count += 1
    if count > width:  # the beam: best immediate effect first, ties to the earlier label
        for a in range(1, count):  # insertion sort by rank, stable
            v = out[a]
            r = cand[ply, v, C_RANK]
            b = a - 1
            while b >= 0 and cand[ply, out[b], C_RANK] < r:
                out[b + 1] = out[b]
                b -= 1
            out[b + 1] = v
        count = width
        _sort_ints(out, count)
    if reply:  # carrying on, listed last
        carry = cand.shape[1] - 1
        cand[ply, carry, C_GAIN], cand[ply, carry, C_RANK] = 0.0, 0.0
        out[count] = carry
        count += 1
    return count


@_jit
def play(stack, ply: int, side: int, j: int, g, cand, meta, n_labels: int) -> None:
    """The child of stack[ply] by candidate ``j`` into stack[ply + 1] (BoutGame._child)."""
    kind, succ, rules = g[0], g[1], g[10]
    src, dst = stack[ply], stack[ply + 1]
    for i in range(src.shape[0]):
        dst[i] = src[i]
    me, o = BODY + BODY_WIDTH * side, BODY + BODY_WIDTH * (1 - side)
    if j == cand.shape[1] - 1:  # carrying on (BoutGame._carry_on)
        dst[me + ALERT] = INF
    else:
        t = meta[ply, T_TIME]
        lb = succ[side, int(src[me + LABEL]), j]
        dst[USAGE + n_labels * side + lb] += 1.0
        dst[me + LABEL] = lb
        dst[me + START] = t
        dst[me + END] = cand[ply, j, C_END]
        dst[me + X0], dst[me + Z0], dst[me + YAW0] = meta[ply, T_X], meta[ply, T_Z], meta[
            ply, T_YAW]
        dst[me + X1], dst[me + Z1] = cand[ply, j, C_EX], cand[ply, j, C_EZ]
        dst[me + YAW1] = cand[ply, j, C_EYAW]
        impact = cand[ply, j, C_IMPACT] if kind[side, lb, K_IMPACT] < INF else INF
        dst[me + IMPACT] = impact
        dst[me + ALERT] = INF
        dst[SCORE] = src[SCORE] + (1.0 if side == 0 else -1.0) * cand[ply, j, C_GAIN] * _weight(
            t, rules)
        if impact < INF and kind[1 - side, int(dst[o + LABEL]), K_ALERTABLE] != 0.0:
            seen = t + rules[R_PERCEPTION]  # the opponent may answer the strike
            if seen < dst[o + END] - 1e-9 and seen < impact:
                dst[o + ALERT] = seen
    if min(dst[BODY + IMPACT], dst[BODY + BODY_WIDTH + IMPACT]) < INF:  # a strike pending
        advance(dst, g)


@_jit
def expand(w, g, ctl, ply: int) -> int:  # type: ignore[no-untyped-def]
    """The moves of stack[ply] (candidate indices in label order) into moves[ply]."""
    stack, cand, meta, moves, keep = w[0], w[1], w[2], w[3], w[5]
    beam, rules = g[9], g[10]
    row = stack[ply]
    side = side_of(row, rules)
    n_labels = (stack.shape[1] - USAGE) // 2
    n = candidates(row, side, g, cand, meta, ply, n_labels)
    root = int(ctl[CTL_ROOT_SIDE])
    who = side if rules[R_THEIRS] != 0.0 else root  # whose widths (opponent_model)
    taken = 0.0  # decisions taken since the searched one (BoutGame.beam_width)
    for i in range(USAGE, row.shape[0]):
        taken += row[i]
    dec = int(taken - ctl[CTL_PLY0])
    width = beam[who, min(max(dec, 0), beam.shape[1] - 1)]
    return screen(row, side, g, cand, meta, ply, n, width, keep, moves[ply])


@_jit
def order_moves(w, ply: int, count: int, first: int) -> None:
    """order[ply]: positions in moves[ply], best immediate effect first (stable), the
    table's best move (``first`` >= 0) ahead of all (Searcher._ordered with BoutGame.order)."""
    cand, moves, order = w[1], w[3], w[4]
    o = order[ply]
    for a in range(count):
        r = cand[ply, moves[ply, a], C_RANK]
        b = a - 1
        while b >= 0 and cand[ply, moves[ply, o[b]], C_RANK] < r:
            o[b + 1] = o[b]
            b -= 1
        o[b + 1] = a
    if 0 <= first < count:
        at = 0
        while o[at] != first:
            at += 1
        while at > 0:
            o[at] = o[at - 1]
            at -= 1
        o[0] = first


# -- the transposition table

@_jit
def state_key(row, scratch) -> np.uint64:  # type: ignore[no-untyped-def]
    """A 64-bit hash of the whole row (-0.0 counted as 0.0, as tuples compare them)."""
    for i in range(row.shape[0]):
        scratch[i] = row[i] + 0.0
    bits = scratch.view(np.uint64)
    h = np.uint64(0x243F6A8885A308D3)
    for i in range(bits.shape[0]):
        h ^= bits[i]
        h *= np.uint64(0x9E3779B97F4A7C15)
        h ^= h >> np.uint64(31)
    h ^= h >> np.uint64(33)
    h *= np.uint64(0xFF51AFD7ED558CCD)
    h ^= h >> np.uint64(33)
    return h


@_jit
def _slot(t, key, gen: int) -> int:  # type: ignore[no-untyped-def]
    """The slot holding ``key`` in this generation, or -1."""
    ints, keys = t[0], t[1]
    mask = ints.shape[0] - 1
    i = np.int64(key & np.uint64(mask))
    for _ in range(PROBE):
        if ints[i, TB_GEN] == gen and keys[i, TB_KEY] == key:
            return i
        i = (i + 1) & mask
    return -1


@_jit
def _store(t, key, gen: int, depth: int, value: float, flag: int, best: int,  # type: ignore[no-untyped-def]
           slot: int) -> None:
    """``best``: the best move's position in this decision's list; ``slot``: its candidate
    slot (the same action at this state in any decision: what the next decision is hinted)."""
    ints, keys, values = t
    mask = ints.shape[0] - 1
    i = np.int64(key & np.uint64(mask))
    pick, pick_depth = -1, WHOLE + 1
    for _ in range(PROBE):
        if ints[i, TB_GEN] != gen or keys[i, TB_KEY] == key:
            pick = i
            break
        if ints[i, TB_DEPTH] < pick_depth:  # full window: the shallowest entry makes room
            pick, pick_depth = i, ints[i, TB_DEPTH]
        i = (i + 1) & mask
    keys[pick, TB_KEY], ints[pick, TB_GEN], ints[pick, TB_DEPTH] = key, gen, depth
    values[pick, TB_VALUE], ints[pick, TB_FLAG] = value, flag
    ints[pick, TB_BEST], ints[pick, TB_SLOT] = best, slot


@_jit
def _hinted(w, tp, ctr, ply: int, key, count: int) -> int:  # type: ignore[no-untyped-def]
    """The position in moves[ply] of the move the previous decision found best at this state
    (its table ``tp``, Searcher's ``hints``), or -1."""
    if ctr[N_HINTS] == 0:
        return -1
    at = _slot(tp, key, ctr[N_GEN] - 1)
    if at < 0 or tp[0][at, TB_SLOT] < 0:
        return -1
    j = tp[0][at, TB_SLOT]
    for a in range(count):
        if w[3][ply, a] == j:
            return a
    return -1


@_jit
def _slot_of(w, ply: int, best: int) -> int:  # type: ignore[no-untyped-def]
    return w[3][ply, best] if best >= 0 else -1


# -- the searches (planner.search's minimax and Searcher, node for node)

@_jit
def _clock() -> float:
    with numba.objmode(now="float64"):
        now = time.perf_counter()
    return now


@_jit
def _tick(ctr, ctl) -> bool:  # type: ignore[no-untyped-def]
    """Count a node; True when the budget is spent (the search then unwinds)."""
    ctr[N_NODES] += 1
    if ctr[N_NODES] >= ctr[N_BUDGET]:
        ctr[N_OUT] = 1
    elif ctl[CTL_DEADLINE] < INF and ctr[N_NODES] % 64 == 0 and _clock() >= ctl[
            CTL_DEADLINE]:
        ctr[N_OUT] = 1
    return ctr[N_OUT] != 0


@_jit
def _terminal(row, ctl) -> bool:  # type: ignore[no-untyped-def]
    return time_of(row) >= ctl[CTL_HORIZON_END] - 1e-9


# Frames of the searches, one per ply: written as loops over these rather than as recursive
# functions, because numba's cache reloads recursive functions into a crash.
F_ALPHA, F_BETA, F_A0, F_B0, F_BEST, F_P = range(6)  # ff[ply, field] (float64)
CHANCE = 2  # fi[ply, I_SIDE] of a chance node (F_BEST: the expected value so far)
I_DEPTH, I_K, I_COUNT, I_BEST_AT, I_CUTS0, I_SIDE = range(6)  # fi[ply, field] (int64)


@_jit
def _chance_frame(g, fr, row, ply: int, depth: int) -> bool:  # type: ignore[no-untyped-def]
    """Set up a chance node's frame if stack[ply] is one (its two outcomes, same depth)."""
    if g[10][R_CHANCE] == 0.0:
        return False
    side, _, p, _ = pending(row, g)
    if side < 0 or not _chancy(p, g[10]):
        return False
    ff, fi = fr[0], fr[1]
    fi[ply, I_DEPTH], fi[ply, I_K], fi[ply, I_COUNT], fi[ply, I_SIDE] = depth, 0, 2, CHANCE
    ff[ply, F_BEST], ff[ply, F_P] = 0.0, p
    return True


@_jit
def _mm_enter(w, g, ctl, ctr, fr, ply: int, depth: int):  # type: ignore[no-untyped-def]
    """The start of minimax's node: (True, value) at a leaf, else (False, 0) with a frame."""
    ff, fi = fr[0], fr[1]
    ctr[N_NODES] += 1
    row = w[0][ply]
    if _chance_frame(g, fr, row, ply, depth):
        return False, 0.0
    if depth == 0 or _terminal(row, ctl):
        ctr[N_LEAVES] += 1
        if ply > ctr[N_DEEPEST]:
            ctr[N_DEEPEST] = ply
        return True, row[SCORE]
    side = side_of(row, g[10])
    fi[ply, I_DEPTH], fi[ply, I_K], fi[ply, I_COUNT] = depth, 0, expand(w, g, ctl, ply)
    fi[ply, I_BEST_AT], fi[ply, I_SIDE] = -1, side
    ff[ply, F_BEST] = -INF if side == 0 else INF
    return False, 0.0


@_jit
def minimax(w, g, ctl, ctr, fr, depth: int) -> float:  # type: ignore[no-untyped-def]
    """Plain minimax from stack[0] to ``depth`` decisions (planner.search.minimax); the
    first best move's position in moves[0] goes to w[6][0]."""
    stack, moves = w[0], w[3]
    ff, fi = fr[0], fr[1]
    n_labels = (stack.shape[1] - USAGE) // 2
    w[6][0] = -1
    leaf, value = _mm_enter(w, g, ctl, ctr, fr, 0, depth)
    if leaf:
        return value
    ply = 0
    while True:
        k, count, side = fi[ply, I_K], fi[ply, I_COUNT], fi[ply, I_SIDE]
        if k < count:
            if side == CHANCE:
                chance_play(stack, ply, k, g)
                leaf, value = _mm_enter(w, g, ctl, ctr, fr, ply + 1, fi[ply, I_DEPTH])
            else:
                play(stack, ply, side, moves[ply, k], g, w[1], w[2], n_labels)
                leaf, value = _mm_enter(w, g, ctl, ctr, fr, ply + 1, fi[ply, I_DEPTH] - 1)
            if not leaf:
                ply += 1
                continue
        else:
            value = ff[ply, F_BEST]
            if ply == 0:
                w[6][0] = fi[0, I_BEST_AT]
                return value
            ply -= 1
            k, side = fi[ply, I_K], fi[ply, I_SIDE]
        if side == CHANCE:
            ff[ply, F_BEST] += (ff[ply, F_P] if k == 0 else 1.0 - ff[ply, F_P]) * value
        elif (side == 0 and value > ff[ply, F_BEST]) or (side == 1 and value < ff[ply, F_BEST]):
            ff[ply, F_BEST], fi[ply, I_BEST_AT] = value, k
        fi[ply, I_K] = k + 1


@_jit
def _enter(w, g, t, tp, ctl, ctr, fr, ply: int, depth: int, alpha: float, beta: float):  # type: ignore[no-untyped-def]
    """The start of Searcher._ab (ply > 0) or _root (ply 0) on stack[ply]: (True, 0) when a
    frame was set up to search its moves, (False, value) when the node is a leaf, a table
    hit, or the budget is spent (ctr[N_OUT] then says so)."""
    stack, ff, fi, keys = w[0], fr[0], fr[1], fr[2]
    if _tick(ctr, ctl):
        return False, 0.0
    row = stack[ply]
    if _chance_frame(g, fr, row, ply, depth):
        return True, 0.0
    term = _terminal(row, ctl)
    if term or depth == 0:
        ctr[N_LEAVES] += 1
        if not term:
            ctr[N_CUTS] += 1
        return False, row[SCORE]
    use_table = ctr[N_USE_TABLE] != 0
    first = -1
    if use_table:
        key = state_key(row, w[7])
        keys[ply] = key
        at = _slot(t, key, ctr[N_GEN])
        if at >= 0:
            d_entry, v, flag = t[0][at, TB_DEPTH], t[2][at, TB_VALUE], t[0][at, TB_FLAG]
            if ply > 0 and d_entry >= depth and (flag == EXACT or (flag == LOWER and v >= beta)
                                                 or (flag == UPPER and v <= alpha)):
                ctr[N_TABLE_HITS] += 1
                if d_entry < WHOLE:
                    ctr[N_CUTS] += 1
                return False, v
            first = t[0][at, TB_BEST]
    side = side_of(row, g[10])
    count = expand(w, g, ctl, ply)
    if use_table and not 0 <= first < count:
        first = _hinted(w, tp, ctr, ply, keys[ply], count)
    order_moves(w, ply, count, first)
    fi[ply, I_DEPTH], fi[ply, I_K], fi[ply, I_COUNT] = depth, 0, count
    fi[ply, I_BEST_AT], fi[ply, I_CUTS0], fi[ply, I_SIDE] = -1, ctr[N_CUTS], side
    ff[ply, F_ALPHA], ff[ply, F_BETA], ff[ply, F_A0], ff[ply, F_B0] = alpha, beta, alpha, beta
    ff[ply, F_BEST] = -INF if side == 0 else INF
    return True, 0.0


@_jit
def root(w, g, t, tp, ctl, ctr, fr, depth: int) -> float:  # type: ignore[no-untyped-def]
    """Searcher._root and _ab from stack[0] to ``depth``: ties at the root go to the move
    listed first, whatever the order; the best move's position in moves[0] goes to w[6][0]
    (-1: none). Stops at once when the budget is spent (ctr[N_OUT])."""
    stack, moves, order = w[0], w[3], w[4]
    ff, fi, keys = fr[0], fr[1], fr[2]
    n_labels = (stack.shape[1] - USAGE) // 2
    use_table = ctr[N_USE_TABLE] != 0
    w[6][0] = -1
    pushed, value = _enter(w, g, t, tp, ctl, ctr, fr, 0, depth, -INF, INF)
    if not pushed:
        return value
    ply = 0
    while True:
        k, count, side = fi[ply, I_K], fi[ply, I_COUNT], fi[ply, I_SIDE]
        if k < count and side == CHANCE:  # an outcome, searched with the full window
            chance_play(stack, ply, k, g)
            pushed, value = _enter(w, g, t, tp, ctl, ctr, fr, ply + 1, fi[ply, I_DEPTH], -INF, INF)
            if ctr[N_OUT] != 0:
                return 0.0
            if pushed:
                ply += 1
                continue
        elif k < count:  # search the next move
            a = order[ply, k]
            play(stack, ply, side, moves[ply, a], g, w[1], w[2], n_labels)
            alpha, beta = ff[ply, F_ALPHA], ff[ply, F_BETA]
            best, best_at = ff[ply, F_BEST], fi[ply, I_BEST_AT]
            if ply == 0 and best_at >= 0:
                # A move listed earlier than the current best wins a tie: widen by one ulp.
                if side == 0:
                    alpha = np.nextafter(best, -INF) if a < best_at else best
                else:
                    beta = np.nextafter(best, INF) if a < best_at else best
            pushed, value = _enter(w, g, t, tp, ctl, ctr, fr, ply + 1, fi[ply, I_DEPTH] - 1,
                                   alpha, beta)
            if ctr[N_OUT] != 0:
                return 0.0
            if pushed:
                ply += 1
                continue
        else:  # every move searched (or cut): store, and hand the value up
            best, best_at = ff[ply, F_BEST], fi[ply, I_BEST_AT]
            if ply == 0:
                if use_table:
                    _store(t, keys[0], ctr[N_GEN], fi[0, I_DEPTH], best, EXACT, best_at,
                           _slot_of(w, 0, best_at))
                w[6][0] = best_at
                return best
            if use_table and side != CHANCE:
                flag = EXACT
                if best <= ff[ply, F_A0]:
                    flag = UPPER
                elif best >= ff[ply, F_B0]:
                    flag = LOWER
                whole = ctr[N_CUTS] == fi[ply, I_CUTS0]
                _store(t, keys[ply], ctr[N_GEN], WHOLE if whole else fi[ply, I_DEPTH], best,
                       flag, best_at, _slot_of(w, ply, best_at))
            value = best
            ply -= 1
            k, count, side = fi[ply, I_K], fi[ply, I_COUNT], fi[ply, I_SIDE]
        if side == CHANCE:  # outcome k is worth ``value``
            ff[ply, F_BEST] += (ff[ply, F_P] if k == 0 else 1.0 - ff[ply, F_P]) * value
            fi[ply, I_K] = k + 1
            continue
        # the move at order[ply, k] is worth ``value``
        a = order[ply, k]
        best, best_at = ff[ply, F_BEST], fi[ply, I_BEST_AT]
        if ply == 0:
            if side == 0:
                better = value > best or (value == best and a < best_at)
            else:
                better = value < best or (value == best and a < best_at)
            if best_at < 0 or better:
                ff[0, F_BEST], fi[0, I_BEST_AT] = value, a
        elif (side == 0 and value > best) or (side == 1 and value < best):
            ff[ply, F_BEST], fi[ply, I_BEST_AT] = value, a
        if side == 0:
            ff[ply, F_ALPHA] = max(ff[ply, F_ALPHA], ff[ply, F_BEST])
        else:
            ff[ply, F_BETA] = min(ff[ply, F_BETA], ff[ply, F_BEST])
        fi[ply, I_K] = k + 1
        if ply > 0 and ff[ply, F_ALPHA] >= ff[ply, F_BETA]:
            if k + 1 < count:
                ctr[N_CUTOFFS] += 1
            fi[ply, I_K] = count


@_jit
def deepen(w, g, t, tp, ctl, ctr, fr, out, max_depth: int, deepening: bool) -> int:  # type: ignore[no-untyped-def]
    """Searcher.iterate and best: depths 1, 2, ... (or ``max_depth`` at once) until the
    budget runs out or a search reaches the horizon on every line. ``out`` gets, for the
    deepest completed search: value, move position, nodes, cutoffs, table hits, depth,
    complete. Returns the number of completed searches."""
    done = 0
    for depth in range(1 if deepening else max_depth, max_depth + 1):
        ctr[N_CUTS] = 0
        value = root(w, g, t, tp, ctl, ctr, fr, depth)
        if ctr[N_OUT] != 0:
            break
        done += 1
        complete = ctr[N_CUTS] == 0
        out[0], out[1], out[2] = value, w[6][0], ctr[N_NODES]
        out[3], out[4], out[5], out[6] = ctr[N_CUTOFFS], ctr[N_TABLE_HITS], depth, complete
        if complete or w[6][0] < 0:
            break
    return done


@_jit
def first_move(w, g, ctl) -> int:  # type: ignore[no-untyped-def]
    """The moves of stack[0]; returns how many (the fallback when no search completed)."""
    return expand(w, g, ctl, 0)


# -- opponent_model nested: the opponent's decisions cut to what its own search chooses

@_jit
def reply(w, g, ctl, ply: int) -> int:  # type: ignore[no-untyped-def]
    """The candidate (index into cand[ply]) that the fighter deciding at stack[ply] would
    choose with its own search: its horizon and beam, the rules' node budget, no hints; as
    CompiledPlanner.run (its retry with deepening, then the first legal move). Under
    R_REPLY_CAP (planner.reply_horizon decider) its horizon ends no later than the decider's.
    The reply's search has its own buffers, w[8]; it sets the rules row's horizon and
    decision time for itself and puts the decider's back. It starts from the row settled as
    decide.settled (score and tallies 0), so it is a function of that row (and of its
    horizon's end where the cap cuts it), remembered for the bout in the memo
    (decide._Replies)."""
    iw, table, ictl, ictr, ifr, iout, memo = w[8]
    rules, style = g[10], g[8]
    row, inner = w[0][ply], iw[0]
    for i in range(row.shape[0]):
        inner[0, i] = row[i]
    inner[0, SCORE] = 0.0
    for b in (BODY, BODY + BODY_WIDTH):
        inner[0, b + DAMAGE], inner[0, b + HITS], inner[0, b + DEFENSES] = 0.0, 0.0, 0.0
    key = state_key(inner[0], iw[7])
    side, t = side_of(row, rules), time_of(row)
    end = t + style[side, S_HORIZON]
    if rules[R_REPLY_CAP] != 0.0 and end > ctl[CTL_HORIZON_END]:
        end = ctl[CTL_HORIZON_END]
        key = _keyed_by(key, end, iw[7])  # a cut reply differs with where the cut falls
    known = _recall(memo, key)
    memo[2][0] += 1
    if known >= 0:
        memo[2][1] += 1
        return known
    taken = 0.0
    for i in range(USAGE, row.shape[0]):
        taken += row[i]
    ictl[CTL_HORIZON_END] = end
    ictl[CTL_ROOT_SIDE], ictl[CTL_DEADLINE], ictl[CTL_PLY0] = side, ctl[CTL_DEADLINE], taken
    end0, t0, hl0 = rules[R_HORIZON_END], rules[R_T0], rules[R_HALF_LIFE]
    rules[R_HORIZON_END], rules[R_T0] = ictl[CTL_HORIZON_END], t
    rules[R_HALF_LIFE] = style[side, S_HALF_LIFE]
    deepening = ictl[CTL_DEEPEN] != 0.0
    done = 0
    while True:
        gen = ictr[N_GEN] + 1
        ictr[:] = 0
        ictr[N_GEN], ictr[N_USE_TABLE], ictr[N_BUDGET] = gen, 1, int(ictl[CTL_BUDGET])
        done = deepen(iw, g, table, table, ictl, ictr, ifr, iout, MAX_DEPTH, deepening)
        if done or deepening:
            break
        deepening = True  # as CompiledPlanner.run: the deepest search that fits
    rules[R_HORIZON_END], rules[R_T0], rules[R_HALF_LIFE] = end0, t0, hl0
    at = int(iout[1]) if done else -1
    if at < 0:  # no search completed: the first legal move
        first_move(iw, g, ictl)
        at = 0
    _remember(memo, key, iw[3][0, at])
    return iw[3][0, at]


@_jit
def _keyed_by(key, end: float, scratch):  # type: ignore[no-untyped-def]
    """``key`` mixed with the bits of ``end`` (as the memo's (state, end) tuples tell two
    ends apart)."""
    scratch[0] = end + 0.0
    h = (key ^ scratch.view(np.uint64)[0]) * np.uint64(0x9E3779B97F4A7C15)
    h ^= h >> np.uint64(29)
    return h


@_jit
def _recall(memo, key) -> int:  # type: ignore[no-untyped-def]
    """The reply remembered for ``key`` (a candidate slot), or -1."""
    keys, slots = memo[0], memo[1]
    mask = keys.shape[0] - 1
    i = np.int64(key & np.uint64(mask))
    for _ in range(PROBE):
        if slots[i] < 0:
            return -1
        if keys[i] == key:
            return slots[i]
        i = (i + 1) & mask
    return -1


@_jit
def _remember(memo, key, slot: int) -> None:  # type: ignore[no-untyped-def]
    """Keep ``slot`` for ``key``; a full window gives up its first entry (a forgotten reply
    is searched again, to the same answer)."""
    keys, slots = memo[0], memo[1]
    mask = keys.shape[0] - 1
    home = i = np.int64(key & np.uint64(mask))
    for _ in range(PROBE):
        if slots[i] < 0 or keys[i] == key:
            keys[i], slots[i] = key, slot
            return
        i = (i + 1) & mask
    keys[home], slots[home] = key, slot


@_jit
def expand_nested(w, g, ctl, ply: int) -> int:  # type: ignore[no-untyped-def]
    """``expand``, but at the decisions of an opponent who looks less far ahead than the
    decider, the one move its own search chooses there: a fighter can play out the whole of
    a shorter search in its head, not one that sees as far as its own or further (it models
    that one by its own beam, as ``own``). So only one fighter of a bout nests, and its
    model of the other is exact: the other searches plainly."""
    count = expand(w, g, ctl, ply)
    side, me, style = side_of(w[0][ply], g[10]), int(ctl[CTL_ROOT_SIDE]), g[8]
    if side == me or style[side, S_HORIZON] >= style[me, S_HORIZON]:
        return count
    w[3][ply, 0] = reply(w, g, ctl, ply)
    return 1


def _build(search, name: str, **callees):  # type: ignore[no-untyped-def]
    """``search`` compiled again as ``name``, calling ``callees`` in place of its own.

    The nested searches are the plain ones over ``expand_nested``, whose replies run the
    plain ones. One function with a flag would call itself (the outer search's replies are
    its own inner search), and numba's cache reloads recursion into a crash; a second build
    of the same code under another name, with its callees swapped, is not recursion."""
    f = search.py_func
    clone = types.FunctionType(f.__code__, {**f.__globals__, **callees}, name, f.__defaults__)
    clone.__qualname__, clone.__module__, clone.__doc__ = name, f.__module__, f.__doc__
    return njit(cache=True)(clone)


_enter_nested = _build(_enter, "_enter_nested", expand=expand_nested)
root_nested = _build(root, "root_nested", _enter=_enter_nested)
deepen_nested = _build(deepen, "deepen_nested", root=root_nested)
_mm_enter_nested = _build(_mm_enter, "_mm_enter_nested", expand=expand_nested)
minimax_nested = _build(minimax, "minimax_nested", _mm_enter=_mm_enter_nested)
