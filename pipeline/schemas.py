"""One explicit pyarrow schema per table, with ``schema_version`` in its metadata.

Times are seconds, lengths metres, angles degrees, frames 0-based.
"""

from __future__ import annotations

import pandas as pd  # noqa: F401  (type of table_from_frame)
import pyarrow as pa

from pipeline.skeleton import CANONICAL_JOINTS

SCHEMA_VERSION = "1"

FRAMES_SCHEMA = pa.schema(
    [
        pa.field("take_id", pa.string(), nullable=False),
        pa.field("fighter", pa.string(), nullable=False),
        pa.field("frame", pa.int32(), nullable=False),
        pa.field("t", pa.float64(), nullable=False),
        pa.field("root_x", pa.float64(), nullable=False),
        pa.field("root_z", pa.float64(), nullable=False),
        pa.field("root_yaw", pa.float64(), nullable=False),
    ]
    + [pa.field(f"{j}_{axis}", pa.float64(), nullable=False)
       for j in CANONICAL_JOINTS for axis in "xyz"],
    metadata={"schema_version": SCHEMA_VERSION, "table": "frames"},
)


def check_columns(table: pa.Table, schema: pa.Schema, source: str) -> None:
    """Raise ValueError naming ``source`` and the missing columns when ``table`` lacks any."""
    missing = [f.name for f in schema if f.name not in table.column_names]
    if missing:
        raise ValueError(f"{source}: missing column(s) {', '.join(missing)}; expected the "
                         f"{schema.metadata[b'table'].decode()} table of schema version "
                         f"{SCHEMA_VERSION}")


def _schema(name: str, fields: list[pa.Field]) -> pa.Schema:
    return pa.schema(fields, metadata={"schema_version": SCHEMA_VERSION, "table": name})


# Segments as the synthetic generator knows them to be (no stage reads them but metrics).
# Where a segment lies: shared by the true segments, the segments and the actions.
_SPAN_FIELDS = [
    pa.field("take_id", pa.string(), nullable=False),
    pa.field("fighter", pa.string(), nullable=False),
    pa.field("segment_id", pa.int32(), nullable=False),
    pa.field("start_frame", pa.int32(), nullable=False),
    pa.field("end_frame", pa.int32(), nullable=False),
    pa.field("start_t", pa.float64(), nullable=False),
    pa.field("end_t", pa.float64(), nullable=False),
]

TRUTH_SCHEMA = _schema("truth", _SPAN_FIELDS + [
    pa.field("label", pa.string(), nullable=False),
    pa.field("category", pa.string(), nullable=False),
])

# Attack/answer pairs: the attack's fields, then the answer's (shared by truth and responses).
_ATTACK_FIELDS = [
    pa.field("take_id", pa.string(), nullable=False),
    pa.field("attacker", pa.string(), nullable=False),
    pa.field("attack_segment_id", pa.int32(), nullable=False),
    pa.field("attack_label", pa.string(), nullable=False),
    pa.field("attack_start_t", pa.float64(), nullable=False),
]
_ANSWER_FIELDS = [
    pa.field("defender", pa.string(), nullable=False),
    pa.field("defense_segment_id", pa.int32(), nullable=True),
    pa.field("defense_label", pa.string(), nullable=True),
    pa.field("delay_s", pa.float64(), nullable=True),
]

TRUTH_RESPONSES_SCHEMA = _schema("truth_responses", _ATTACK_FIELDS + _ANSWER_FIELDS + [
    pa.field("outcome", pa.string(), nullable=False),
    # What the generator drew; differs from defense_label when a defense began too late to
    # be seen before the strike landed (then defense_label is null).
    pa.field("sampled_defense_label", pa.string(), nullable=True),
    pa.field("sampled_delay_s", pa.float64(), nullable=True),
])

# Human-style labels written before the annotation store exists (issue #6 replaces it).
SEED_LABELS_SCHEMA = _schema("seed_labels", [
    pa.field("take_id", pa.string(), nullable=False),
    pa.field("fighter", pa.string(), nullable=False),
    pa.field("start_t", pa.float64(), nullable=False),
    pa.field("end_t", pa.float64(), nullable=False),
    pa.field("label", pa.string(), nullable=False),
    pa.field("annotator", pa.string(), nullable=False),
])

_SEGMENT_FIELDS = _SPAN_FIELDS + [
    pa.field("boundary_source", pa.string(), nullable=False),
    pa.field("boundary_confidence", pa.float64(), nullable=False),
]
SEGMENTS_SCHEMA = _schema("segments", _SEGMENT_FIELDS)

