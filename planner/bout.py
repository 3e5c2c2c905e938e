"""Generating a bout: both fighters planned decision by decision, strikes' outcomes drawn.

The planner of each decision searches the game with the model's rule (a strike lands when
it is likely to); the bout itself (the "world") draws every strike's outcome from its chance
with the bout's seed, so fighters meet surprises the way sparring partners do. The same seed
gives the same bout; ``search="minimax"`` gives the identical bout to ``"alphabeta"`` as long
as alpha-beta's searches complete (the node budget is far above what the styles need;
``incomplete_decisions`` in the summary says if it ever was not).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from planner.decide import Decision, make_planner
from planner.game import CARRY_ON, SIDES, Body, BoutGame, State, answering
from planner.library import ActionLibrary
from planner.styles import Rules, Style


@dataclass
class Step:
    """One action of one fighter in the bout (times in seconds, positions in metres)."""

    fighter: str
    label: str
    category: str
    start_t: float
    end_t: float
    planned_end_t: float  # where it would have ended uncut (clip time-warping uses it)
    x: float
    z: float
    yaw: float  # radians at the start
    interrupted: bool = False
    hit_landed: bool | None = None  # strikes only
    counter: bool | None = None  # strikes only: launched soon after its fighter's defense


@dataclass
class Bout:
    bout_id: str
    seed: int
    styles: tuple[str, str]
    seconds: float
    steps: list[Step]
    decisions: list[Decision]
    final: State
    track: np.ndarray  # (T, 7): t, A x z yaw, B x z yaw sampled at 30 Hz
    states: list[State] = field(default_factory=list)  # the state at each decision
    # Whose actions (the curated tables' fighter) sides A and B play: their clips, durations
    # and timings. Swapping them is how the experiments alternate the performers.
    performers: tuple[str, str] = SIDES
    summary: dict[str, Any] = field(default_factory=dict)
    feet: dict[str, Any] = field(default_factory=dict)  # per fighter, set by the export
    # Per side, the strikes its defenses stopped before the bell (set by run_bout; the final
    # state's counts include those the world resolved after it).
    defenses: tuple[int, int] = (0, 0)
    # opponent_model nested: the replies the planner's searches asked for, and how many its
    # memo already had (not in the summary: a cost, like the nodes' times, not a result).
    replies: tuple[int, int] = (0, 0)

    def summarise(self) -> dict[str, Any]:
        """The summary of the bout as it stands (the export adds its foot figures)."""
        return _summary(self)

    def table(self) -> pd.DataFrame:
        """The bout's steps (the columns of DESIGN.md, source columns added by ``sources``)."""
        rows = []
        for fighter in SIDES:
            mine = [s for s in self.steps if s.fighter == fighter]
            for k, s in enumerate(mine):
                rows.append(dict(bout_id=self.bout_id, fighter=fighter, step=k, label=s.label,
                                 category=s.category, start_t=s.start_t, end_t=s.end_t,
                                 interrupted=s.interrupted, hit_landed=s.hit_landed,
                                 counter=s.counter, x=s.x,
                                 z=s.z, yaw=math.degrees(s.yaw)))
        return pd.DataFrame(rows)


