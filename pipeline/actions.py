"""The segment and cluster stages as pure functions over tables.

``segment_take``: features -> segments (automatic boundaries, annotators' win).
``build_actions``: features + segments + human labels -> the actions table.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from pipeline.clustering import ActionClusterer, label_distribution, labels_of
from pipeline.config import ClusterConfig, SegmentConfig, Taxon, as_section, as_taxonomy
from pipeline.descriptors import EFFECTORS, descriptors, segment_geometry
from pipeline.label_store import MAX_TIME_S, LabelStoreWarning
from pipeline.segmentation import (
    BoundaryDetector,
    HumanEdit,
    activity_components,
    activity_signal,
    apply_human,
    segments_from_boundaries,
    strike_frames,
)
from pipeline.suggest import (
    LabelSuggester,
    answered,
    best_of,
    segment_strike_limbs,
    unanswered,
)


def human_edits(labels: pd.DataFrame, take_id: str, fighter: str, fps: float) -> HumanEdit:
    """Boundaries and whole intervals implied by annotators' labelled time ranges."""
    mine = labels[(labels["take_id"] == take_id) & (labels["fighter"] == fighter)]
    usable = np.isfinite(mine["start_t"]) & np.isfinite(mine["end_t"]) & (mine["start_t"] >= 0) \
        & (mine["end_t"] > mine["start_t"]) & (mine["end_t"] <= MAX_TIME_S)
    for r in mine[~usable].itertuples():
        # A range no store accepts today (an older labels.parquet): reported, never fatal.
        warnings.warn(f"labels of take {take_id} fighter {fighter}: range [{r.start_t}, "
                      f"{r.end_t}) {r.label!r} by {r.annotator} cannot be used; skipped",
                      LabelStoreWarning, stacklevel=2)
    mine = mine[usable]
    spans = [(int(round(a * fps)), int(round(b * fps)))
             for a, b in zip(mine["start_t"], mine["end_t"], strict=True)]
    return HumanEdit(tuple(sorted({x for s in spans for x in s})), tuple(spans))


def segment_take(features: pd.DataFrame, labels: pd.DataFrame,
                 cfg: SegmentConfig | Mapping[str, Any], fps: float) -> pd.DataFrame:
    """Segments of both fighters of one take (``cfg``: params.yaml's ``segment``)."""
    cfg = as_section(SegmentConfig, cfg, "segment")
    parts = []
    act_cfg = dataclasses.asdict(cfg.activity)
    det_cfg = cfg.detector_params()
    for fighter, feats in features.groupby("fighter", sort=True):
        feats = feats.sort_values("frame").reset_index(drop=True)
        take_id = str(feats["take_id"].iloc[0])
        signal = activity_signal(feats, **act_cfg)
        parts_of = activity_components(feats)
        strikes = strike_frames(feats, fps, **dataclasses.asdict(cfg.strikes))
        detector = BoundaryDetector(fps=fps, **det_cfg).fit(
            signal, speed=parts_of["root"], pose_deviation=parts_of["deviation"],
            strikes=[f for f, _ in strikes], strike_window_s=cfg.strikes.window_s)
        edit = human_edits(labels, take_id, str(fighter), fps)
        gap = max(1, int(round(detector.min_segment_s * fps)))
        b, conf, src = apply_human(detector.boundaries_, detector.confidence_, edit, len(feats), gap)
        parts.append(segments_from_boundaries(take_id, str(fighter), b, src, conf, len(feats), fps))
    return pd.concat(parts, ignore_index=True)


def _seed_rows(segs: pd.DataFrame, labels: pd.DataFrame, fps: float) -> dict[int, str]:
    """Rows of ``segs`` (one take, one fighter) that annotators labelled -> their label."""
    out: dict[int, str] = {}
    for row in labels.itertuples():
        a, b = int(round(row.start_t * fps)), int(round(row.end_t * fps))
        hit = segs.index[(segs["start_frame"] == a) & (segs["end_frame"] == b)]
        if len(hit):
            out[int(hit[0])] = str(row.label)
    return out


