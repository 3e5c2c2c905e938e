"""A bout as a two-player game over actions of different durations ("temporal expansion").

State: both fighters' ground position and heading at the start and end of the action each is
in, when it started and ends, when its strike lands, the damage it has taken and how often it
used each label; immutable tuples, cheap to copy and hashable (the transposition table's key).

Temporal expansion: a decision node appears whenever a fighter's current action ends; the
other fighter's action keeps running across it. When a strike's impact time comes, it is
resolved against what the victim is doing then: the chance it lands is the geometry (in reach,
attacker facing the victim) times one minus the success rate of the victim's defense from the
offense/defense table (0 when the defense started later than the latest start that ever
worked). A strike the model expects to land (chance >= ``land_threshold``) cuts the victim's
action and inserts a forced reaction (no choice); one landing on a fighter already reacting
does its damage but does not restart the reaction (no stun-lock).

Answers: a fighter in an action of a category in ``rules.answer_from`` (guard or a
transition, by default) sees an opponent's strike ``perception_s`` after
its launch; if that is before its own action ends and before the impact, it gets a decision
then (``alert``): start a defense there (the running action is cut short where it has got to)
or carry on (``CARRY_ON``, no action started). So a defense is both the forced reaction of
the paper's interruption-by-attack and a choice the search weighs. **Simultaneity rule:** when
both actions end at the same instant, A decides first and B decides next, at the same time,
knowing A's choice (B's decision is the next node, before any time passes).

Objective per fighter, ``S = wl*F_loc + wf*F_fight + wc*F_control``, added up action by action:
F_loc (at the end of each chosen action, times its duration) rewards being at the style's
preferred range and facing the opponent and penalises overlap; F_fight credits the attacker
with each strike's expected damage and the defender with the damage its defense avoids;
F_control charges each action its duration and how often the label was used. Leaves score
``f = S_A - S_B`` summed over the route, each term weighed ``0.5 ** (dt / half_life)`` by
how long ``dt`` after the searched decision it comes (the decider's style's half-life,
``Style.half_life``; 0: in full); A
maximises it, B minimises it. A line ends at the
first decision at or past the decider's horizon; a strike still in the air then adds its
expected effect (``horizon_strikes`` "expected") or nothing ("ignore").

Pruning (moves whose immediate effect is poor never enter the tree): ending an action with the
back to the opponent, bodies closer than ``min_separation_m``, and ignoring an incoming strike
(any move under which it would land, when another move avoids it); then the deciding style's
``beam`` keeps the moves of best immediate effect, fewer at each decision further ahead.
If every move is pruned, the unpruned ones are kept (a fighter
always has a move).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from planner.library import ActionLibrary, LibraryError
from planner.search import MAX, MIN
from planner.styles import Rules, Style

INF = math.inf
_ZERO = np.zeros(1)
SIDES = ("A", "B")


class Body(NamedTuple):
    """One fighter: the action it is in, where it started and where it will end."""

    label: int
    start: float
    end: float
    x0: float
    z0: float
    yaw0: float  # radians; 0 faces +z, pi/2 faces +x
    x1: float
    z1: float
    yaw1: float
    impact: float  # when its strike lands (inf: none pending)
    alert: float  # when it may answer the opponent's strike mid-action (inf: no answer due)
    damage: float  # expected damage taken so far
    hits: int  # strikes of its own that landed
    defenses: int  # strikes against it its defenses stopped
    usage: tuple[int, ...]  # per label index: times chosen


class State(NamedTuple):
    a: Body
    b: Body
    score: float  # f = S_A - S_B so far

    @property
    def t(self) -> float:
        """The time of the next decision."""
        return min(due(self.a), due(self.b))


def due(body: Body) -> float:
    """When ``body`` decides next: at its action's end, or earlier to answer a strike."""
    return body.alert if body.alert < body.end else body.end


def earlier(ta: float, tb: float, first: int = 0) -> int:
    """The side whose time comes first, ``ta`` (A's) or ``tb``; at a tie, ``first``."""
    return 0 if ta < tb or (ta == tb and first == 0) else 1


