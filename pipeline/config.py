"""One typed configuration per stage, read from params.yaml before any work starts.

Every section of params.yaml becomes a frozen dataclass; a key the dataclass does not have,
a value of the wrong type or out of its range is a :class:`ConfigError` naming the file and
the key (``params.yaml: segment.threshold: expected a number > 0, found 'high'``). The
numbers live in params.yaml only: the dataclasses have no defaults but ``None`` for keys
that may be left out, so code and params.yaml cannot disagree.

``load_config(path)`` checks the whole file; stage functions take their section
(``load_config(path).interactions``) or, for convenience in tests, the section's mapping,
which goes through the same checks (:func:`as_section`).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar, Union

from pipeline.errors import RingsideError
from pipeline.params import DEFAULT_PARAMS, load_params
from pipeline.skeleton import CANONICAL_JOINTS

CATEGORIES = ("attack", "defense", "transition", "reaction", "idle")
Category = Literal["attack", "defense", "transition", "reaction", "idle"]
Limb = Literal["l_hand", "r_hand", "l_foot", "r_foot"]
T = TypeVar("T")


class ConfigError(RingsideError):
    """A params.yaml key that is unknown, missing, mistyped or out of range."""


def bounds(*, gt: float | None = None, ge: float | None = None, lt: float | None = None,
           le: float | None = None, optional: bool = False) -> Any:
    """A dataclass field whose number (or every number of a list) must lie in the range;
    ``optional``: the key may be left out (None)."""
    meta = {"gt": gt, "ge": ge, "lt": lt, "le": le}
    return field(default=None, metadata=meta) if optional else field(metadata=meta)


# ----------------------------------------------------------------------------- sections


@dataclass(frozen=True)
class DataConfig:
    raw: str
    interim: str
    labels: str
    jobs: int = bounds(ge=1, le=256)
    # Where batch work runs (pipeline/executor.py); a --scheduler address overrides it.
    backend: Literal["inline", "processes", "dask"]


@dataclass(frozen=True)
class IngestConfig:
    strict: bool


@dataclass(frozen=True)
class ActivityWeights:
    pose_weight: float = bounds(ge=0)
    root_weight: float = bounds(ge=0)
    yaw_weight: float = bounds(ge=0)
    pelvis_weight: float = bounds(ge=0)


@dataclass(frozen=True)
class StrikeEvidence:
    punch_speed: float = bounds(ge=0)   # statures/s: a wrist this fast ...
    reach: float = bounds(gt=0, le=1)   # ... reaching this share of the arm's length
    kick_speed: float = bounds(ge=0)    # statures/s: a toe this fast ...
    kick_height: float = bounds(ge=0)   # ... this high (statures) is a kick
    window_s: float = bounds(gt=0)      # a strike gets boundaries within this before and after


@dataclass(frozen=True)
class SegmentConfig:
    threshold: float = bounds(gt=0)
    rest_ratio: float = bounds(gt=0, le=1)
    min_rest_s: float = bounds(ge=0)
    min_segment_s: float = bounds(gt=0)
    max_segment_s: float = bounds(gt=0)
    smooth_s: float = bounds(ge=0)
    cut_ratio: float = bounds(ge=0, le=1)
    cut_min_speed: float = bounds(ge=0)
    cut_max_deviation: float = bounds(ge=0)
    activity: ActivityWeights
    strikes: StrikeEvidence

    def detector_params(self) -> dict[str, float]:
        """The keyword arguments of ``BoundaryDetector`` (all but ``fps``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name not in ("activity", "strikes")}


@dataclass(frozen=True)
class SuggestConfig:
    seed: int = bounds(ge=0)            # the synthetic repertoire's own seed
    takes: int = bounds(ge=1)
    seconds: float = bounds(gt=0)
    fps: float = bounds(gt=0)
    trees: int = bounds(ge=1)
    committee: bool
    prior: float = bounds(ge=0)         # the suggester's weight in propagated labels (0: none)
    unstruck: float = bounds(ge=0, le=1)  # attacks' weight in a segment holding no strike found
    struck: float = bounds(ge=0, le=1)    # other classes' weight in one holding a strike


