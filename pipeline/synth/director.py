"""The bout director: an action-level timeline for both fighters, with attacks answered.

Each fighter decides whenever its current action ends. An attack draws the defender's
answer from the configured offense/defense table and a delay from that pair's distribution;
the defense cuts what the defender was doing. A defense that starts too late (or none) lets
the strike land: the defender's action is cut at impact by a reaction. Successful defenses
may be followed by a counter-attack. Footwork keeps the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats

from pipeline.synth.repertoire import ATTACKS, REPERTOIRE, ActionSpec


def min_jerk(tau: np.ndarray | float) -> np.ndarray | float:
    """Minimum-jerk profile 0 -> 1 on [0, 1]: zero velocity and acceleration at both ends."""
    t = np.clip(tau, 0.0, 1.0)
    return t * t * t * (10 - 15 * t + 6 * t * t)


@dataclass
class Segment:
    fighter: str
    spec: ActionSpec
    start: float
    end: float
    planned: float  # the planned duration; a cut segment keeps its trajectory until the cut
    c0: np.ndarray  # body centre (x, z) at the start
    disp: np.ndarray  # planned world displacement of the body centre
    amp: float = 1.0  # amplitude variation of the keyframes
    impact_t: float | None = None
    aim: dict[str, Any] = field(default_factory=dict)  # how a strike aims (see director)
    segment_id: int = -1
    move_end: float = 1.0  # share of the planned duration by which the displacement is done

    @property
    def label(self) -> str:
        return self.spec.label

    @property
    def category(self) -> str:
        return self.spec.category

    def centre_at(self, t: float) -> np.ndarray:
        return self.c0 + float(min_jerk((t - self.start) / (self.planned * self.move_end))) \
            * self.disp


@dataclass
class Response:
    """One attack's answer as the capture shows it, and what the generator drew."""

    attack: Segment
    defense: Segment | None
    delay_s: float | None
    outcome: str
    sampled_defense: str | None = None  # drawn from the table ('none' -> None)
    sampled_delay_s: float | None = None


