"""The bout game as fixed-size arrays, for the compiled engine (planner.kernel).

A state is one float64 row: the score, then each fighter's 14 numbers (the fields of
``planner.game.Body`` but usage) and each fighter's usage count per label. Labels, hits and
defenses are small integers, exact in a float64, so one row is the whole state and a state
stack is a 2-D array. ``PackedGame`` holds what ``BoutGame`` knows, as arrays indexed by side
and label.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.game import Body, BoutGame, State
from planner.kernel import (
    BODY,
    BODY_WIDTH,
    DEFENSES,
    HITS,
    LABEL,
    N_KIND,
    SCORE,
    START,
    USAGE,
)


@dataclass(frozen=True)
class PackedGame:
    """``BoutGame``'s tables as arrays (n labels, up to m successors per label)."""

    labels: tuple[str, ...]
    kind: np.ndarray  # (2, n, kernel.N_KIND) float64
    successors: np.ndarray  # (2, n, m) int64 label indices, in label order
    n_successors: np.ndarray  # (2, n) int64
    move: np.ndarray  # (2, n, m, 8) float64
    any_strike: np.ndarray  # (2, n) bool: some successor is a strike
    answer: np.ndarray  # (n, n) success of defense (col) against strike (row)
    latest: np.ndarray  # (n, n) latest start of that defense that worked
    reaction: np.ndarray  # (2, n) int64: the reaction a strike of this label forces
    style: np.ndarray  # (2, 6) float64
    beam: np.ndarray  # (2, b) int64, padded with the last width
    rules: np.ndarray  # (22,) float64; the horizon's end, t0 and the half-life set per search

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tables in the order planner.kernel reads them (``g``)."""
        return (self.kind, self.successors, self.n_successors, self.move, self.any_strike,
                self.answer, self.latest, self.reaction, self.style, self.beam, self.rules)

    @property
    def width(self) -> int:
        """Length of a state row."""
        return USAGE + 2 * len(self.labels)


def pack_game(game: BoutGame) -> PackedGame:
    """The arrays of ``game`` (its styles, rules, library and action graph)."""
    n = len(game.labels)
    m = max(len(nxt) for side in (0, 1) for nxt in game.choices[side].values())
    kind = np.zeros((2, n, N_KIND))
    succ = np.full((2, n, m), -1, dtype=np.int64)
    n_succ = np.zeros((2, n), dtype=np.int64)
    move = np.zeros((2, n, m, 8))
    any_strike = np.zeros((2, n), dtype=bool)
    reaction = np.zeros((2, n), dtype=np.int64)
    for side in (0, 1):
        for i, k in game.kinds[side].items():
            kind[side, i] = (k.duration, k.dx, k.dz, k.dyaw, k.impact, k.reach, k.damage,
                             k.category == "reaction", k.category == "attack",
                             game._defense[side][i], game._alertable[side][i], k.share)
        for cur, ch in game._table[side].items():
            j = len(ch.labels)
            succ[side, cur, :j] = ch.labels
            n_succ[side, cur] = j
            move[side, cur, :j] = np.stack([ch.bridge, ch.duration, ch.dx, ch.dz, ch.dyaw,
                                            ch.impact, ch.reach, ch.damage], axis=1)
            any_strike[side, cur] = ch.any_attack
        for attack, r in game.reaction[side].items():
            reaction[side, attack] = r
    depth = max(len(st.beam) for st in game.styles)
    beam = np.array([list(st.beam) + [st.beam[-1]] * (depth - len(st.beam))
                     for st in game.styles], dtype=np.int64)
    style = np.array([[st.horizon_s, st.range_m, st.wl, st.wf, st.wc, st.half_life(game.rules)]
                      for st in game.styles])
    r = game.rules
    rules = np.array([r.min_separation_m, r.min_separation_m ** 2, r.max_turn_rad,
                      game._cos_back, r.land_threshold, r.reach_soft_m, r.range_sd_m,
                      r.face_weight, r.overlap_penalty, r.duration_cost, r.usage_cost,
                      r.perception_s, float(r.opponent_model == "theirs"),
                      float(r.landing_model == "chance"), *r.chance_band,
                      float(r.horizon_strikes == "expected"), np.inf, 0.0, r.half_life_s,
                      r.ring_m, float(game.first), float(r.reply_horizon == "decider")])
    return PackedGame(tuple(game.labels), kind, succ, n_succ, move, any_strike,
                      game._answer.copy(), game._latest.copy(), reaction, style, beam, rules)


def pack_state(state: State, n_labels: int) -> np.ndarray:
    """One row holding ``state``."""
    row = np.empty(USAGE + 2 * n_labels)
    row[SCORE] = state.score
    for side, body in enumerate((state.a, state.b)):
        at = BODY + BODY_WIDTH * side
        row[at:at + BODY_WIDTH] = body[:BODY_WIDTH]
        row[USAGE + n_labels * side:USAGE + n_labels * (side + 1)] = body.usage
    return row


def unpack_state(row: np.ndarray, n_labels: int) -> State:
    """The ``State`` a row holds (the inverse of ``pack_state``)."""
    bodies = []
    for side in (0, 1):
        at = BODY + BODY_WIDTH * side
        v = row[at:at + BODY_WIDTH].tolist()
        usage = tuple(int(u) for u in row[USAGE + n_labels * side:USAGE + n_labels * (side + 1)])
        bodies.append(Body(int(v[LABEL]), *v[START:HITS], int(v[HITS]), int(v[DEFENSES]),
                           usage))
    return State(bodies[0], bodies[1], float(row[SCORE]))