@dataclass(frozen=True)
class LabelEvidence:
    opponent: bool                      # no defense or reaction where no opponent's strike lands
    answer_s: float = bounds(ge=0)      # an opponent's impact this close to a segment reaches it


@dataclass(frozen=True)
class ClusterConfig:
    # More classes than a capture has actions runs for minutes to no use: capped at 500.
    n_clusters: int | Literal["auto"] = bounds(ge=2, le=500)
    k_range: tuple[int, int] = bounds(ge=2, le=500)
    min_cluster_size: int = bounds(ge=1)
    pca_variance: float = bounds(gt=0, le=1)
    method: Literal["spectral", "kmeans"]
    affinity_neighbors: int = bounds(ge=1)
    samples: int = bounds(ge=2, le=100)
    seed: int = bounds(ge=0)
    propagation: Literal["spreading", "knn"]
    n_neighbors: int = bounds(ge=1)
    alpha: float = bounds(gt=0, lt=1)
    unknown_category: Category
    suggest: SuggestConfig
    evidence: LabelEvidence


@dataclass(frozen=True)
class Window:
    before_s: float = bounds(ge=0)
    after_s: float = bounds(ge=0)


@dataclass(frozen=True)
class InteractionsConfig:
    window: Window
    contact_m: float = bounds(gt=0)
    min_defense_confidence: float = bounds(ge=0, le=1)
    timing_bin_s: float = bounds(gt=0)
    timing_min_count: int = bounds(ge=1)
    plot_bin_s: float = bounds(gt=0)


@dataclass(frozen=True)
class GraphConfig:
    threshold: float = bounds(gt=0)
    neighbours: int = bounds(ge=1)
    velocity_weight: float = bounds(ge=0)
    min_gap_frames: int = bounds(ge=0)
    blend_s: float = bounds(ge=0)


@dataclass(frozen=True)
class MetricsConfig:
    boundary_margin_s: float = bounds(gt=0)
    seed_counts: tuple[int, ...] = bounds(ge=0)


@dataclass(frozen=True)
class Taxon:
    category: Category
    limb: Limb | None = None


@dataclass(frozen=True)
class Performer:
    scale: float = bounds(gt=0)


@dataclass(frozen=True)
class RangeM:
    min: float = bounds(gt=0)
    preferred: float = bounds(gt=0)
    max: float = bounds(gt=0)


@dataclass(frozen=True)
class ReachM:
    punch: float = bounds(gt=0)
    kick: float = bounds(gt=0)


@dataclass(frozen=True)
class Answer:
    """One defense's share of the answers to an attack and its delay (truncated normal);
    the answer ``none`` has a share only."""

    share: float = bounds(ge=0, le=1)
    delay_mean_s: float | None = bounds(ge=0, optional=True)
    delay_sd_s: float | None = bounds(gt=0, optional=True)
    delay_min_s: float | None = bounds(ge=0, optional=True)
    delay_max_s: float | None = bounds(gt=0, optional=True)


@dataclass(frozen=True)
class SynthConfig:
    """The generator's top-level numbers; ``offense_defense`` and ``body`` are checked by the
    generator itself (``pipeline.synth.generate.validate``)."""

    seed: int = bounds(ge=0)
    takes: int = bounds(ge=1, le=1000)
    seconds: float = bounds(gt=0, le=24 * 3600)
    fps: float = bounds(ge=1, le=1000)
    seed_labels_per_class: int = bounds(ge=0)
    performers: dict[Literal["A", "B"], Performer]
    duration_variation: float = bounds(ge=0, lt=1)
    amplitude_variation: float = bounds(ge=0, lt=1)
    min_segment_s: float = bounds(gt=0)
    guard_s: tuple[float, float] = bounds(gt=0)
    range_m: RangeM
    reach_m: ReachM
    max_step_in_m: float = bounds(ge=0)
    p_attack: float = bounds(ge=0, le=1)
    p_counter: float = bounds(ge=0, le=1)
    p_stagger: float = bounds(ge=0, le=1)
    heavy_attacks: tuple[str, ...]
    attack_weights: dict[str, float] = bounds(ge=0)
    transition_weights: dict[str, float] = bounds(ge=0)
    defense_lead_s: dict[str, float] = bounds(ge=0)
    offense_defense: dict[str, dict[str, Answer]]
    body: dict[str, Any]