def decider(state: State, first: int = 0) -> int:
    """The side that decides at ``state``: the one due first; at a tie, ``first``."""
    return earlier(due(state.a), due(state.b), first)


def answering(body: Body) -> bool:
    """Whether ``body``'s next decision is an answer (mid-action, to the opponent's strike)."""
    return body.alert < body.end


CARRY_ON = "carry_on"  # the answer that lets the strike come and keeps the current action


class Move:
    """Starting one action at a decision. The state it leads to is built only when the search
    asks for it (``child``): alpha-beta never looks at most of the moves it is offered."""

    __slots__ = ("label", "gain", "_make", "_child")

    def __init__(self, label: str, gain: float, make: Callable[[], tuple[State, Body]]) -> None:
        self.label = label
        self.gain = gain  # immediate effect from the mover's point of view (ordering, beam)
        self._make = make
        self._child: tuple[State, Body] | None = None

    @property
    def child(self) -> State:
        """The state at the next decision."""
        if self._child is None:
            self._child = self._make()
        return self._child[0]

    @property
    def body(self) -> Body:
        """The mover as it starts the action (before any strike resolves)."""
        if self._child is None:
            self._child = self._make()
        return self._child[1]

    def __repr__(self) -> str:
        return f"Move({self.label!r}, gain={self.gain:.3f})"


@dataclass(frozen=True)
class Kind:
    """What the game needs of one label for one fighter (times in seconds, angles in rad)."""

    index: int
    label: str
    category: str
    duration: float
    dx: float
    dz: float
    dyaw: float
    impact: float  # seconds after the start; inf if not a strike
    reach: float
    damage: float
    share: float = math.nan  # of the action's displacement done at its impact (nan: in time)


def position(body: Body, t: float) -> tuple[float, float, float]:
    """(x, z, yaw) of ``body`` at time ``t`` (linear through its action; still outside it)."""
    span = body.end - body.start
    return _along(body, 1.0 if span <= 0 else min(max((t - body.start) / span, 0.0), 1.0))


def striking(body: Body, kind: Kind, t: float) -> tuple[float, float, float]:
    """(x, z, yaw) of a striker at its impact ``t``: as far through its action's displacement
    as its clips are when they land (``Kind.share``), else ``position``."""
    return position(body, t) if kind.share != kind.share else _along(body, kind.share)


def _along(body: Body, f: float) -> tuple[float, float, float]:
    """(x, z, yaw) the share ``f`` of the way through ``body``'s action."""
    return (body.x0 + (body.x1 - body.x0) * f, body.z0 + (body.z1 - body.z0) * f,
            body.yaw0 + (body.yaw1 - body.yaw0) * f)


def _libm(f: Callable[[float], float]) -> Callable[[Any], np.ndarray]:
    """``f`` (math's, i.e. the C library's) element by element over an array.

    numpy's float64 exp, sin and cos run AVX-512 kernels on CPUs that have them, whose last
    bits differ from the C library's that other CPUs (and numba's kernel) use. The world's
    running score is the compiled search's root, so those bits moved its cutoffs and node
    counts, and experiments.json's bytes, from one machine to another."""
    def each(x: Any) -> np.ndarray:
        a = np.asarray(x, dtype=float)
        return np.fromiter(map(f, a.ravel()), dtype=float, count=a.size).reshape(a.shape)

    return each


