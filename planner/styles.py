"""Fighting styles and the planner's rules, read from params.yaml's ``planner`` section.

A style is what a fighter wants (preferred range and the weights of the objective
``S = wl*F_loc + wf*F_fight + wc*F_control``), how far ahead it looks (``horizon_s``) and how
wide (``beam``: the moves kept at each decision ahead, ply by ply, best immediate effect first;
the last width holds after). A short horizon can afford a wide search, a long one a narrow one
in the same time per decision.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pipeline.errors import RingsideError


class StyleError(RingsideError):
    """A style or planner rule params.yaml does not define properly; the message names it."""


@dataclass(frozen=True)
class Style:
    name: str
    horizon_s: float
    range_m: float  # preferred pelvis-to-pelvis distance
    wl: float
    wf: float
    wc: float
    beam: tuple[int, ...] = (4, 3, 2)
    # How far ahead this fighter trusts its own line: its own half-life (s), else this share
    # of its horizon (planner.half_life_share, when > 0), else planner.half_life_s.
    half_life_s: float | None = None
    half_life_share: float = 0.0

    def half_life(self, rules: Rules) -> float:
        """The half-life this style's searches weigh the future with."""
        if self.half_life_s is not None:
            return self.half_life_s
        return self.half_life_share * self.horizon_s if self.half_life_share > 0 \
            else rules.half_life_s


@dataclass(frozen=True)
class Rules:
    """The planner's model of a bout: geometry, damage and pruning thresholds."""

    min_separation_m: float
    max_turn_rad: float
    back_turn_rad: float
    land_threshold: float
    reach_m: dict[str, float]
    reach_soft_m: float
    range_sd_m: float
    face_weight: float
    overlap_penalty: float
    duration_cost: float
    usage_cost: float
    damage: dict[str, float]
    default_damage: float
    reactions: dict[str, str]
    default_reaction: str
    budget_s: float
    budget_nodes: int
    table_entries: int  # the compiled engine's transposition table (rounded up to 2**k)
    perception_s: float  # a strike's launch to the defender's answer decision
    counter_s: float  # an attack this soon after its fighter's successful defense: a counter
    # How the decider models its opponent's search: "own" (its own beam at every decision),
    # "theirs" (the opponent's beam at the opponent's decisions) or "nested" (against an
    # opponent who looks less far ahead, at each of its decisions the one move its own
    # search, horizon and beam, would choose); the decider's horizon ends every line.
    opponent_model: str
    landing_model: str  # "threshold" or "chance" (chance nodes inside chance_band)
    chance_band: tuple[float, float]
    deepen: bool = True  # iterative deepening under the node budget (always under a time limit)
    hints: bool = True  # a bout's decisions try the previous decision's best moves first
    # A strike launched but not resolved when a line reaches the horizon: "expected" (its
    # expected effect is added to the leaf, as resolving it would) or "ignore".
    horizon_strikes: str = "ignore"
    # What happens t seconds after the searched decision counts 0.5 ** (t / half_life_s)
    # (0: everything counts in full). The world draws outcomes and the opponent is not the
    # model's, so the far end of a long line is the least sure of it.
    half_life_s: float = 0.0
    # The ring: a fighter's pelvis ending an action further than ring_m from its centre (the
    # midpoint of the start) costs F_loc as an overlap of the bodies would (0: no ring).
    ring_m: float = 0.0
    # The categories whose action a fighter may cut short to answer a strike (its answer
    # decision, perception_s after the launch).
    answer_from: tuple[str, ...] = ("idle", "transition")
    # Who decides first when both fighters decide at one instant (the bell, two actions
    # ending together), and whose strike resolves first when two land together. The second
    # decider sees the first's choice, an edge: the experiments alternate it.
    first_at_ties: str = "A"
    # opponent_model nested: where the opponent's search that the decider plays out in its
    # head ends: "own" (the opponent's whole horizon, past the decider's where it reaches
    # further) or "decider" (no later than the decider's own horizon: nothing in its head
    # looks further ahead than it does).
    reply_horizon: str = "own"


_STYLE_FIELDS = ("horizon_s", "range_m", "wl", "wf", "wc")  # and beam


def _number(where: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise StyleError(f"{where} must be a number, got {value!r}")
    if positive and value <= 0:
        raise StyleError(f"{where} must be > 0, got {value!r}")
    return float(value)


OPPONENT_MODELS = ("own", "theirs", "nested")
LANDING_MODELS = ("threshold", "chance")
HORIZON_STRIKES = ("expected", "ignore")
REPLY_HORIZONS = ("own", "decider")
TIE_SIDES = ("A", "B")
ANSWER_FROM = ("idle", "transition", "defense")  # categories an answer may cut short


def _band(value: Any) -> tuple[float, float]:
    if (not isinstance(value, list | tuple) or len(value) != 2
            or not 0 <= _number("planner.chance_band", value[0]) <= value[1] <= 1):
        raise StyleError(f"params.yaml: planner.chance_band must be [low, high] with "
                         f"0 <= low <= high <= 1, got {value!r}")
    return float(value[0]), float(value[1])


def _choice(where: str, value: Any, options: tuple[str, ...]) -> str:
    if value not in options:
        raise StyleError(f"params.yaml: {where} must be one of {', '.join(options)}, "
                         f"got {value!r}")
    return str(value)


def _categories(where: str, value: Any) -> tuple[str, ...]:
    if not isinstance(value, list | tuple) or any(v not in ANSWER_FROM for v in value):
        raise StyleError(f"params.yaml: {where} must be a list of {', '.join(ANSWER_FROM)}, "
                         f"got {value!r}")
    return tuple(str(v) for v in value)


def _flag(where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise StyleError(f"params.yaml: {where} must be true or false, got {value!r}")
    return value


def _widths(where: str, value: Any) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value]
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in value)):
        raise StyleError(f"{where} must be a list of widths >= 1 (one per "
                         f"decision ahead), got {value!r}")
    return tuple(value)