@dataclass(frozen=True)
class Budget:
    nodes: int = bounds(ge=1)
    seconds: float = bounds(ge=0)
    # Main's planner (issue #16) adds these two; optional until both branches are merged.
    deepen: bool | None = None
    table_entries: int | None = bounds(ge=1, optional=True)
    hints: bool | None = None


@dataclass(frozen=True)
class StyleConfig:
    horizon_s: float = bounds(gt=0)
    range_m: float = bounds(gt=0)
    wl: float
    wf: float
    wc: float
    beam: tuple[int, ...] = bounds(ge=1)
    half_life_s: float | None = bounds(ge=0, le=60, optional=True)  # else planner's


@dataclass(frozen=True)
class PlannerConfig:
    """The planner section as written; ``planner.styles.load_rules`` / ``style`` turn it into
    the search's ``Rules`` and ``Style``."""

    min_separation_m: float = bounds(gt=0)
    max_turn_deg: float = bounds(ge=0, le=180)
    back_turn_deg: float = bounds(gt=0, le=180)
    land_threshold: float = bounds(gt=0, le=1)
    perception_s: float = bounds(ge=0, le=1)
    counter_s: float = bounds(gt=0, le=10)
    opponent_model: Literal["own", "theirs", "nested"]
    landing_model: Literal["threshold", "chance"]
    horizon_strikes: Literal["expected", "ignore"]
    half_life_s: float = bounds(ge=0, le=60)
    ring_m: float = bounds(ge=0)
    answer_from: tuple[Literal["idle", "transition", "defense"], ...]
    chance_band: tuple[float, float] = bounds(ge=0, le=1)
    reach_m: dict[Limb, float] = bounds(gt=0)
    reach_soft_m: float = bounds(gt=0)
    range_sd_m: float = bounds(gt=0)
    face_weight: float
    overlap_penalty: float
    duration_cost: float
    usage_cost: float
    damage: dict[str, float]
    default_damage: float
    reactions: dict[str, str]
    default_reaction: str
    budget: Budget
    styles: dict[str, StyleConfig]
    half_life_share: float | None = bounds(ge=0, le=10, optional=True)  # of the horizon
    first_at_ties: Literal["A", "B"] = "A"  # who decides first when both are due together
    # nested: the replies' search ends at its own horizon or, no later, at the decider's
    reply_horizon: Literal["own", "decider"] = "own"


@dataclass(frozen=True)
class BoutEntry:
    a: str
    b: str
    seed: int = bounds(ge=0)
    seconds: float | None = bounds(gt=0, optional=True)


@dataclass(frozen=True)
class BoutsConfig:
    seconds: float = bounds(gt=0, le=3600)
    html: bool
    list: dict[str, BoutEntry]


@dataclass(frozen=True)
class ExperimentsConfig:
    bouts: int = bounds(ge=1, le=10_000)
    seconds: float = bounds(gt=0, le=3600)
    seed: int = bounds(ge=0)
    matchups: dict[str, tuple[str, str]]
    # Whose actions the two fighters play: one performer's for both (A's, then B's) or crossed.
    performers: Literal["same", "crossed"] = "same"
    # Who decides first at ties: alternating every fourth bout, or always A or B.
    ties: Literal["alternate", "A", "B"] = "alternate"
    # The horizon curve: horizon_style at each horizon against horizon_against (at
    # horizon_against_s when given, its beam unchanged).
    horizons: tuple[float, ...] | None = bounds(gt=0, optional=True)
    horizon_style: str | None = None
    horizon_against: str | None = None
    horizon_against_s: float | None = bounds(gt=0, optional=True)