_exp, _sin, _cos = _libm(math.exp), _libm(math.sin), _libm(math.cos)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _wrap_v(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def _at(body: Body, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``position`` (x, z) of ``body`` at each of the times ``t``."""
    span = body.end - body.start
    if span <= 0:
        return body.x1 + 0.0 * t, body.z1 + 0.0 * t
    f = np.minimum(np.maximum((t - body.start) / span, 0.0), 1.0)
    return body.x0 + (body.x1 - body.x0) * f, body.z0 + (body.z1 - body.z0) * f


def facing_error(x: float, z: float, yaw: float, ox: float, oz: float) -> float:
    """Angle (radians, 0..pi) between a heading and the direction to the opponent."""
    return abs(_wrap(math.atan2(ox - x, oz - z) - yaw))


class _Choices(NamedTuple):
    """One fighter's possible next actions after one label, as arrays over those actions."""

    labels: np.ndarray
    bridge: np.ndarray  # seconds of frame path before the action proper
    duration: np.ndarray
    dx: np.ndarray
    dz: np.ndarray
    dyaw: np.ndarray
    impact: np.ndarray  # seconds after the action's start; inf if not a strike
    reach: np.ndarray
    damage: np.ndarray  # 0 for actions that are not strikes
    share: np.ndarray  # Kind.share (nan: in time)
    any_attack: bool
    answer: np.ndarray  # (this action as a strike, victim's label) -> success of that defense
    latest: np.ndarray
    answered: np.ndarray  # (incoming strike, this action as its defense) -> success
    answer_latest: np.ndarray


class _Candidates(NamedTuple):
    """The candidates of one decision: where each would take the mover, and its effect."""

    labels: np.ndarray
    t: float  # decision time
    x: float  # where the mover is then
    z: float
    yaw: float  # heading after re-facing
    answer: bool  # an answer decision: defenses only, or carry on
    begin: np.ndarray
    end: np.ndarray
    ex: np.ndarray
    ez: np.ndarray
    eyaw: np.ndarray
    d: np.ndarray  # distance at the end
    still: np.ndarray  # distance at the end had the mover stood where it is
    cos_err: np.ndarray  # cosine of the facing error at the end
    gain: np.ndarray  # F_loc + F_control, weighted
    prospect: np.ndarray  # F_fight of a strike if the opponent carried on
    rank: np.ndarray  # immediate effect per move, for the beam and the ordering
    impact: np.ndarray


Outcome = Callable[[float], bool]  # chance -> did it land (the planner: chance >= threshold)


class BoutGame:
    """The Game protocol (planner.search) over bout states, for one decision's search.

    ``styles`` are A's and B's; the search from a decision at time ``t0`` stops at
    ``t0 + horizon_s`` (the deciding fighter's horizon).
    """

    def __init__(self, library: ActionLibrary, styles: tuple[Style, Style], rules: Rules,
                 fighters: tuple[str, str] = SIDES) -> None:
        self.library, self.styles, self.rules, self.fighters = library, styles, rules, fighters
        labels = sorted({lb for f in fighters for lb in library.playable(f)})
        self.labels = labels
        self.index = {lb: i for i, lb in enumerate(labels)}
        self.kinds: list[dict[int, Kind]] = []
        self.choices: list[dict[int, tuple[int, ...]]] = []  # side -> label -> successors
        self.bridge: list[dict[tuple[int, int], float]] = []
        for f in fighters:
            if f not in library.kinds:
                raise LibraryError(f"no actions of fighter {f!r} in the curated tables")
            kinds = {}
            for lb in library.playable(f):
                k = library.kinds[f][lb]
                reach = rules.reach_m.get(k.limb or "", 0.0) if k.category == "attack" else 0.0
                kinds[self.index[lb]] = Kind(
                    self.index[lb], lb, k.category, max(k.duration_s, 1e-3), k.dx, k.dz,
                    math.radians(k.dyaw),
                    # a strike lands within its own action, or its result would be lost
                    min(k.impact_s, k.duration_s) if k.category == "attack"
                    and k.impact_s is not None else INF,
                    reach, rules.damage.get(lb, rules.default_damage),
                    k.impact_share if k.category == "attack" and k.impact_share is not None
                    else math.nan)
            self.kinds.append(kinds)
            succ = library.successors.get(f) or {lb: dict.fromkeys(kinds) for lb in kinds}
            self.choices.append({self.index[a]: tuple(sorted(
                self.index[b] for b in nxt if self.kinds[-1][self.index[b]].category != "reaction"))
                for a, nxt in succ.items()})
            self.bridge.append({(self.index[a], self.index[b]): c for a, nxt in succ.items()
                                for b, c in nxt.items() if isinstance(c, float)})
        self.reaction = [self._reactions(side) for side in (0, 1)]
        self.guard = self.index["guard"]
        n = len(labels)
        self._answer = np.zeros((n, n))
        self._latest = np.full((n, n), INF)
        for (a, d), v in library.answers.items():
            if a in self.index and d in self.index:
                self._answer[self.index[a], self.index[d]] = v
                self._latest[self.index[a], self.index[d]] = library.latest.get((a, d), INF)
        self._table = [self._choices_table(side) for side in (0, 1)]
        # Per label: a defense; an action a defense may cut short to answer a strike (of a
        # category in rules.answer_from, with some defense among its successors).
        self._defense = [np.array([self.kinds[side].get(i) is not None
                                   and self.kinds[side][i].category == "defense"
                                   for i in range(n)]) for side in (0, 1)]
        self._alertable = [np.array([
            i in self.kinds[side] and self.kinds[side][i].category in rules.answer_from
            and bool(self._defense[side][list(self.choices[side].get(i, ()))].any())
            for i in range(n)]) for side in (0, 1)]
        self._cos_back = math.cos(rules.back_turn_rad)
        self.first = 0 if rules.first_at_ties == "A" else 1  # the side first at a tie
        self._moves: dict[State, list[Move]] = {}
        self.t0 = 0.0
        self.ply0 = 0  # decisions taken before the searched one (sum of usage counts)
        self.beam = styles[0].beam
        self.horizon_end = INF
        self.half_life = rules.half_life_s  # the decider's (for_decision)
        self.outcome: Outcome = lambda p: p >= rules.land_threshold
        # landing_model "chance": a strike whose chance lies inside chance_band is a chance
        # node of the search (land or miss, weighted by the chance); outside it, the threshold.
        # The world (planner.bout) draws every outcome instead: no chance nodes there.
        self.band = rules.chance_band if rules.landing_model == "chance" else None
        # horizon_strikes "expected": a line that reaches the horizon with a strike launched
        # but not yet landed is worth what resolving it would add (its expected damage and
        # what the victim's defense, as it stands, avoids); ignoring it made a strike late in
        # the line pure cost, and an opponent's pure free. The world resolves every strike.
        self.settle = rules.horizon_strikes == "expected"

    def _choices_table(self, side: int) -> dict[int, _Choices]:
        out = {}
        kinds = self.kinds[side]
        for cur, nxt in self.choices[side].items():
            ks = [kinds[i] for i in nxt]
            idx = np.array(nxt, dtype=np.intp)
            strike = np.array([k.category == "attack" for k in ks], dtype=bool)
            col = {f: np.array([getattr(k, f) for k in ks], dtype=float)
                   for f in ("duration", "dx", "dz", "dyaw", "impact", "reach", "damage",
                             "share")}
            out[cur] = _Choices(
                idx, np.array([self.bridge[side].get((cur, i), 0.0) for i in nxt]),
                col["duration"], col["dx"], col["dz"], col["dyaw"],
                np.where(strike, col["impact"], col["duration"]), col["reach"],
                np.where(strike, col["damage"], 0.0), col["share"], bool(strike.any()),
                self._answer[idx], self._latest[idx], self._answer[:, idx].copy(),
                self._latest[:, idx].copy())
        return out

    def _reactions(self, side: int) -> dict[int, int]:
        """attack label -> the reaction it forces (params, else any reaction the fighter has)."""
        kinds = self.kinds[side]
        have = {k.label: i for i, k in kinds.items() if k.category == "reaction"}
        if not have:
            raise LibraryError(f"fighter {self.fighters[side]!r} has no reaction actions: "
                               f"a landed strike could not be shown")
        fallback = have.get(self.rules.default_reaction, min(have.values()))
        return {i: have.get(self.rules.reactions.get(lb, ""), fallback)
                for lb, i in self.index.items()}

    # -- starting states
    def start(self, distance: float = 1.0, t: float = 0.0) -> State:
        """Both fighters in guard, facing each other ``distance`` apart either side of the
        origin (the ring's centre)."""
        usage = (0,) * len(self.labels)
        a = self._body(0, self.guard, t, 0.0, -distance / 2, 0.0, usage)
        b = self._body(1, self.guard, t, 0.0, distance / 2, math.pi, usage)
        return State(a, b, 0.0)

    def _body(self, side: int, label: int, t: float, x: float, z: float, yaw: float,
              usage: tuple[int, ...], damage: float = 0.0, hits: int = 0,
              defenses: int = 0) -> Body:
        k = self.kinds[side][label]
        c, s = math.cos(yaw), math.sin(yaw)
        return Body(label, t, t + k.duration, x, z, yaw, x + c * k.dx + s * k.dz,
                    z - s * k.dx + c * k.dz, yaw + k.dyaw, t + k.impact, INF, damage, hits,
                    defenses, usage)

    # -- the Game protocol
    def for_decision(self, state: State) -> BoutGame:
        """This game with the horizon of whoever decides at ``state``."""
        side = self.side(state)
        self.t0 = state.t
        self.ply0 = sum(state.a.usage) + sum(state.b.usage)
        self.beam = self.styles[side].beam
        self.horizon_end = state.t + self.styles[side].horizon_s
        self.half_life = self.styles[side].half_life(self.rules)
        self._moves = {}
        return self

    def side(self, state: State) -> int:
        """Who decides at ``state`` (``decider`` under rules.first_at_ties)."""
        return decider(state, self.first)

    def to_move(self, state: State) -> int:
        return MAX if self.side(state) == 0 else MIN

    def is_terminal(self, state: State) -> bool:
        return state.t >= self.horizon_end - 1e-9

    def value(self, state: State) -> float:
        return state.score

    def key(self, state: State) -> Hashable:
        return state

    def play(self, state: State, move: Move) -> State:
        return move.child

    def moves(self, state: State) -> Sequence[Move]:
        # Iterative deepening asks again for the same states: generate each state's moves once.
        cached = self._moves.get(state)
        if cached is None:
            side = self.side(state)
            cand = self._candidates(state, side)
            cached = [self._move(state, side, cand, i) for i in self._screen(state, side, cand)]
            if cand.answer:  # listed last: ties go to the defenses
                cached.append(self._carry_on(state, side))
            self._moves[state] = cached
        return cached

    def order(self, state: State, moves: Sequence[Move]) -> Sequence[Move]:
        """Best immediate effect first (the move-ordering hook of ``Searcher``)."""
        return sorted(moves, key=lambda m: -m.gain)

    def choose(self, state: State, label: str) -> Move:
        """The move of starting ``label`` at ``state``, whether or not pruning would keep it."""
        side = self.side(state)
        if label == CARRY_ON and answering(state[side]):
            return self._carry_on(state, side)
        cand = self._candidates(state, side)
        hit = np.flatnonzero(cand.labels == self.index.get(label, -1))
        if not len(hit):
            raise ValueError(f"fighter {self.fighters[side]} cannot start {label!r} after "
                             f"{self.labels[state[side].label]!r} (not in the action graph)")
        return self._move(state, side, cand, int(hit[0]))

    # -- temporal expansion
    def _candidates(self, state: State, side: int) -> _Candidates:
        """Every action ``side`` may start when its current one ends, evaluated together.

        Vectorised over the candidate labels (numpy): scoring each of ~22 labels one by one in
        Python cost ~20 us apiece and dominated the search. Angles are compared through their
        cosines (a dot product over the distance) to save the arctangents.
        """
        me, o = state[side], state[1 - side]
        k = self._table[side][me.label]
        st, r = self.styles[side], self.rules
        answer = answering(me)
        if answer:  # cutting the current action short where it has got to
            t = me.alert
            x, z, y = position(me, t)
        else:
            t, x, z, y = me.end, me.x1, me.z1, me.yaw1
        ox, oz, _ = position(o, t)
        # Re-face the opponent by up to max_turn (the clip is turned as it is stitched, #8).
        turn = _wrap(math.atan2(ox - x, oz - z) - y)
        yaw = y + max(-r.max_turn_rad, min(r.max_turn_rad, turn))
        c, s = math.cos(yaw), math.sin(yaw)
        begin = t + k.bridge  # the action proper starts after the bridging frames
        end = begin + k.duration
        total = end - t
        ex, ez = x + c * k.dx + s * k.dz, z - s * k.dx + c * k.dz
        eyaw = yaw + k.dyaw
        oex, oez = _at(o, end)
        rx, rz = oex - ex, oez - ez
        d = np.sqrt(rx * rx + rz * rz)
        sx, sz = oex - x, oez - z
        still = np.sqrt(sx * sx + sz * sz)
        cos_err = (rx * _sin(eyaw) + rz * _cos(eyaw)) / np.maximum(d, 1e-9)
        loc = _exp(-(((d - st.range_m) / r.range_sd_m) ** 2)) + r.face_weight * cos_err
        loc -= r.overlap_penalty * np.maximum(r.min_separation_m - d, 0.0) / r.min_separation_m
        if r.ring_m > 0:  # the ropes: ending outside the ring costs as overlapping does
            # (sqrt of the sum as kernel.candidates has it, not hypot: the same last bit)
            out = np.sqrt(ex * ex + ez * ez) - r.ring_m
            loc -= r.overlap_penalty * np.maximum(out, 0.0) / r.min_separation_m
        usage = np.array(me.usage)[k.labels]
        gain = st.wc * -(r.duration_cost * total + r.usage_cost * usage) + st.wl * loc * total
        # F_fight prospect: what each strike would do if the opponent carried on as it is
        # (computed for every candidate, zero through the damage of non-strikes).
        prospect = _ZERO
        impact = begin + k.impact
        if k.any_attack:
            f = np.where(np.isnan(k.share), (impact - t) / total, k.share)
            vx, vz = _at(o, impact)
            geom = self._geom(k.reach, x + (ex - x) * f, z + (ez - z) * f,
                              yaw + k.dyaw * f, vx, vz)
            stop = k.answer[:, o.label] * ((o.start <= impact) & (impact < o.end)
                                          & (o.start - t <= k.latest[:, o.label]))
            prospect = st.wf * geom * (1.0 - stop) * k.damage
        # Immediate effect: where the move leaves the fighter (F_loc as a rate, so a long
        # action is not preferred for lasting long), its cost and its strike's prospect.
        rank = st.wl * loc + st.wc * -(r.duration_cost * total + r.usage_cost * usage) + prospect
        return _Candidates(k.labels, t, x, z, yaw, answer, begin, end, ex, ez, eyaw, d, still,
                           cos_err, gain, prospect, rank, impact)

    def _geom(self, reach: Any, ax: Any, az: Any, ayaw: Any, vx: Any, vz: Any) -> np.ndarray:
        """Chance a strike is in reach and aimed at the victim (1 inside reach, then falling
        to 0 over reach_soft_m; times the cosine of the attacker's facing error)."""
        rx, rz = vx - ax, vz - az
        dd = np.sqrt(rx * rx + rz * rz)
        inside = np.minimum(np.maximum(1.0 - (dd - reach) / self.rules.reach_soft_m, 0.0), 1.0)
        aim = (rx * _sin(ayaw) + rz * _cos(ayaw)) / np.maximum(dd, 1e-9)
        return inside * np.maximum(aim, 0.0)

    def _screen(self, state: State, side: int, cand: _Candidates) -> list[int]:
        """Indices of the candidates that survive pruning and the beam, in label order."""
        r = self.rules
        me, o = state[side], state[1 - side]
        keep = cand.cos_err >= self._cos_back  # turning the back
        mid = (cand.t + cand.end) / 2
        omx, omz = _at(o, mid)
        mx, mz = omx - (cand.x + cand.ex) / 2, omz - (cand.z + cand.ez) / 2
        # Interpenetration, at the end or midway, where the move itself brings the bodies
        # closer than standing still would: an opponent lunging in (every strike closes
        # 0.25-0.41 m) does not prune the parry that stands its ground; it pruned every
        # stationary answer to a jab thrown from 0.8 m, leaving only step_back and sway_back.
        smx, smz = omx - cand.x, omz - cand.z
        mid_sq = mx * mx + mz * mz
        keep &= ((cand.d >= r.min_separation_m) | (cand.d >= cand.still)) & (
            (mid_sq >= r.min_separation_m ** 2) | (mid_sq >= smx * smx + smz * smz))
        if cand.answer:
            # An answer: a defense or carrying on (added by ``moves``), the search's choice.
            keep &= self._defense[side][cand.labels]
        elif cand.t < o.impact < INF:
            # Ignoring an incoming strike: drop moves under which it lands if one avoids it.
            okind = self.kinds[1 - side][o.label]
            ax, az, ayaw = striking(o, okind, o.impact)
            f = np.minimum((o.impact - cand.t) / (cand.end - cand.t), 1.0)
            geom = self._geom(okind.reach, ax, az, ayaw, cand.x + (cand.ex - cand.x) * f,
                              cand.z + (cand.ez - cand.z) * f)
            k = self._table[side][me.label]
            stop = k.answered[o.label] * ((o.impact < cand.end)
                                          & (cand.t - o.start <= k.answer_latest[o.label]))
            lands = geom * (1.0 - stop) >= r.land_threshold
            if (keep & ~lands).any():
                keep &= ~lands
        if not keep.any() and not cand.answer:
            keep[:] = True  # a fighter always has a move (an answering one: carrying on)
        idx = np.flatnonzero(keep)
        width = self.beam_width(sum(state.a.usage) + sum(state.b.usage), side)
        if len(idx) > width:
            score = cand.rank[idx]
            idx = np.sort(idx[np.lexsort((idx, -score))[:width]])
        return idx.tolist()

    def beam_width(self, ply: int, side: int | None = None) -> int:
        """Moves kept at the decision ``ply - ply0`` decisions after the searched one
        (the deciding style's ``beam`` lists the widths ply by ply; the last one holds after).
        Every decision adds one to a usage count and forced reactions add none, so the ply is
        the state's own. ``opponent_model`` "theirs": at ``side``'s decisions, its own style's
        widths (the deciding fighter models its opponent searching as the opponent would)."""
        beam = self.beam
        if side is not None and self.rules.opponent_model == "theirs":
            beam = self.styles[side].beam
        return beam[min(max(ply - self.ply0, 0), len(beam) - 1)]

    def _move(self, state: State, side: int, cand: _Candidates, i: int) -> Move:
        label = int(cand.labels[i])
        return Move(self.labels[label], float(cand.rank[i]),
                    lambda: self._child(state, side, cand, i))

    def _child(self, state: State, side: int, cand: _Candidates, i: int) -> tuple[State, Body]:
        me = state[side]
        label = int(cand.labels[i])
        usage = list(me.usage)
        usage[label] += 1
        impact = float(cand.impact[i]) if self.kinds[side][label].impact < INF else INF
        body = Body(label, cand.t, float(cand.end[i]), cand.x, cand.z, cand.yaw,
                    float(cand.ex[i]), float(cand.ez[i]), float(cand.eyaw[i]), impact, INF,
                    me.damage, me.hits, me.defenses, tuple(usage))
        bodies = [state.a, state.b]
        bodies[side] = body
        o = bodies[1 - side]
        if impact < INF and self._alertable[1 - side][o.label]:
            # The opponent sees the strike launched and may answer it (perception delay).
            seen = cand.t + self.rules.perception_s
            if seen < o.end - 1e-9 and seen < impact:
                bodies[1 - side] = o._replace(alert=seen)
        score = state.score + (1.0 if side == 0 else -1.0) * float(cand.gain[i]) * self._weight(
            cand.t)
        return self._advance(State(bodies[0], bodies[1], score)), body

    def _carry_on(self, state: State, side: int) -> Move:
        """The answer of letting the strike come: the current action goes on."""
        def make() -> tuple[State, Body]:
            body = state[side]._replace(alert=INF)
            child = State(body, state.b, state.score) if side == 0 else State(
                state.a, body, state.score)
            return self._advance(child), body

        return Move(CARRY_ON, 0.0, make)

    def _weight(self, t: float) -> float:
        """What an effect at ``t`` counts in this search (the decider's half-life after its
        decision)."""
        hl = self.half_life
        return 1.0 if hl <= 0.0 else 0.5 ** (max(t - self.t0, 0.0) / hl)

    def _chance(self, attacker: Body, victim: Body, kind: Kind, t: float) -> tuple[float, float]:
        """(chance the strike lands, geometric chance) against ``victim`` as it is at ``t``."""
        ax, az, ayaw = striking(attacker, kind, t)
        vx, vz, _ = position(victim, t)
        d = math.hypot(vx - ax, vz - az)
        geom = 1.0 if d <= kind.reach else max(0.0, 1.0 - (d - kind.reach) / self.rules.reach_soft_m)
        if geom > 0.0:
            geom *= max(0.0, math.cos(facing_error(ax, az, ayaw, vx, vz)))
        stop = 0.0
        if victim.start <= t < victim.end:
            s = float(self._answer[attacker.label, victim.label])
            if s and (victim.start - attacker.start
                      <= float(self._latest[attacker.label, victim.label]) + 1e-9):
                stop = s
        return geom * (1.0 - stop), geom

    def _advance(self, state: State) -> State:
        """Resolve every strike that lands before the next decision, in time order (under
        the chance model, up to the first whose outcome is a chance node)."""
        while True:
            pending = self._pending(state)
            if pending is None:
                return self._settled(state) if self.settle else state
            side, ti, p = pending
            if self.band is not None and self.band[0] < p < self.band[1]:
                return state
            state = self._resolve(state, side, ti)

    def _settled(self, state: State) -> State:
        """``state`` with the expected effect of the strikes still in flight added to its
        score if it ends the line (the horizon reached); otherwise ``state`` itself."""
        if state.t < self.horizon_end - 1e-9:
            return state
        score = state.score
        for side in (0, 1):
            attacker = state[side]
            if attacker.impact < INF:
                kind = self.kinds[side][attacker.label]
                p, geom = self._chance(attacker, state[1 - side], kind, attacker.impact)
                gain_att = self.styles[side].wf * p * kind.damage
                gain_def = self.styles[1 - side].wf * (geom - p) * kind.damage
                score = score + (1.0 if side == 0 else -1.0) * (gain_att - gain_def) * \
                    self._weight(attacker.impact)
        return state._replace(score=score)

    def _pending(self, state: State) -> tuple[int, float, float] | None:
        """(attacker side, impact time, chance) of the strike due before the next decision."""
        a, b = state.a, state.b
        t_dec = min(due(a), due(b))
        ti = min(a.impact, b.impact)
        if ti > t_dec or ti == INF:
            return None
        side = earlier(a.impact, b.impact, self.first)
        attacker = state[side]
        p, _ = self._chance(attacker, state[1 - side], self.kinds[side][attacker.label], ti)
        return side, ti, p

    def chances(self, state: State) -> list[tuple[float, State]]:
        """A chance node's outcomes (probability, state at the next decision or chance
        node): the pending strike lands, or it misses; [] when ``state`` is no chance node."""
        if self.band is None:
            return []
        pending = self._pending(state)
        if pending is None or not self.band[0] < pending[2] < self.band[1]:
            return []
        side, ti, p = pending
        return [(p, self._advance(self._resolve(state, side, ti, True))),
                (1.0 - p, self._advance(self._resolve(state, side, ti, False)))]

    def _resolve(self, state: State, side: int, ti: float,
                 landed: bool | None = None) -> State:
        attacker, victim = state[side], state[1 - side]
        kind = self.kinds[side][attacker.label]
        p, geom = self._chance(attacker, victim, kind, ti)
        dmg = kind.damage
        gain_att = self.styles[side].wf * p * dmg
        gain_def = self.styles[1 - side].wf * (geom - p) * dmg  # avoided by the defense
        if landed is None:
            landed = p > 0.0 and self.outcome(p)
        attacker = attacker._replace(impact=INF, hits=attacker.hits + landed)
        reacting = self.kinds[1 - side][victim.label].category == "reaction"
        if landed and not reacting:  # cut the victim: a forced reaction, its strike cancelled
            vx, vz, vyaw = position(victim, ti)
            victim = self._body(1 - side, self.reaction[1 - side][attacker.label], ti, vx, vz,
                                vyaw, victim.usage, victim.damage + p * dmg, victim.hits,
                                victim.defenses)
            victim = victim._replace(impact=INF)
        else:
            victim = victim._replace(damage=victim.damage + p * dmg,
                                     defenses=victim.defenses + (geom > p))
        sign = 1.0 if side == 0 else -1.0
        score = state.score + sign * (gain_att - gain_def) * self._weight(ti)
        return State(attacker, victim, score) if side == 0 else State(victim, attacker, score)

