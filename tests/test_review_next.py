"""The review-next list: what an annotator looks at next, in the app and in the effort bench."""

from __future__ import annotations

import pandas as pd

from pipeline.labels import review_next


def test_the_least_confident_of_every_cluster_comes_first():
    acts = pd.DataFrame({
        "take_id": ["t"] * 7, "fighter": ["A"] * 7,
        "start_t": [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        "cluster_id": [0, 0, 0, 1, 1, 2, 0],
        "label_source": ["propagated"] * 5 + ["suggested", "human"],
        "confidence": [0.1, 0.2, 0.3, 0.5, 0.6, 0.9, 0.0],
    })
    order = review_next(acts)
    # One of each cluster, least confident first; then each cluster's second; annotators'
    # own labels never (row 6 is least confident of all, but a person labelled it).
    assert order["start_t"].tolist() == [0.0, 3.0, 5.0, 1.0, 4.0, 2.0]
    assert (order["label_source"] != "human").all()
    # Least confident first alone would have reviewed cluster 0 three times before cluster 1.
    plain = acts[acts["label_source"] != "human"].sort_values("confidence")
    assert plain["cluster_id"].tolist()[:3] == [0, 0, 0]


def test_ties_are_broken_by_time_so_the_order_is_the_same_every_run():
    acts = pd.DataFrame({"take_id": ["t", "t", "u"], "fighter": ["B", "A", "A"],
                         "start_t": [2.0, 1.0, 0.0], "cluster_id": [3, 3, 3],
                         "label_source": ["propagated"] * 3, "confidence": [0.5] * 3})
    assert review_next(acts)["start_t"].tolist() == [1.0, 2.0, 0.0]