@dataclass(frozen=True)
class FeetConfig:
    """Foot contacts in the source takes and foot locking in the bouts (export.feet)."""

    lock: bool
    height_on_m: float = bounds(gt=0)
    height_off_m: float = bounds(gt=0)
    speed_on_mps: float = bounds(gt=0)
    speed_off_mps: float = bounds(gt=0)
    min_contact_s: float = bounds(ge=0)
    blend_s: float = bounds(ge=0)
    anchor: Literal["start", "mean"]
    max_extension: float = bounds(gt=0, le=1)
    swing_lift_m: float = bounds(ge=0)
    step_speed_mps: float = bounds(gt=0)
    merge_m: float = bounds(ge=0)
    floor_m: float = bounds(gt=0)


@dataclass(frozen=True)
class ExportConfig:
    feet: FeetConfig


@dataclass(frozen=True)
class CrowdScene:
    """The default crowd of the `crowd` DVC stage (the command's options say the same)."""

    fighters: int = bounds(ge=2, le=10_000)
    arena_m: tuple[float, float] = bounds(gt=0)
    styles: str
    seconds: float = bounds(gt=0, le=3600)
    seed: int = bounds(ge=0)
    show_pair: int = bounds(ge=0)


@dataclass(frozen=True)
class CrowdConfig:
    clearance_m: float = bounds(gt=0)
    area_m: float = bounds(gt=0)
    attempts: int = bounds(ge=1, le=100)
    scene: CrowdScene


@dataclass(frozen=True)
class Config:
    """Every section of params.yaml, checked; ``source`` is the file it came from and
    ``document`` the parsed YAML (for the generator and the planner, which take mappings)."""

    data: DataConfig
    ingest: IngestConfig
    skeletons: dict[str, dict[str, str]]
    segment: SegmentConfig
    cluster: ClusterConfig
    interactions: InteractionsConfig
    graph: GraphConfig
    metrics: MetricsConfig
    taxonomy: dict[str, Taxon]
    synth: SynthConfig
    planner: PlannerConfig
    bouts: BoutsConfig
    experiments: ExperimentsConfig
    export: ExportConfig
    crowd: CrowdConfig
    source: str = field(default="params.yaml", compare=False)
    document: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)


# ----------------------------------------------------------------------------- parsing


class _Where:
    """The file and the dotted key being read, for messages."""

    def __init__(self, source: str, key: str) -> None:
        self.source, self.key = source, key

    def child(self, name: object) -> _Where:
        return _Where(self.source, f"{self.key}.{name}" if self.key else str(name))

    def error(self, expected: str, found: object) -> ConfigError:
        shown = repr(found)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        return ConfigError(f"{self.source}: {self.key or '<top level>'}: expected {expected}, "
                           f"found {shown}")


def _range_text(meta: Mapping[str, Any]) -> str:
    parts = [f"{op} {meta[k]:g}" for k, op in (("gt", ">"), ("ge", ">="), ("lt", "<"),
                                               ("le", "<=")) if meta.get(k) is not None]
    return " and ".join(parts)


def _number(value: Any, kind: type, meta: Mapping[str, Any], where: _Where) -> float | int:
    rng = _range_text(meta)
    what = ("a whole number" if kind is int else "a number") + (f" {rng}" if rng else "")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(what, value)
    if kind is int and not isinstance(value, int):
        raise where.error(what, value)
    if not math.isfinite(value):
        raise where.error(what, value)
    for k, ok in (("gt", lambda b: value > b), ("ge", lambda b: value >= b),
                  ("lt", lambda b: value < b), ("le", lambda b: value <= b)):
        if meta.get(k) is not None and not ok(meta[k]):
            raise where.error(what, value)
    return kind(value)