def load_styles(cfg: Mapping[str, Any]) -> dict[str, Style]:
    """Every style of ``planner.styles``, checked field by field."""
    styles = cfg.get("styles")
    if not isinstance(styles, Mapping) or not styles:
        raise StyleError("planner.styles must map style names to their fields")
    share = _number("planner.half_life_share", cfg.get("half_life_share", 0.0))
    if share < 0:
        raise StyleError(f"planner.half_life_share must be >= 0, got {share!r}")
    out = {}
    for name, fields in styles.items():
        if not isinstance(fields, Mapping):
            raise StyleError(f"planner.styles.{name} must be a mapping")
        missing = [f for f in (*_STYLE_FIELDS, "beam") if f not in fields]
        if missing:
            raise StyleError(f"planner.styles.{name} lacks {', '.join(missing)}")
        vals = {f: _number(f"planner.styles.{name}.{f}", fields[f],
                           positive=f in ("horizon_s", "range_m")) for f in _STYLE_FIELDS}
        out[str(name)] = Style(name=str(name), **vals,
                               beam=_widths(f"planner.styles.{name}.beam", fields.get("beam")),
                               half_life_s=_own_half_life(name, fields),
                               half_life_share=share)
    return out


def _own_half_life(name: str, fields: Mapping[str, Any]) -> float | None:
    if "half_life_s" not in fields:
        return None
    value = _number(f"planner.styles.{name}.half_life_s", fields["half_life_s"])
    if value < 0:
        raise StyleError(f"planner.styles.{name}.half_life_s must be >= 0, got {value!r}")
    return value


def style(cfg: Mapping[str, Any], name: str) -> Style:
    styles = load_styles(cfg)
    if name not in styles:
        raise StyleError(f"unknown style {name!r}; planner.styles has "
                         f"{', '.join(sorted(styles))}")
    return styles[name]


def load_rules(cfg: Mapping[str, Any]) -> Rules:
    def num(key: str, positive: bool = False) -> float:
        if key not in cfg:
            raise StyleError(f"planner.{key} is missing")
        return _number(f"planner.{key}", cfg[key], positive=positive)

    def table(key: str) -> dict[str, Any]:
        value = cfg.get(key)
        if not isinstance(value, Mapping):
            raise StyleError(f"planner.{key} must be a mapping")
        return dict(value)

    budget = table("budget")
    return Rules(
        min_separation_m=num("min_separation_m", True),
        max_turn_rad=math.radians(num("max_turn_deg")),
        back_turn_rad=math.radians(num("back_turn_deg", True)),
        land_threshold=num("land_threshold", True),
        reach_m={str(k): _number(f"planner.reach_m.{k}", v, positive=True)
                 for k, v in table("reach_m").items()},
        reach_soft_m=num("reach_soft_m", True),
        range_sd_m=num("range_sd_m", True),
        face_weight=num("face_weight"),
        overlap_penalty=num("overlap_penalty"),
        duration_cost=num("duration_cost"),
        usage_cost=num("usage_cost"),
        damage={str(k): _number(f"planner.damage.{k}", v) for k, v in table("damage").items()},
        default_damage=num("default_damage"),
        reactions={str(k): str(v) for k, v in table("reactions").items()},
        default_reaction=str(cfg.get("default_reaction", "head_hit")),
        budget_s=_number("planner.budget.seconds", budget.get("seconds", 0)) or math.inf,
        budget_nodes=int(_number("planner.budget.nodes", budget.get("nodes"), positive=True)),
        table_entries=int(_number("planner.budget.table_entries", budget.get("table_entries"),
                                  positive=True)),
        perception_s=num("perception_s"),
        counter_s=num("counter_s", True),
        opponent_model=_choice("planner.opponent_model", cfg.get("opponent_model", "own"),
                               OPPONENT_MODELS),
        landing_model=_choice("planner.landing_model", cfg.get("landing_model", "threshold"),
                              LANDING_MODELS),
        chance_band=_band(cfg.get("chance_band", [0.0, 1.0])),
        deepen=_flag("planner.budget.deepen", budget.get("deepen", True)),
        hints=_flag("planner.budget.hints", budget.get("hints", True)),
        horizon_strikes=_choice("planner.horizon_strikes", cfg.get("horizon_strikes", "ignore"),
                                HORIZON_STRIKES),
        half_life_s=_number("planner.half_life_s", cfg.get("half_life_s", 0.0)),
        ring_m=_number("planner.ring_m", cfg.get("ring_m", 0.0)),
        answer_from=_categories("planner.answer_from",
                                cfg.get("answer_from", ["idle", "transition"])),
        first_at_ties=_choice("planner.first_at_ties", cfg.get("first_at_ties", "A"), TIE_SIDES),
        reply_horizon=_choice("planner.reply_horizon", cfg.get("reply_horizon", "own"),
                              REPLY_HORIZONS),
    )
