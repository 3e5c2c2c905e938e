"""Boundary detection, clustering and label propagation as estimators, on known inputs."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.datasets import make_blobs

from pipeline.clustering import ActionClusterer, hungarian_accuracy, propagate_labels
from pipeline.segmentation import BoundaryDetector, HumanEdit, apply_human


def _bumps(lengths, fps=60, rest=()):
    """Activity made of half-sine bumps (one per action) touching zero between them."""
    parts, bounds, t = [], [], 0
    for k, n in enumerate(lengths):
        if k in rest:
            parts.append(np.full(n, 0.02))
        else:
            parts.append(np.sin(np.linspace(0, np.pi, n)) * 1.5)
        t += n
        bounds.append(t)
    return np.concatenate(parts), bounds[:-1]


def test_boundaries_at_the_quiet_points_between_actions():
    signal, truth = _bumps([30, 45, 25, 60, 40])
    det = BoundaryDetector(fps=60).fit(signal)
    assert det is not None and hasattr(det, "boundaries_")
    assert len(det.boundaries_) == len(truth)
    assert np.abs(det.boundaries_ - np.array(truth)).max() <= 2
    assert ((det.confidence_ > 0.5) & (det.confidence_ <= 1)).all()


def test_rest_intervals_give_both_edges_and_nothing_inside():
    signal, truth = _bumps([30, 90, 30], rest={1})
    signal = signal + np.random.default_rng(0).normal(0, 0.005, signal.size)  # jitter in rest
    b = BoundaryDetector(fps=60).fit_predict(signal)
    assert len(b) == 2
    assert abs(b[0] - truth[0]) <= 3 and abs(b[1] - truth[1]) <= 3


def test_minimum_segment_and_maximum_segment():
    signal, _ = _bumps([6, 6, 6, 6, 6, 6, 6, 6])  # 0.1-s actions: too short to keep apart
    b = BoundaryDetector(fps=60, min_segment_s=0.15).fit_predict(signal)
    assert np.diff(np.concatenate([[0], b, [signal.size]])).min() >= 9
    busy = 1.0 + 0.2 * np.sin(np.linspace(0, 60, 60 * 12))  # 12 s, never quiet
    b = BoundaryDetector(fps=60, max_segment_s=5.0).fit_predict(busy)
    assert np.diff(np.concatenate([[0], b, [busy.size]])).max() <= 300


def test_estimator_conventions():
    det = BoundaryDetector(fps=120, threshold=0.3)
    twin = clone(det)
    assert twin.get_params()["threshold"] == 0.3 and twin.get_params()["fps"] == 120
    bad = BoundaryDetector(threshold=-1.0)  # stored as given, refused in fit
    with pytest.raises(ValueError, match="threshold must be positive"):
        bad.fit(np.zeros(100))
    assert clone(ActionClusterer(n_clusters=7)).get_params()["n_clusters"] == 7


def test_human_boundaries_win():
    auto = np.array([50, 100, 152, 200])
    conf = np.array([0.9, 0.8, 0.7, 0.6])
    edit = HumanEdit(boundaries=(150, 260), keep_whole=((180, 260),))
    b, c, src = apply_human(auto, conf, edit, n=400, min_gap=9)
    assert b.tolist() == [50, 100, 150, 260]  # 152 yields to 150; 200 lies in a kept interval
    assert src.tolist() == ["auto", "auto", "human", "human"]
    assert c[2] == 1.0


@pytest.mark.parametrize("method", ["spectral", "kmeans"])
def test_clusterer_recovers_blobs(method):
    X, y = make_blobs(n_samples=300, centers=5, n_features=6, cluster_std=0.6, random_state=3)
    model = ActionClusterer(n_clusters=5, method=method, n_components=0.99).fit(X)
    assert model.n_clusters_ == 5
    assert hungarian_accuracy(y.astype(str), model.labels_) > 0.97


def test_auto_number_of_clusters():
    X, _ = make_blobs(n_samples=400, centers=6, n_features=4, cluster_std=0.4, random_state=1)
    model = ActionClusterer(n_clusters="auto", k_range=(3, 10), method="kmeans").fit(X)
    assert model.n_clusters_ == 6


def test_seeded_clusters_follow_the_seeds():
    X, y = make_blobs(n_samples=200, centers=4, n_features=3, cluster_std=0.5, random_state=7)
    seeds = [None] * len(y)
    for c in range(4):
        seeds[int(np.flatnonzero(y == c)[0])] = f"class{c}"
    model = ActionClusterer(n_clusters=4, method="kmeans").fit(X, seeds)
    # Cluster k started from the k-th named class (sorted names): they match one to one.
    assert (model.labels_ == y).mean() > 0.97


@pytest.mark.parametrize("method", ["knn", "spreading"])
def test_propagation_from_one_label_per_class(method):
    X, y = make_blobs(n_samples=120, centers=[(0, 0), (6, 6), (-6, 6)], cluster_std=0.6,
                      random_state=5)
    seeds = {int(np.flatnonzero(y == c)[0]): f"c{c}" for c in range(3)}
    labels, conf = propagate_labels(X, seeds, n_neighbors=3 if method == "knn" else 10,
                                    method=method)
    assert np.mean([lab == f"c{t}" for lab, t in zip(labels, y, strict=True)]) > 0.97
    assert ((conf >= 0) & (conf <= 1)).all() and all(conf[r] == 1.0 for r in seeds)
    none, zero = propagate_labels(X, {})
    assert none == [None] * len(X) and not zero.any()


def test_hungarian_accuracy_counts_one_to_one():
    true = ["a"] * 6 + ["b"] * 4
    pred = [1] * 6 + [2] * 2 + [1] * 2  # cluster 1 is mostly a; cluster 2 can only be b
    assert hungarian_accuracy(true, pred) == pytest.approx(0.8)


def test_rows_spreading_never_reaches_take_their_cluster_or_nearest_labels():
    rng = np.random.default_rng(3)
    # three tight groups of 10; the third is nearest the second but joined to nothing by a
    # 3-neighbour graph, and only the first two hold labelled rows
    X = np.concatenate([rng.normal(c, 0.01, (10, 2)) for c in ((0, 0), (10, 0), (14, 0))])
    seeds = {0: "a", 10: "b"}
    labels, conf = propagate_labels(X, seeds, n_neighbors=3, method="spreading")
    assert labels[20:] == ["b"] * 10 and (conf[20:] > 0).all()  # not "a", the first class
    clusters = np.repeat([0, 1, 0], 10)  # a clustering that put the third group with "a"
    labels, _ = propagate_labels(X, seeds, n_neighbors=3, method="spreading", clusters=clusters)
    assert labels[20:] == ["a"] * 10 and labels[10:20] == ["b"] * 10


def test_strike_boundaries_give_every_strike_its_own_short_segment():
    from pipeline.segmentation import strike_boundaries

    s = 1.0 + 0.1 * np.sin(np.arange(600) / 7.0)  # never at rest: no boundary of its own
    out = strike_boundaries(s, [100, 104], [300, 330, 500], window=48, gap=9)
    edges = [0, *out, 600]
    for hit in (300, 330, 500):
        a = max(b for b in edges if b <= hit)
        z = min(b for b in edges if b > hit)
        assert z - a <= 2 * 48 and sum(a <= h < z for h in (300, 330, 500)) == 1
    assert 100 in out and 104 in out  # what was there stays
    assert all(b - a >= 4 for a, b in zip(out[:-1], out[1:], strict=True))
    added = [b for b in out if b not in (100, 104)]
    assert all(abs(b - o) >= 9 for b in added for o in out if o != b)
