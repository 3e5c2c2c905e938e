"""The data stages between ingest and the curated tables: read, call pure functions, write.

Each ``run_*`` is what one ``ringside`` subcommand (one DVC stage) does.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from pipeline.actions import build_actions, segment_take
from pipeline.config import (
    ClusterConfig,
    Config,
    InteractionsConfig,
    SegmentConfig,
    Taxon,
    as_section,
    as_taxonomy,
    config_from_document,
)
from pipeline.errors import RingsideError
from pipeline.executor import map_jobs
from pipeline.features import take_features
from pipeline.interactions import delay_histogram, offense_defense, take_responses
from pipeline.io import remove_temporaries, write_json, write_table
from pipeline.labels import first_per_label, load_labels
from pipeline.metrics import evaluate, interaction_quality, load_truth, load_truth_responses
from pipeline.repro import quantised
from pipeline.schemas import (
    ACTIONS_SCHEMA,
    OFFENSE_DEFENSE_SCHEMA,
    RESPONSES_SCHEMA,
    SEGMENTS_SCHEMA,
    table_from_frame,
)
from pipeline.suggest import LabelSuggester, trained_suggester
from pipeline.timebase import fps_from_times
from pipeline.timing_plots import timing_html

Progress = Callable[[str], None] | None


class StageError(RingsideError):
    """A stage whose inputs are missing or empty; the message says which and what to run."""


def _take_files(folder: Path, what: str, before: str) -> list[Path]:
    files = sorted(Path(folder).glob("*.parquet"))
    if not files:
        raise StageError(f"{folder}: no {what} found; run '{before}' first")
    return files


def _features_of(path: Path, out_dir: Path) -> str:
    write_table(quantised(take_features(pd.read_parquet(path)), keep=("t",)), out_dir / path.name)
    return path.stem


def run_features(interim: Path, progress: Progress = None, jobs: int = 1) -> list[str]:
    """frames/<take>.parquet -> features/<take>.parquet for every take."""
    out_dir = Path(interim) / "features"
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = _take_files(Path(interim) / "frames", "frames", "ringside ingest")
    done = [str(r) for r in map_jobs(functools.partial(_features_of, out_dir=out_dir), paths,
                                      jobs=jobs, names=[p.stem for p in paths], progress=progress)]
    for stale in out_dir.glob("*.parquet"):
        if stale.stem not in done:
            stale.unlink()
    remove_temporaries(out_dir)
    return done


def load_features(interim: Path) -> tuple[dict[str, pd.DataFrame], dict[str, float]]:
    feats, fps = {}, {}
    for path in _take_files(Path(interim) / "features", "features", "ringside features"):
        table = pq.read_table(path)
        df = table.to_pandas()
        feats[path.stem] = df
        meta = table.schema.metadata or {}
        fps[path.stem] = (float(meta[b"fps"]) if b"fps" in meta else fps_from_times(
            df[df["fighter"] == "A"]["t"].to_numpy(), what=str(path)))
    return feats, fps


def segment_all(feats: dict[str, pd.DataFrame], fps: Mapping[str, float], labels: pd.DataFrame,
                cfg: SegmentConfig | Mapping[str, Any], progress: Progress = None) -> pd.DataFrame:
    cfg = as_section(SegmentConfig, cfg, "segment")  # checked once, before any take
    parts = []
    for take_id in sorted(feats):
        parts.append(segment_take(feats[take_id], labels, cfg, fps[take_id]))
        if progress:
            progress(take_id)
    return pd.concat(parts, ignore_index=True)


def run_segment(interim: Path, labels_dir: Path, cfg: SegmentConfig | Mapping[str, Any],
                progress: Progress = None) -> pd.DataFrame:
    feats, fps = load_features(interim)
    segments = segment_all(feats, fps, load_labels(labels_dir), cfg, progress)
    write_table(table_from_frame(segments, SEGMENTS_SCHEMA), Path(interim) / "segments.parquet")
    return segments


def load_frames(interim: Path, take_ids: list[str]) -> dict[str, pd.DataFrame]:
    return {t: pd.read_parquet(Path(interim) / "frames" / f"{t}.parquet") for t in take_ids}


def suggester_of(params: Config) -> LabelSuggester:
    """The label suggester the cluster stage uses (trained once per process)."""
    return trained_suggester(params.document["synth"], params.cluster.suggest, params.segment,
                             params.cluster.samples)


def run_cluster(interim: Path, labels_dir: Path, curated: Path,
                cfg: ClusterConfig | Mapping[str, Any],
                taxonomy: Mapping[str, Taxon] | Mapping[str, Mapping[str, Any]],
                suggester: LabelSuggester | None = None) -> pd.DataFrame:
    """segments -> curated/actions.parquet; ``suggester`` (optional, ``suggester_of``) names
    the segments no label reaches."""
    cfg, taxonomy = as_section(ClusterConfig, cfg, "cluster"), as_taxonomy(taxonomy)
    feats, fps = load_features(interim)
    seg_path = Path(interim) / "segments.parquet"
    if not seg_path.exists():
        raise StageError(f"{seg_path}: not there; run 'ringside segment' first")
    segments = pd.read_parquet(seg_path)
    actions = build_actions(feats, load_frames(interim, sorted(feats)), segments,
                            load_labels(labels_dir), cfg, taxonomy, fps, suggester)
    write_table(table_from_frame(actions, ACTIONS_SCHEMA), Path(curated) / "actions.parquet")
    return actions


def run_interactions(interim: Path, curated: Path, cfg: InteractionsConfig | Mapping[str, Any],
                     progress: Progress = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """actions + frames -> responses.parquet, offense_defense.parquet and the delay plots
    (plots/delays.csv for ``dvc plots show``, plots/delays.html to open in a browser)."""
    cfg = as_section(InteractionsConfig, cfg, "interactions")
    path = Path(curated) / "actions.parquet"
    if not path.exists():
        raise StageError(f"{path}: not there; run 'ringside cluster' first")
    actions = pd.read_parquet(path)
    parts = []
    for take_id, acts in actions.groupby("take_id", sort=True):
        frames = pd.read_parquet(Path(interim) / "frames" / f"{take_id}.parquet")
        parts.append(take_responses(acts, frames, cfg))
        if progress:
            progress(str(take_id))
    responses = pd.concat(parts, ignore_index=True) if parts else take_responses(
        actions.iloc[:0], pd.DataFrame({"fighter": []}), cfg)
    table = offense_defense(responses, cfg)
    write_table(table_from_frame(responses, RESPONSES_SCHEMA), Path(curated) / "responses.parquet")
    write_table(table_from_frame(table, OFFENSE_DEFENSE_SCHEMA),
                Path(curated) / "offense_defense.parquet")
    plots = Path(curated) / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    hist = delay_histogram(responses, cfg.plot_bin_s)
    from pipeline.io import atomic_writer

    with atomic_writer(plots / "delays.csv", "w") as fh:
        hist.to_csv(fh, index=False, lineterminator="\n")
    html = timing_html(responses, table, cfg.plot_bin_s)  # opens offline
    with atomic_writer(plots / "delays.html", "w") as fh:
        fh.write(html)
    return responses, table


def run_metrics(raw: Path, interim: Path, curated: Path, labels_dir: Path,
                params: Config | Mapping[str, Any], out: Path) -> dict[str, Any]:
    """Quality figures against the truth, for the labels as they are and for the first
    0, 1, 3... labels per class (``metrics.seed_counts``)."""
    cfg = params if isinstance(params, Config) else config_from_document(params, "params")
    actions = pd.read_parquet(Path(curated) / "actions.parquet")
    take_ids = sorted(actions["take_id"].unique())
    truth = load_truth(raw, take_ids)
    if truth is None:
        result: dict[str, Any] = {"note": f"no truth.parquet in {raw}: quality needs synthetic "
                                          f"takes; nothing measured"}
        write_json(result, out)
        return result
    feats, fps = load_features(interim)
    any_fps = float(np.median(list(fps.values())))
    margin = cfg.metrics.boundary_margin_s
    result = {"current_labels": evaluate(actions, truth, any_fps, margin)}
    labels = load_labels(labels_dir)
    frames = load_frames(interim, take_ids)
    by_count = {}
    suggester = suggester_of(cfg)
    for k in cfg.metrics.seed_counts:
        subset = first_per_label(labels, int(k))
        segs = segment_all(feats, fps, subset, cfg.segment)
        acts = build_actions(feats, frames, segs, subset, cfg.cluster, cfg.taxonomy, fps,
                             suggester)
        by_count[f"seeds_{int(k)}_per_class"] = evaluate(acts, truth, any_fps, margin)
    result["by_seed_labels"] = by_count
    responses_path = Path(curated) / "responses.parquet"
    true_responses = load_truth_responses(raw, take_ids)
    if responses_path.exists() and true_responses is not None:
        result["interactions"] = interaction_quality(pd.read_parquet(responses_path),
                                                     true_responses)
    write_json(result, out)
    return result