def _answers_only(proba: np.ndarray, classes: Any, table: pd.DataFrame,
                  taxa: Mapping[str, Taxon], cfg: ClusterConfig,
                  seeds: Mapping[int, str] | None = None) -> np.ndarray:
    """``proba`` after a first reading: where no segment the first reading (annotators'
    labels win) calls an attack of the opponent's comes within ``evidence.answer_s``, no
    defense and no reaction (``suggest.unanswered``)."""
    labels, _ = labels_of(classes, proba, dict(seeds or {}))
    attack = np.array([taxa[n].category == "attack" if n in taxa else False for n in labels])
    near = answered(table, attack, cfg.evidence.answer_s)
    return unanswered(proba, classes, taxa, near)


def build_actions(features: dict[str, pd.DataFrame], frames: dict[str, pd.DataFrame],
                  segments: pd.DataFrame, labels: pd.DataFrame,
                  cfg: ClusterConfig | Mapping[str, Any],
                  taxonomy: Mapping[str, Taxon] | Mapping[str, Mapping[str, Any]],
                  fps: Mapping[str, float], suggester: LabelSuggester | None = None
                  ) -> pd.DataFrame:
    """The actions table over all takes: cluster every fighter's segments together, spread
    annotators' labels, name categories from the taxonomy, add the planner's geometry
    (``cfg``: params.yaml's ``cluster``). Where no label reaches a segment, ``suggester``
    (optional) names it: ``label_source`` ``suggested``, with the classifier's confidence."""
    cfg = as_section(ClusterConfig, cfg, "cluster")
    taxa = as_taxonomy(taxonomy)
    rows, descs, strike_limbs = [], [], []
    for (take_id, fighter), segs in segments.groupby(["take_id", "fighter"], sort=True):
        feats = features[take_id]
        mine = feats[feats["fighter"] == fighter].sort_values("frame").reset_index(drop=True)
        fr = frames[take_id]
        fr = fr[fr["fighter"] == fighter].sort_values("frame").reset_index(drop=True)
        segs = segs.sort_values("segment_id").reset_index(drop=True)
        geometry = segment_geometry(mine, fr, segs)
        desc, weights = descriptors(mine, segs, samples=cfg.samples)
        descs.append(desc)
        if suggester is not None and suggester.evidence is not None:
            strike_limbs += segment_strike_limbs(mine, segs, fps[take_id], suggester.evidence)
        seeds = _seed_rows(segs, labels[(labels["take_id"] == take_id)
                                        & (labels["fighter"] == fighter)], fps[take_id])
        part = pd.concat([segs, geometry], axis=1)
        part["seed_label"] = [seeds.get(i) for i in range(len(segs))]
        rows.append(part)
    table = pd.concat(rows, ignore_index=True)
    X = np.concatenate(descs)
    clusterer = ActionClusterer(n_clusters=cfg.n_clusters, k_range=cfg.k_range,
                                n_components=cfg.pca_variance, feature_weights=weights,
                                method=cfg.method, affinity_neighbors=cfg.affinity_neighbors,
                                min_cluster_size=cfg.min_cluster_size, random_state=cfg.seed)
    suggested: list[str | None] = [None] * len(table)
    sure = np.zeros(len(table))
    if suggester is not None:
        opinion = suggester.proba(X, strike_limbs or None, taxa,
                                  cfg.suggest.unstruck, cfg.suggest.struck)
        if cfg.evidence.opponent:
            opinion = _answers_only(opinion, suggester.classes_, table, taxa, cfg)
        suggested, sure = best_of(opinion, suggester.classes_)
    named = list(table["seed_label"].where(table["seed_label"].notna(), None))
    if suggester is not None and not any(v is not None for v in named):
        # Nobody labelled anything: the suggester's classes are the clusters (segments
        # suggested alike are one class to confirm at once), numbered by the class names.
        classes = sorted(set(suggested))
        table["cluster_id"] = np.searchsorted(classes, suggested).astype(np.int32)
        embedded = X
    else:
        clusterer.fit(X, named)
        table["cluster_id"] = clusterer.labels_.astype(np.int32)
        embedded = clusterer.embed(X)
    seeds = {i: str(s) for i, s in enumerate(table["seed_label"]) if pd.notna(s)}
    labels_out: list[str | None] = [None] * len(table)
    confidence = np.zeros(len(table))
    if seeds:
        seeded, proba = label_distribution(embedded, seeds, n_neighbors=cfg.n_neighbors,
                                            method=cfg.propagation, alpha=cfg.alpha,
                                            clusters=table["cluster_id"].to_numpy())
        if suggester is not None and cfg.suggest.prior > 0:
            # The repertoire's eye as a prior: a few labels per class fit it to this capture.
            # The spread gets a uniform share as the prior has one: with one label per class
            # many rows have no labelled neighbour of their true class in reach, and a class
            # the spread gives nothing could never win, however sure the repertoire is
            # (README "Quality, measured": the worst label accuracy with 1 per class). The
            # prior weighs as much as the annotators bear the suggester out: on captures
            # unlike its repertoire, where it names their labelled segments wrong, the
            # annotators' labels spread on their own.
            weight = cfg.suggest.prior * suggester.trust(opinion, seeds)
            proba = (proba + 1.0 / proba.shape[1]) * suggester.prior(opinion, seeded, weight)
        total = proba.sum(axis=1, keepdims=True)
        proba = np.divide(proba, total, out=np.zeros_like(proba), where=total > 0)
        if cfg.evidence.opponent:
            proba = _answers_only(proba, seeded, table, taxa, cfg, seeds)
        labels_out, confidence = labels_of(seeded, proba, seeds)
    if suggester is not None and seeds and cfg.suggest.committee:
        # Two labellers' doubt: a propagated label the suggester would not give is less sure
        # (the review list, least confident first, puts it before the others).
        doubt = suggester.agreement(opinion, labels_out)
        doubt[list(seeds)] = 1.0  # annotators' labels are sure
        confidence = confidence * doubt
    names, sources = [], []
    for i, lab in enumerate(labels_out):
        if i in seeds:
            names.append(lab)
            sources.append("human")
        elif lab is not None:
            names.append(lab)
            sources.append("propagated")
        elif suggested[i] is not None:
            names.append(str(suggested[i]))
            sources.append("suggested")
            confidence[i] = sure[i]
        else:
            names.append(f"cluster_{int(table['cluster_id'].iloc[i]):02d}")
            sources.append("cluster")
    table["label"] = names
    table["label_source"] = sources
    table["confidence"] = np.where(np.array(sources) == "cluster", 0.0, confidence)
    fallback = cfg.unknown_category
    table["category"] = [taxa[n].category if n in taxa else fallback for n in names]
    table["limb"] = [(taxa[n].limb if n in taxa and taxa[n].limb else g) if c == "attack"
                     else None
                     for n, c, g in zip(names, table["category"], table["limb_guess"], strict=True)]
    # An attack lands when the limb that strikes (the taxonomy's, else the guess) does
    # (descriptors.segment_geometry), not when whichever limb moved most does.
    for out in ("impact_t", "impact_share"):
        by_limb = {limb: table[f"{out}_{limb}"].to_numpy(np.float64) for limb in EFFECTORS}
        table[out] = [by_limb[limb][k] if limb in by_limb else np.nan
                      for k, limb in enumerate(table["limb"])]
    per_limb = [f"{out}_{limb}" for out in ("impact_t", "impact_share") for limb in EFFECTORS]
    return table.drop(columns=["seed_label", "limb_guess", *per_limb])