def _describe(hint: Any) -> str:
    origin = typing.get_origin(hint)
    if origin is Literal:
        return "one of " + ", ".join(map(str, typing.get_args(hint)))
    if dataclasses.is_dataclass(hint):
        return "a mapping with " + ", ".join(f.name for f in dataclasses.fields(hint))
    return {float: "a number", int: "a whole number", str: "a text", bool: "true or false"}.get(
        hint, str(hint))


def _parse(hint: Any, value: Any, meta: Mapping[str, Any], where: _Where) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if hint is Any:
        return value
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return _parse(option, value, meta, where)
            except ConfigError as exc:
                errors.append(exc)
        if len(options) == 1:
            raise errors[0]
        rng = _range_text(meta)
        raise where.error(" or ".join(_describe(o) + (f" {rng}" if o in (int, float) and rng
                                                      else "") for o in options), value)
    if origin is Literal:
        if value not in args or isinstance(value, bool):
            raise where.error(_describe(hint), value)
        return value
    if hint in (float, int):
        return _number(value, hint, meta, where)
    if hint is bool:
        if not isinstance(value, bool):
            raise where.error("true or false", value)
        return value
    if hint is str:
        if not isinstance(value, str) or not value.strip():
            raise where.error("a non-empty text", value)
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise where.error(f"a list of {_describe(args[0])}s", value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_parse(args[0], v, meta, where.child(k)) for k, v in enumerate(value))
        if len(value) != len(args):
            raise where.error(f"a list of {len(args)} {_describe(args[0])}s", value)
        return tuple(_parse(a, v, meta, where.child(k))
                     for k, (a, v) in enumerate(zip(args, value, strict=True)))
    if origin in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise where.error("a mapping", value)
        key_hint, value_hint = args
        return {_parse(key_hint, k, {}, where.child(k)) if key_hint is not str else str(k):
                _parse(value_hint, v, meta, where.child(k)) for k, v in value.items()}
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, where)
    raise TypeError(f"config: no parser for {hint!r}")  # a bug in a dataclass above


def _build(cls: type[T], value: Any, where: _Where) -> T:
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    if not isinstance(value, Mapping):
        raise where.error(_describe(cls), value)
    unknown = [str(k) for k in value if k not in fields]
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(key, list(fields), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"{where.source}: {where.child(key).key}: unknown key{hint}; "
                          f"expected {', '.join(fields)}")
    hints = typing.get_type_hints(cls)
    out = {}
    for name, f in fields.items():
        optional = f.default is None
        if name not in value:
            if optional:
                out[name] = None
                continue
            raise ConfigError(f"{where.source}: {where.child(name).key}: missing; params.yaml "
                              f"must give every key ({_describe(hints[name])})")
        out[name] = _parse(hints[name], value[name], f.metadata, where.child(name))
    return cls(**out)


_SECTIONS = {f.name: f for f in dataclasses.fields(Config) if f.name not in ("source", "document")}