class _World(BoutGame):
    """The bout as it happens: strikes land by chance, and every resolution is logged."""

    def __init__(self, *args: Any, rng: np.random.Generator, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.outcome = lambda p: bool(rng.random() < p)
        self.band = None  # the world draws every outcome
        self.settle = False  # and resolves every strike: no horizon
        self.events: list[tuple[int, float, bool, bool, Body]] = []
        self.defended: list[tuple[int, float]] = []  # (side, time) of every defense that counted

    def _resolve(self, state: State, side: int, ti: float) -> State:
        after = super()._resolve(state, side, ti)
        landed = after[side].hits > state[side].hits
        cut = after[1 - side].start != state[1 - side].start
        self.events.append((side, ti, landed, cut, after[1 - side]))
        if after[1 - side].defenses > state[1 - side].defenses:
            self.defended.append((1 - side, ti))
        return after


def run_bout(library: ActionLibrary, styles: tuple[Style, Style], rules: Rules,
             seconds: float, seed: int, *, search: str = "alphabeta",
             bout_id: str = "bout", start_distance: float | None = None,
             engine: str = "compiled", performers: tuple[str, str] = SIDES,
             progress: Callable[[float], None] | None = None, drawn: bool = True) -> Bout:
    """Plan a ``seconds``-long bout between ``styles`` (A's, B's) with the bout's ``seed``;
    sides A and B play ``performers``' actions (the curated tables' fighters); either
    ``engine`` (planner.decide.ENGINES) plans the same bout; ``progress`` gets the bout time
    reached after every decision. For measurements (bench.foresight): ``drawn`` false lands a
    strike exactly when its chance reaches ``land_threshold`` (the planner's threshold model)
    instead of drawing it."""
    if not seconds > 0:
        raise ValueError(f"a bout needs seconds > 0, got {seconds!r}")
    performers = (str(performers[0]), str(performers[1]))
    rng = np.random.default_rng(seed)
    world = _World(library, styles, rules, performers, rng=rng)
    if not drawn:
        world.outcome = lambda p: bool(p >= rules.land_threshold)
    planner = make_planner(library, styles, rules, search, engine, performers)
    distance = float(rng.uniform(1.0, 1.4)) if start_distance is None else start_distance
    state = world.start(distance)
    steps: dict[int, list[Step]] = {0: [], 1: []}
    for side in (0, 1):
        steps[side].append(_step(world, side, state[side]))
    decisions: list[Decision] = []
    states: list[State] = []
    defended = [-math.inf, -math.inf]  # each side's latest defense that counted
    stopped = [0, 0]  # strikes each side's defenses stopped
    while state.t < seconds:
        states.append(state)
        move, decision = planner.decide(state)
        decisions.append(decision)
        side = world.side(state)
        world.events.clear()
        moved = world.for_decision(state).choose(state, move.label)
        child = moved.child  # resolves the strikes up to the next decision (world.events)
        if move.label != CARRY_ON:  # carrying on keeps the step that runs
            if answering(state[side]):  # a defense cuts the running action short
                steps[side][-1].end_t, steps[side][-1].interrupted = state.t, True
            steps[side].append(_step(world, side, moved.body))
            if steps[side][-1].category == "attack":
                steps[side][-1].counter = state.t - defended[side] <= rules.counter_s
        # The last decision before the bell resolves strikes up to the next one, past the
        # bell too: those land after the bout and count for nothing.
        for who, ti in world.defended:
            if ti < seconds:
                defended[who] = ti
                stopped[who] += 1
        world.defended.clear()
        for attacker, ti, landed, cut, victim in world.events:
            if ti >= seconds:
                continue
            if steps[attacker][-1].category == "attack":
                steps[attacker][-1].hit_landed = landed
            if cut:  # the victim's action is cut; its forced reaction starts
                victim_step = steps[1 - attacker][-1]
                victim_step.end_t, victim_step.interrupted = ti, True
                steps[1 - attacker].append(_step(world, 1 - attacker, victim))
        state = child
        if progress is not None:
            progress(min(state.t, seconds))
    all_steps = [s for side in (0, 1) for s in steps[side] if s.start_t < seconds]
    for s in all_steps:
        s.end_t = min(s.end_t, seconds)
    track = _track(steps, seconds)
    bout = Bout(bout_id, seed, (styles[0].name, styles[1].name), seconds, all_steps, decisions,
                state, track, states, performers=performers, defenses=(stopped[0], stopped[1]),
                replies=planner.replies)
    bout.summary = _summary(bout)
    return bout


def _step(game: BoutGame, side: int, body: Body) -> Step:
    kind = game.kinds[side][body.label]
    return Step(SIDES[side], kind.label, kind.category, body.start, body.end, body.end,
                body.x0, body.z0, body.yaw0)


def _track(steps: dict[int, list[Step]], seconds: float, hz: float = 30.0) -> np.ndarray:
    """Both fighters' planned ground positions and headings at ``hz``."""
    t = np.arange(0.0, seconds, 1.0 / hz)
    cols = [t]
    for side in (0, 1):
        mine = steps[side]
        starts = np.array([s.start_t for s in mine])
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(mine) - 1)
        x, z, yaw = np.empty_like(t), np.empty_like(t), np.empty_like(t)
        for i, s in enumerate(mine):
            sel = k == i
            if not sel.any():
                continue
            nxt = mine[i + 1] if i + 1 < len(mine) else None
            # Each action runs linearly from its start pose to the next action's start pose.
            ex, ez, eyaw = (nxt.x, nxt.z, nxt.yaw) if nxt else (s.x, s.z, s.yaw)
            span = max((nxt.start_t if nxt else s.end_t) - s.start_t, 1e-9)
            f = np.clip((t[sel] - s.start_t) / span, 0.0, 1.0)
            x[sel], z[sel], yaw[sel] = s.x + (ex - s.x) * f, s.z + (ez - s.z) * f, \
                s.yaw + (eyaw - s.yaw) * f
        cols += [x, z, yaw]
    return np.stack(cols, axis=1)


def _summary(bout: Bout) -> dict[str, Any]:
    hits = {f: sum(1 for s in bout.steps if s.fighter == f and s.hit_landed) for f in SIDES}
    defenses = dict(zip(SIDES, bout.defenses, strict=True))
    counters = {f: sum(1 for s in bout.steps if s.fighter == f and s.counter) for f in SIDES}
    answers = dict.fromkeys(SIDES, 0)  # decisions that answered a strike mid-action
    for st, decision in zip(bout.states, bout.decisions, strict=True):
        answers[decision.fighter] += answering(st[SIDES.index(decision.fighter)])
    d = np.hypot(bout.track[:, 4] - bout.track[:, 1], bout.track[:, 5] - bout.track[:, 2])
    return {
        "bout_id": bout.bout_id, "seed": bout.seed, "styles": dict(zip(SIDES, bout.styles,
                                                                     strict=True)),
        "performers": dict(zip(SIDES, bout.performers, strict=True)),
        "seconds": bout.seconds, "hits": hits, "defenses": defenses, "counters": counters,
        "answer_decisions": answers,
        "attacks": {f: sum(1 for s in bout.steps if s.fighter == f and s.category == "attack")
                    for f in SIDES},
        "mean_distance_m": round(float(d.mean()), 4),
        "nodes": int(sum(x.nodes for x in bout.decisions)),
        "decisions": len(bout.decisions),
        "incomplete_decisions": int(sum(not x.complete for x in bout.decisions)),
        "search_s": round(float(sum(x.seconds for x in bout.decisions)), 4),
        # Foot skating of the stitched motion against its source takes (planner.export).
        **({"feet": bout.feet} if bout.feet else {}),
    }

