"""Label suggestions for segments nobody has labelled: a classifier trained on the synthetic
repertoire's labelled segments.

The repertoire is generated, from its own fixed seed (``cluster.suggest`` in params.yaml),
by the same generator as the default data, inside the process that needs it (a few seconds,
once per process): so a run on a user's own captures, with the synthetic default data off,
still gets suggestions. Its takes are segmented by the real segmenter and each automatic
segment is named by the true label covering most of its frames, so the classifier learns
from segments cut the way it will see them. Descriptors are in units of the fighter's
stature and limb lengths (``pipeline.descriptors``), so they carry over to other performers.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.ensemble import RandomForestClassifier

from pipeline.config import SegmentConfig, StrikeEvidence, SuggestConfig, Taxon
from pipeline.descriptors import descriptors
from pipeline.rehearsal import SyntheticWorld, synthetic_world
from pipeline.segmentation import strike_frames


class LabelSuggester(BaseEstimator, ClassifierMixin):
    """A random forest over segment descriptors (trees are indifferent to the descriptor
    blocks' scales and cope with 25 classes from a few hundred examples).
    Learned: ``forest_``, ``classes_``."""

    def __init__(self, *, n_estimators: int = 200, min_samples_leaf: int = 1,
                 evidence: StrikeEvidence | None = None, random_state: int = 0) -> None:
        self.evidence = evidence
        self.n_estimators = n_estimators
        self.min_samples_leaf = min_samples_leaf
        self.random_state = random_state

    def fit(self, X: np.ndarray, y: np.ndarray) -> LabelSuggester:
        self.forest_ = RandomForestClassifier(
            n_estimators=self.n_estimators, min_samples_leaf=self.min_samples_leaf,
            class_weight="balanced", random_state=self.random_state, n_jobs=1).fit(X, y)
        self.classes_ = self.forest_.classes_
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        return self.forest_.predict_proba(np.asarray(X, dtype=np.float64))

    def proba(self, X: np.ndarray, strike_limbs: Sequence[str | None] | None = None,
              taxonomy: Mapping[str, Taxon] | None = None, unstruck: float = 0.0,
              struck: float = 0.0) -> np.ndarray:
        """Class probabilities (columns: ``classes_``). With ``strike_limbs`` (per row, the
        limb of the strike found in the segment, or None) and the ``taxonomy``, the evidence
        weighs in (``constrained``, with its ``unstruck`` and ``struck``)."""
        proba = self.predict_proba(X)
        if strike_limbs is not None and taxonomy is not None:
            proba = constrained(proba, self.classes_, strike_limbs, taxonomy, unstruck, struck)
        return proba

    def prior(self, proba: np.ndarray, classes: Sequence[str] | np.ndarray, weight: float
              ) -> np.ndarray:
        """Per row, a factor for each of ``classes`` (the labelled classes): the suggester's
        probability of it (``proba``, columns ``classes_``) plus a uniform share, to the power
        ``weight``; a class the suggester does not know gets the uniform share alone."""
        index = {c: i for i, c in enumerate(self.classes_)}
        floor = 1.0 / max(len(self.classes_), 1)
        cols = np.array([index.get(str(c), -1) for c in classes])
        known = np.where(cols >= 0, proba[:, np.maximum(cols, 0)], 0.0)
        return (known + floor) ** float(weight)

    def trust(self, proba: np.ndarray, seeds: Mapping[int, str]) -> float:
        """How far this capture's annotators bear the suggester out: the share of the
        labelled rows (``seeds``: row -> label) whose label it would give itself (0 when it
        knows none of their labels)."""
        classes = set(self.classes_)
        known = [(r, lab) for r, lab in seeds.items() if lab in classes]
        if not known:
            return 0.0
        best = self.classes_[proba[[r for r, _ in known]].argmax(axis=1)]
        return float(np.mean([b == lab for b, (_, lab) in zip(best, known, strict=True)]))

    def agreement(self, proba: np.ndarray, labels: Sequence[str | None]) -> np.ndarray:
        """Per row, how far the suggester goes along with ``labels``: its probability of
        that label over its best one's (1 where it agrees or does not know the label)."""
        index = {c: i for i, c in enumerate(self.classes_)}
        out = np.ones(len(labels))
        for r, lab in enumerate(labels):
            if lab in index and proba[r].max() > 0:
                out[r] = proba[r, index[lab]] / proba[r].max()
        return out


def best_of(proba: np.ndarray, classes: Sequence[str]) -> tuple[list[str], np.ndarray]:
    best = proba.argmax(axis=1)
    return [str(classes[i]) for i in best], proba[np.arange(len(best)), best]


def constrained(proba: np.ndarray, classes: Sequence[str], strike_limbs: Sequence[str | None],
                taxonomy: Mapping[str, Taxon], unstruck: float = 0.0, struck: float = 0.0
                ) -> np.ndarray:
    """``proba`` weighed by the strike evidence, renormalised (a row the evidence leaves no
    probability keeps its own). In a row holding a strike, every class but an attack of
    that limb counts ``struck`` times; in a row holding none, attacks count ``unstruck``
    times (0: the evidence decides, 1: the descriptors alone do)."""
    category, limb = _kinds(classes, taxonomy)
    attack = category == "attack"
    weight = np.array([np.where(attack & (limb == hit), 1.0, float(struck)) if hit
                       else np.where(attack, float(unstruck), 1.0)
                       for hit in strike_limbs]).reshape(len(strike_limbs), len(classes))
    return _weighed(proba, weight)


def unanswered(proba: np.ndarray, classes: Sequence[str], taxonomy: Mapping[str, Taxon],
               answering: Sequence[bool]) -> np.ndarray:
    """``proba`` with defenses and reactions set to 0 (renormalised, as ``constrained``) in
    every row that no attack of the opponent's comes near (``answering`` False): a defense
    answers an attack, a reaction follows a landed one."""
    category, _ = _kinds(classes, taxonomy)
    answer = np.isin(category, ("defense", "reaction"))
    keep = np.array([np.ones_like(answer) if a else ~answer for a in answering])
    return _weighed(proba, keep.reshape(len(answering), len(classes)).astype(np.float64))


def _kinds(classes: Sequence[str], taxonomy: Mapping[str, Taxon]) -> tuple[np.ndarray, np.ndarray]:
    category = np.array([taxonomy[c].category if c in taxonomy else "" for c in classes])
    limb = np.array([(taxonomy[c].limb or "") if c in taxonomy else "" for c in classes])
    return category, limb


def _weighed(proba: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Rows of ``proba`` times ``weight``, renormalised; a row left no probability keeps its
    own."""
    weighed = proba * weight
    mass = weighed.sum(axis=1)
    ok = mass > 0
    out = proba.astype(np.float64, copy=True)
    out[ok] = weighed[ok] / mass[ok, None]
    return out


def segment_strike_limbs(features: pd.DataFrame, segments: pd.DataFrame, fps: float,
                         evidence: StrikeEvidence) -> list[str | None]:
    """Per segment of one fighter, the limb of the first strike whose impact lies in it."""
    hits = strike_frames(features, fps, **dataclasses.asdict(evidence))
    out: list[str | None] = []
    for a, b in zip(segments["start_frame"], segments["end_frame"], strict=True):
        out.append(next((limb for f, limb in hits if a <= f < b), None))
    return out


def answered(segments: pd.DataFrame, attack: np.ndarray, answer_s: float) -> np.ndarray:
    """Per segment (both fighters of every take: take_id, fighter, start_t, end_t), whether
    one of the opponent's segments flagged in ``attack`` comes within ``answer_s`` of it."""
    out = np.zeros(len(segments), dtype=bool)
    start, end = segments["start_t"].to_numpy(), segments["end_t"].to_numpy()
    for _, rows in segments.groupby("take_id", sort=False).indices.items():
        fighter = segments["fighter"].to_numpy()[rows]
        for f in np.unique(fighter):
            mine, theirs = rows[fighter == f], rows[(fighter != f) & attack[rows]]
            if len(theirs):
                out[mine] = ((start[theirs][None] < end[mine][:, None] + answer_s)
                             & (end[theirs][None] > start[mine][:, None] - answer_s)).any(axis=1)
    return out


def majority_labels(segments: pd.DataFrame, truth: pd.DataFrame) -> list[str]:
    """For one fighter's segments, the true label covering most of each one's frames."""
    tr = truth.sort_values("start_frame")
    frame_label = np.repeat(tr["label"].to_numpy(), (tr["end_frame"] - tr["start_frame"]).to_numpy())
    out = []
    for a, b in zip(segments["start_frame"], segments["end_frame"], strict=True):
        names, counts = np.unique(frame_label[a:max(b, a + 1)], return_counts=True)
        out.append(str(names[np.argmax(counts)]) if len(names) else "guard")
    return out


def repertoire_examples(world: SyntheticWorld, segment_cfg: SegmentConfig,
                        samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Descriptors and labels of the world's automatic segments (named by the truth)."""
    from pipeline.actions import segment_take  # the stage function itself: segments as cut

    no_labels = pd.DataFrame({c: pd.Series(dtype="float64" if c.endswith("_t") else "object")
                              for c in ("take_id", "fighter", "start_t", "end_t", "label",
                                        "annotator")})
    X, y = [], []
    for tid in sorted(world.features):
        segs = segment_take(world.features[tid], no_labels, segment_cfg, world.fps[tid])
        for fighter, mine in segs.groupby("fighter", sort=True):
            feats = world.features[tid]
            feats = feats[feats["fighter"] == fighter].sort_values("frame").reset_index(drop=True)
            mine = mine.sort_values("segment_id").reset_index(drop=True)
            X.append(descriptors(feats, mine, samples=samples)[0])
            truth = world.truth[(world.truth["take_id"] == tid)
                                & (world.truth["fighter"] == fighter)]
            y += majority_labels(mine, truth)
    return np.concatenate(X), np.array(y, dtype=object)


@functools.lru_cache(maxsize=4)
def _trained(synth_json: str, suggest: SuggestConfig, segment: SegmentConfig,
             samples: int) -> LabelSuggester:
    with tempfile.TemporaryDirectory(prefix="ringside-repertoire-") as tmp:
        world = synthetic_world(json.loads(synth_json), Path(tmp), seed=suggest.seed,
                                takes=suggest.takes, seconds=suggest.seconds, fps=suggest.fps,
                                labels_per_class=0)
        X, y = repertoire_examples(world, segment, samples)
    return LabelSuggester(n_estimators=suggest.trees, evidence=segment.strikes,
                          random_state=suggest.seed).fit(X, y)


def trained_suggester(synth: Mapping[str, Any], suggest: SuggestConfig, segment: SegmentConfig,
                      samples: int) -> LabelSuggester:
    """The suggester trained on the repertoire that ``suggest`` describes (generated with the
    ``synth`` section's generator), built once per process and set of parameters."""
    return _trained(json.dumps(synth, sort_keys=True, default=str), suggest, segment, samples)