class Director:
    """Schedules one take. ``cfg`` is the ``synth`` section of params.yaml."""

    def __init__(self, cfg: dict[str, Any], rng: np.random.Generator, seconds: float,
                 start_distance: float) -> None:
        self.cfg = cfg
        self.rng = rng
        self.seconds = seconds
        self.segments: dict[str, list[Segment]] = {"A": [], "B": []}
        self.responses: list[Response] = []
        self.counter_ready = {"A": False, "B": False}
        self.start_centre = {"A": np.array([0.0, 0.0]),
                             "B": np.array([0.0, float(start_distance)])}
        self.ranges = cfg["range_m"]

    # -- geometry
    def centre(self, f: str, t: float) -> np.ndarray:
        segs = self.segments[f]
        for seg in reversed(segs):
            if seg.start <= t:
                return seg.centre_at(t)
        return self.start_centre[f]

    def heading(self, f: str, t: float) -> float:
        o = "B" if f == "A" else "A"
        d = self.centre(o, t) - self.centre(f, t)
        return math.atan2(d[0], d[1])

    def distance(self, t: float) -> float:
        return float(np.linalg.norm(self.centre("A", t) - self.centre("B", t)))

    def distance_after(self, o: str, f: str, t: float) -> float:
        """Distance once ``o``'s current action has played out, ``f`` standing still."""
        seg = self.current(o, t)
        there = seg.centre_at(seg.start + seg.planned) if seg is not None else self.centre(o, t)
        return float(np.linalg.norm(there - self.centre(f, t)))

    def world_disp(self, f: str, t: float, move: tuple[float, float]) -> np.ndarray:
        psi = self.heading(f, t)
        lateral, forward = move
        return np.array([forward * math.sin(psi) + lateral * math.cos(psi),
                         forward * math.cos(psi) - lateral * math.sin(psi)])

    # -- timeline
    def free_at(self, f: str) -> float:
        segs = self.segments[f]
        return segs[-1].end if segs else 0.0

    def current(self, f: str, t: float) -> Segment | None:
        for seg in reversed(self.segments[f]):
            if seg.start <= t < seg.end:
                return seg
        return None

    def _duration(self, spec: ActionSpec) -> float:
        v = self.cfg["duration_variation"]
        return spec.duration_s * float(self.rng.uniform(1 - v, 1 + v))

    def add(self, f: str, label: str, t: float, move_scale: float = 1.0,
            duration: float | None = None, move: tuple[float, float] | None = None) -> Segment:
        spec = REPERTOIRE[label]
        dur = duration if duration is not None else self._duration(spec)
        m = spec.move if move is None else move
        disp = self.world_disp(f, t, (m[0] * move_scale, m[1] * move_scale))
        v = self.cfg["amplitude_variation"]
        seg = Segment(f, spec, t, t + dur, dur, self.centre(f, t), disp,
                      amp=float(self.rng.uniform(1 - v, 1 + v)))
        if spec.impact is not None:
            seg.impact_t = t + spec.impact * dur
            seg.move_end = spec.impact  # a strike's step-in is complete when it lands
        self.segments[f].append(seg)
        return seg

    def cut_for(self, f: str, t: float) -> None:
        """Make room for an action of ``f`` starting at ``t``: cut the action running then, or
        fill the gap until ``t`` (a very short gap extends the last action instead)."""
        segs = self.segments[f]
        if not segs:
            self.add(f, "guard", 0.0, duration=t)
            return
        last = segs[-1]
        if last.end > t:
            last.end = t
        elif t - last.end < self.cfg["min_segment_s"]:
            last.end = t
        else:
            self.add(f, "guard", last.end, duration=t - last.end)

    # -- decisions
    def run(self) -> None:
        while True:
            f = min(("A", "B"), key=lambda k: (self.free_at(k), k))
            t = self.free_at(f)
            if t >= self.seconds:
                break
            self.decide(f, t)
        for segs in self.segments.values():
            segs[-1].end = min(segs[-1].end, self.seconds)
            while segs and segs[-1].start >= self.seconds:
                segs.pop()

    def decide(self, f: str, t: float) -> None:
        o = "B" if f == "A" else "A"
        cfg, rng = self.cfg, self.rng
        dist = self.distance(t)
        lo, preferred, hi = self.ranges["min"], self.ranges["preferred"], self.ranges["max"]
        opp = self.current(o, t)
        opp_busy = opp is not None and opp.category in ("attack", "defense", "reaction")
        opp_settled = opp is None or (t - opp.start >= cfg["min_segment_s"] + 0.05)
        can_attack = not opp_busy and opp_settled and dist <= hi
        if can_attack and self.counter_ready[f] and rng.random() < cfg["p_counter"]:
            self.counter_ready[f] = False
            self.attack(f, o, t, self.pick_attack(dist))
            return
        self.counter_ready[f] = False
        # Footwork answers the distance the opponent's current action is heading for, so that
        # both fighters do not correct the same gap at once.
        ahead = self.distance_after(o, f, t)
        step = REPERTOIRE["step_forward"].move[1]
        if ahead > hi:
            self.add(f, "step_forward", t, move_scale=float(np.clip((ahead - preferred) / step,
                                                                    0.5, 1.4)))
            return
        if ahead < lo:
            self.add(f, "step_backward", t, move_scale=float(np.clip((preferred - ahead) / step,
                                                                     0.5, 1.2)))
            return
        if can_attack and rng.random() < cfg["p_attack"]:
            self.attack(f, o, t, self.pick_attack(dist))
            return
        weights = cfg["transition_weights"]
        labels = list(weights)
        p = np.array([weights[k] for k in labels], dtype=float)
        label = labels[int(rng.choice(len(labels), p=p / p.sum()))]
        if label == "guard":
            self.add(f, "guard", t, duration=float(rng.uniform(*cfg["guard_s"])))
        elif label == "circle":
            side = 1.0 if rng.random() < 0.5 else -1.0
            self.add(f, "circle", t, move=(side * REPERTOIRE["circle"].move[0], 0.0))
        else:
            self.add(f, label, t)

    def pick_attack(self, dist: float) -> str:
        weights = self.cfg["attack_weights"]
        labels = [a for a in ATTACKS if a in weights]
        p = np.array([weights[a] for a in labels], dtype=float)
        return labels[int(self.rng.choice(len(labels), p=p / p.sum()))]

    def attack(self, f: str, o: str, t: float, label: str) -> None:
        cfg, rng = self.cfg, self.rng
        spec = REPERTOIRE[label]
        reach = cfg["reach_m"]["kick" if spec.limb in ("l_foot", "r_foot") else "punch"]
        dist = self.distance(t)
        # Close the distance during the strike so that it can reach; the displacement is
        # part of the action, as a boxer steps into a cross.
        extra = float(np.clip(dist - reach, 0.0, cfg["max_step_in_m"]))
        forward = spec.move[1] + extra
        seg = self.add(f, label, t, move=(spec.move[0], forward))
        assert seg.impact_t is not None
        table = cfg["offense_defense"][label]
        names = list(table)
        shares = np.array([table[n]["share"] for n in names], dtype=float)
        choice = names[int(rng.choice(len(names), p=shares / shares.sum()))]
        impact_in = seg.impact_t - t
        # Thrown from too far, a strike cannot land whatever the defender does.
        out_of_reach = dist - reach > cfg["max_step_in_m"]
        if choice == "none":
            if out_of_reach:
                seg.aim = {"mode": "seen", "seen_t": t, "deflect": None}
                self.responses.append(Response(seg, None, None, "no_response"))
            else:
                self.land(seg, o, None, None)
            return
        pair = table[choice]
        d = float(delay_distribution(pair).rvs(random_state=rng))
        late = d > impact_in - cfg["defense_lead_s"][choice] and not out_of_reach
        if late and impact_in - d < cfg["min_segment_s"]:
            # Begun too late to be seen before the strike lands: the capture shows no answer.
            self.land(seg, o, None, None, sampled=(choice, d))
            return
        self.cut_for(o, t + d)
        defense = self.add(o, choice, t + d)
        if late:
            self.land(seg, o, defense, d, sampled=(choice, d))
        else:
            seg.aim = {"mode": "seen", "seen_t": t + d, "deflect": choice}
            self.responses.append(Response(seg, defense, d, "avoided", choice, d))
            self.counter_ready[o] = True

    def land(self, seg: Segment, o: str, defense: Segment | None, delay: float | None,
             sampled: tuple[str, float] | None = None) -> None:
        """The strike lands: the defender's action is cut at impact by a reaction."""
        assert seg.impact_t is not None
        seg.aim = {"mode": "track"}
        self.cut_for(o, seg.impact_t)
        heavy = seg.label in self.cfg["heavy_attacks"] and self.rng.random() < self.cfg["p_stagger"]
        reaction = "stagger" if heavy else ("head_hit" if seg.spec.target == "head" else "body_hit")
        self.add(o, reaction, seg.impact_t)
        self.responses.append(Response(seg, defense, delay, "hit",
                                       *(sampled if sampled is not None else (None, None))))


def delay_distribution(pair: dict[str, float]) -> Any:
    """The configured delay distribution of one attack/defense pair: a truncated normal."""
    mean, sd = float(pair["delay_mean_s"]), float(pair["delay_sd_s"])
    lo, hi = float(pair["delay_min_s"]), float(pair["delay_max_s"])
    return stats.truncnorm((lo - mean) / sd, (hi - mean) / sd, loc=mean, scale=sd)