def _check_cross_references(cfg: Config, source: str) -> None:
    """Names one section uses that another defines: styles of bouts and matchups, joint maps."""
    styles = cfg.planner.styles
    for bout_id, entry in cfg.bouts.list.items():
        for side in ("a", "b"):
            if getattr(entry, side) not in styles:
                raise ConfigError(f"{source}: bouts.list.{bout_id}.{side}: expected one of the "
                                  f"styles {', '.join(styles)}, found {getattr(entry, side)!r}")
    for name, pair in cfg.experiments.matchups.items():
        for k, s in enumerate(pair):
            if s not in styles:
                raise ConfigError(f"{source}: experiments.matchups.{name}.{k}: expected one of "
                                  f"the styles {', '.join(styles)}, found {s!r}")
    ex = cfg.experiments
    if ex.horizons:
        for key in ("horizon_style", "horizon_against"):
            if getattr(ex, key) not in styles:
                raise ConfigError(f"{source}: experiments.{key}: expected one of the styles "
                                  f"{', '.join(styles)}, found {getattr(ex, key)!r}")
    for rig, joint_map in cfg.skeletons.items():
        for joint in joint_map:
            if joint not in CANONICAL_JOINTS:
                raise ConfigError(f"{source}: skeletons.{rig}.{joint}: unknown canonical joint; "
                                  f"expected one of {', '.join(CANONICAL_JOINTS)}")
    for attack, answers in cfg.synth.offense_defense.items():
        total = sum(a.share for a in answers.values())
        if abs(total - 1.0) > 1e-6:
            raise ConfigError(f"{source}: synth.offense_defense.{attack}: expected shares "
                              f"summing to 1, found {total:.3f}")
        for defense, answer in answers.items():
            absent = [f.name for f in dataclasses.fields(answer)
                      if getattr(answer, f.name) is None]
            if defense != "none" and absent:
                raise ConfigError(f"{source}: synth.offense_defense.{attack}.{defense}: missing "
                                  f"{', '.join(absent)} (every defense needs its delay)")
    lo, hi = cfg.cluster.k_range
    if lo > hi:
        raise ConfigError(f"{source}: cluster.k_range: expected [low, high] with low <= high, "
                          f"found {[lo, hi]}")


def config_from_document(doc: Mapping[str, Any], source: str = "params.yaml") -> Config:
    """The checked configuration of a parsed params document (``source`` names it)."""
    root = _Where(source, "")
    if not isinstance(doc, Mapping):
        raise root.error("a mapping of stage sections", doc)
    unknown = [str(k) for k in doc if k not in _SECTIONS]
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(key, list(_SECTIONS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"{source}: {key}: unknown section{hint}; expected "
                          f"{', '.join(_SECTIONS)}")
    missing = [k for k in _SECTIONS if k not in doc]
    if missing:
        raise ConfigError(f"{source}: section(s) {', '.join(missing)} missing; every stage reads "
                          f"its numbers from params.yaml")
    hints = typing.get_type_hints(Config)
    values = {name: _parse(hints[name], doc[name], f.metadata, root.child(name))
              for name, f in _SECTIONS.items()}
    cfg = Config(**values, source=source, document=doc)
    _check_cross_references(cfg, source)
    return cfg


def load_config(path: Path | str | None = None) -> Config:
    """params.yaml at ``path`` (default ./params.yaml), checked whole; a missing file is an
    error, so a mistyped ``--params`` never falls back to another file."""
    p = Path(path) if path is not None else DEFAULT_PARAMS
    if not p.is_file():
        raise ConfigError(f"{p}: params file not found (every stage reads its numbers there; "
                          f"run from the repository root or pass --params)")
    return config_from_document(load_params(p), str(p))


def as_section(cls: type[T], cfg: T | Mapping[str, Any], name: str) -> T:
    """``cfg`` if it is already a ``cls``, else the mapping of section ``name`` checked."""
    if isinstance(cfg, cls):
        return cfg
    return _build(cls, cfg, _Where("params", name))


def as_taxonomy(taxonomy: Mapping[str, Taxon] | Mapping[str, Mapping[str, Any]]
                ) -> dict[str, Taxon]:
    """The taxonomy as ``Taxon`` entries (a params mapping is checked like load_config does)."""
    if all(isinstance(v, Taxon) for v in taxonomy.values()):
        return dict(taxonomy)  # type: ignore[arg-type]
    return _parse(dict[str, Taxon], taxonomy, {}, _Where("params", "taxonomy"))


def check_section(name: str, values: Mapping[str, Any], source: str) -> None:
    """Check one section as amended on the command line (``source`` names both)."""
    hints = typing.get_type_hints(Config)
    _parse(hints[name], values, _SECTIONS[name].metadata, _Where(source, name))