ACTIONS_SCHEMA = _schema("actions", _SEGMENT_FIELDS + [
    pa.field("cluster_id", pa.int32(), nullable=False),
    pa.field("label", pa.string(), nullable=False),
    pa.field("category", pa.string(), nullable=False),
    pa.field("label_source", pa.string(), nullable=False),
    pa.field("confidence", pa.float64(), nullable=False),
    pa.field("duration_s", pa.float64(), nullable=False),
    pa.field("dx", pa.float64(), nullable=False),
    pa.field("dz", pa.float64(), nullable=False),
    pa.field("dyaw", pa.float64(), nullable=False),
    pa.field("limb", pa.string(), nullable=True),
    pa.field("impact_t", pa.float64(), nullable=True),
    # Share of the segment's pelvis travel done at impact (attacks; NaN: it hardly moves).
    # Tables written before it have no such column: readers take it as unknown.
    pa.field("impact_share", pa.float64(), nullable=True),
])


def table_from_frame(df: pd.DataFrame, schema: pa.Schema) -> pa.Table:
    """A pandas frame as a table of exactly ``schema`` (columns in order, types cast)."""
    check_columns(pa.Table.from_pandas(df.iloc[:0], preserve_index=False), schema, "table")
    return pa.Table.from_pandas(df[schema.names], schema=schema, preserve_index=False)

RESPONSES_SCHEMA = _schema("responses", _ATTACK_FIELDS + [
    pa.field("impact_t", pa.float64(), nullable=False),
] + _ANSWER_FIELDS + [
    pa.field("closest_m", pa.float64(), nullable=False),
    pa.field("outcome", pa.string(), nullable=False),
])

OFFENSE_DEFENSE_SCHEMA = _schema("offense_defense", [
    pa.field("attack_label", pa.string(), nullable=False),
    pa.field("defense_label", pa.string(), nullable=False),
    pa.field("count", pa.int64(), nullable=False),
    pa.field("share", pa.float64(), nullable=False),
    pa.field("success_rate", pa.float64(), nullable=False),
    pa.field("delay_p10_s", pa.float64(), nullable=True),
    pa.field("delay_median_s", pa.float64(), nullable=True),
    pa.field("delay_p90_s", pa.float64(), nullable=True),
    pa.field("best_delay_from_s", pa.float64(), nullable=True),
    pa.field("best_delay_to_s", pa.float64(), nullable=True),
    pa.field("best_delay_success_rate", pa.float64(), nullable=True),
])

ACTION_GRAPH_SCHEMA = _schema("action_graph", [
    pa.field("fighter", pa.string(), nullable=False),
    pa.field("from_take", pa.string(), nullable=False),
    pa.field("from_segment", pa.int32(), nullable=False),
    pa.field("from_label", pa.string(), nullable=False),
    pa.field("to_label", pa.string(), nullable=False),
    pa.field("to_take", pa.string(), nullable=False),
    pa.field("to_segment", pa.int32(), nullable=False),
    pa.field("path_cost", pa.float64(), nullable=False),
])

BOUT_SCHEMA = _schema("bout", [
    pa.field("bout_id", pa.string(), nullable=False),
    pa.field("fighter", pa.string(), nullable=False),
    pa.field("step", pa.int32(), nullable=False),
    pa.field("label", pa.string(), nullable=False),
    pa.field("category", pa.string(), nullable=False),
    pa.field("start_t", pa.float64(), nullable=False),
    pa.field("end_t", pa.float64(), nullable=False),
    pa.field("interrupted", pa.bool_(), nullable=False),
    pa.field("hit_landed", pa.bool_(), nullable=True),  # strikes only
    pa.field("counter", pa.bool_(), nullable=True),  # strikes: soon after its fighter's defense
    pa.field("x", pa.float64(), nullable=False),  # metres, at the action's start
    pa.field("z", pa.float64(), nullable=False),
    pa.field("yaw", pa.float64(), nullable=False),  # degrees; 0 faces +z
    pa.field("source_take", pa.string(), nullable=False),
    pa.field("source_fighter", pa.string(), nullable=False),
    pa.field("source_segment", pa.int32(), nullable=False),
])

CROWD_SCHEMA = _schema("crowd", [
    pa.field("fighter", pa.string(), nullable=False),  # f000, f001, ...
    pa.field("pair", pa.int32(), nullable=False),
    pa.field("opponent", pa.string(), nullable=False),
    pa.field("style", pa.string(), nullable=False),
    pa.field("performer", pa.string(), nullable=False),  # A or B: whose captures it moves with
    pa.field("step", pa.int32(), nullable=False),
    pa.field("label", pa.string(), nullable=False),
    pa.field("category", pa.string(), nullable=False),
    pa.field("start_t", pa.float64(), nullable=False),
    pa.field("end_t", pa.float64(), nullable=False),
    pa.field("interrupted", pa.bool_(), nullable=False),
    pa.field("hit_landed", pa.bool_(), nullable=True),  # strikes only
    pa.field("x", pa.float64(), nullable=False),  # arena metres, at the action's start
    pa.field("z", pa.float64(), nullable=False),
    pa.field("yaw", pa.float64(), nullable=False),  # degrees; 0 faces +z
    pa.field("source_take", pa.string(), nullable=False),
    pa.field("source_segment", pa.int32(), nullable=False),
])
