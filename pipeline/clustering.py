"""Segments -> action classes, and annotators' labels spread to unlabelled segments."""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA
from sklearn.manifold import spectral_embedding
from sklearn.metrics import silhouette_score
from sklearn.neighbors import KNeighborsClassifier, kneighbors_graph
from sklearn.preprocessing import StandardScaler
from sklearn.semi_supervised import LabelSpreading


class ActionClusterer(BaseEstimator, ClusterMixin):
    """Standardise, reduce with PCA, cluster with k-means.

    ``n_clusters`` is an int, or ``"auto"`` to pick the best silhouette in ``k_range``.
    Learned: ``labels_``, ``n_clusters_``, ``scaler_``, ``pca_``, ``kmeans_``.
    """

    def __init__(self, *, n_clusters: int | str = 25, k_range: Sequence[int] = (10, 40),
                 n_components: int | float = 0.98, n_init: int = 10,
                 feature_weights: np.ndarray | None = None, method: str = "spectral",
                 affinity_neighbors: int = 10, min_cluster_size: int = 1,
                 random_state: int = 0) -> None:
        self.n_clusters = n_clusters
        self.min_cluster_size = min_cluster_size
        self.method = method
        self.affinity_neighbors = affinity_neighbors
        self.feature_weights = feature_weights
        self.k_range = k_range
        self.n_components = n_components
        self.n_init = n_init
        self.random_state = random_state

    def _scaled(self, X: np.ndarray) -> np.ndarray:
        z = self.scaler_.transform(X)
        return z if self.feature_weights is None else z * np.asarray(self.feature_weights)

    def _embed_fit(self, X: np.ndarray) -> np.ndarray:
        self.scaler_ = StandardScaler().fit(X)
        z = self._scaled(X)
        self.pca_ = PCA(n_components=self.n_components, random_state=self.random_state).fit(z)
        return self.pca_.transform(z)

    def embed(self, X: np.ndarray) -> np.ndarray:
        """The space clusters live in (standardised, block-weighted, PCA-reduced)."""
        return self.pca_.transform(self._scaled(np.asarray(X, dtype=np.float64)))

    def fit(self, X: np.ndarray, y: Sequence[object] | None = None) -> ActionClusterer:
        """Cluster the rows of ``X``. ``y``, optional, names the class of some rows (None or
        -1 for the others): then k-means starts from each named class's mean (seeded
        k-means), so clusters line up with what annotators called things."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] < 2:
            raise ValueError(f"ActionClusterer: need a 2-D array of at least 2 segments, got "
                             f"shape {X.shape}")
        z = self._embed_fit(X)
        if self.n_clusters == "auto":
            lo, hi = int(self.k_range[0]), int(self.k_range[1])
            best: tuple[float, int] | None = None
            for k in range(max(2, lo), min(hi, X.shape[0] - 1) + 1):
                km = KMeans(k, n_init=self.n_init, random_state=self.random_state).fit(z)
                score = silhouette_score(z, km.labels_, sample_size=min(2000, len(z)),
                                         random_state=self.random_state)
                if best is None or score > best[0]:
                    best = (score, k)
            k = best[1] if best else 2
        elif isinstance(self.n_clusters, int) and self.n_clusters >= 1:
            # A class is something that recurs: a short capture of a few actions gets no
            # more classes than it has segments per ``min_cluster_size``.
            k = min(self.n_clusters, max(2, X.shape[0] // max(1, int(self.min_cluster_size))))
        else:
            raise ValueError(f"ActionClusterer: n_clusters must be a positive int or 'auto', "
                             f"got {self.n_clusters!r}")
        method = self.method
        if method == "spectral" and X.shape[0] <= k + 1:
            # A spectral embedding needs more segments than classes; few segments (one short
            # capture) are clustered directly, with no more classes than segments allow.
            method = "kmeans"
        if method == "spectral":
            # Steps of every length, guards of every duration: classes are elongated
            # manifolds more than blobs, which a kNN graph's spectral embedding unrolls.
            graph = kneighbors_graph(z, min(self.affinity_neighbors, len(z) - 1), include_self=True)
            graph = 0.5 * (graph + graph.T)
            with warnings.catch_warnings():
                # A graph in several pieces is expected: kicks share no neighbours with guards.
                warnings.filterwarnings("ignore", message="Graph is not fully connected")
                space = spectral_embedding(graph, n_components=k,
                                           random_state=self.random_state, drop_first=False)
        elif method == "kmeans":
            space = z
        else:
            raise ValueError(f"ActionClusterer: method must be 'spectral' or 'kmeans', got "
                             f"{self.method!r}")
        init = self._seeded_centres(space, y, k) if y is not None else None
        if init is not None:
            self.kmeans_ = KMeans(k, init=init, n_init=1, random_state=self.random_state).fit(space)
        else:
            self.kmeans_ = KMeans(k, n_init=self.n_init, random_state=self.random_state).fit(space)
        self.labels_ = self.kmeans_.labels_
        self.n_clusters_ = k
        return self

    @staticmethod
    def _seeded_centres(z: np.ndarray, y: Sequence[object], k: int) -> np.ndarray | None:
        named = [(i, v) for i, v in enumerate(y) if v is not None and v != -1 and v == v]
        counts: dict[str, int] = {}
        for _, v in named:
            counts[str(v)] = counts.get(str(v), 0) + 1
        # Fewer clusters than named classes: the most frequent classes get the centres.
        classes = sorted(counts, key=lambda c: (-counts[c], c))
        if not classes:
            return None
        centres = [z[[i for i, v in named if str(v) == c]].mean(axis=0) for c in classes[:k]]
        # More clusters than named classes: add the points farthest from every centre.
        while len(centres) < k:
            d = np.min(np.linalg.norm(z[:, None] - np.array(centres)[None], axis=2), axis=1)
            centres.append(z[int(np.argmax(d))])
        return np.array(centres)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Clusters of new rows (k-means only: a spectral clustering is transductive)."""
        if self.method != "kmeans":
            raise NotImplementedError("ActionClusterer.predict needs method='kmeans'; refit "
                                      "with the new rows for a spectral clustering")
        return self.kmeans_.predict(self.embed(X))


def propagate_labels(embedded: np.ndarray, seeds: dict[int, str], *, n_neighbors: int = 3,
                     method: str = "knn", alpha: float = 0.2,
                     clusters: np.ndarray | None = None
                     ) -> tuple[list[str | None], np.ndarray]:
    """Labels for every row of ``embedded`` from the rows in ``seeds`` (row -> label), by
    distance-weighted nearest labelled neighbours. Returns (labels, confidence); with no
    seeds every label is None and every confidence 0."""
    n = embedded.shape[0]
    if not seeds:
        return [None] * n, np.zeros(n)
    classes, proba = label_distribution(embedded, seeds, n_neighbors=n_neighbors,
                                        method=method, alpha=alpha, clusters=clusters)
    return labels_of(classes, proba, seeds)


def labels_of(classes: Sequence[str] | np.ndarray, proba: np.ndarray, seeds: dict[int, str]
              ) -> tuple[list[str | None], np.ndarray]:
    """Every row's most probable class and its probability; the rows in ``seeds`` keep their
    label with confidence 1."""
    n = proba.shape[0]
    best = proba.argmax(axis=1)
    labels: list[str | None] = [str(classes[i]) for i in best]
    confidence = proba[np.arange(n), best].astype(np.float64)
    for r, lab in seeds.items():
        labels[r] = lab
        confidence[r] = 1.0
    return labels, confidence


def label_distribution(embedded: np.ndarray, seeds: dict[int, str], *, n_neighbors: int = 3,
                       method: str = "knn", alpha: float = 0.2,
                       clusters: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(classes, proba): the labelled classes (sorted) and every row's distribution over them,
    spread from the rows in ``seeds`` (see ``propagate_labels``; ``seeds`` not empty)."""
    n = embedded.shape[0]
    rows = np.array(sorted(seeds))
    names = [seeds[r] for r in rows]
    if method == "spreading":
        classes = np.array(sorted(set(names)))
        y = np.full(n, -1)
        y[rows] = np.searchsorted(classes, names)
        model = LabelSpreading(kernel="knn", n_neighbors=n_neighbors, alpha=alpha,
                               max_iter=100).fit(embedded, y)
        proba = np.nan_to_num(model.label_distributions_)
        # Rows the kNN graph never links to a labelled row (a piece of the graph nobody
        # labelled: common with one label per class) get no mass at all; argmax would call
        # them the first class. They take their nearest labelled rows' label instead.
        unreached = proba.sum(axis=1) <= 0
        if unreached.any():
            k = max(1, min(n_neighbors, len(rows)))
            knn = KNeighborsClassifier(n_neighbors=k, weights="distance").fit(
                embedded[rows], np.searchsorted(classes, names))
            near = np.zeros((int(unreached.sum()), len(classes)))
            near[:, knn.classes_] = knn.predict_proba(embedded[unreached])
            if clusters is not None:
                for j, i in enumerate(np.flatnonzero(unreached)):
                    mates = [r for r in rows if clusters[r] == clusters[i]]
                    if mates:
                        votes = np.bincount(np.searchsorted(classes, [seeds[r] for r in mates]),
                                            minlength=len(classes))
                        near[j] = votes / votes.sum()
            proba[unreached] = near
    else:
        k = max(1, min(n_neighbors, len(rows)))
        knn = KNeighborsClassifier(n_neighbors=k, weights="distance").fit(embedded[rows], names)
        proba = knn.predict_proba(embedded)
        classes = knn.classes_
    return np.asarray(classes), np.nan_to_num(proba)


def hungarian_accuracy(true: Sequence[str], pred: Sequence[int | str]) -> float:
    """Frame accuracy after matching predicted classes one-to-one to true labels."""
    t_names, t_idx = np.unique(np.asarray(true, dtype=object).astype(str), return_inverse=True)
    p_names, p_idx = np.unique(np.asarray(pred, dtype=object).astype(str), return_inverse=True)
    overlap = np.zeros((len(p_names), len(t_names)))
    np.add.at(overlap, (p_idx, t_idx), 1)
    rows, cols = linear_sum_assignment(-overlap)
    return float(overlap[rows, cols].sum() / max(len(true), 1))
