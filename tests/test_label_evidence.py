"""The evidence on labels: own strikes decide attacks, the opponent's attacks where a defense
or a reaction can be; the label suggester as a prior on propagated labels."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pipeline.config import Taxon
from pipeline.suggest import LabelSuggester, answered, constrained, unanswered

TAXA = {"jab": Taxon("attack", "l_hand"), "front_kick": Taxon("attack", "r_foot"),
        "parry": Taxon("defense"), "head_hit": Taxon("reaction"), "guard": Taxon("idle"),
        "step_back": Taxon("defense"), "step_backward": Taxon("transition")}
CLASSES = ["front_kick", "guard", "head_hit", "jab", "parry", "step_back", "step_backward"]


def test_no_defense_and_no_reaction_where_the_opponent_does_not_attack():
    proba = np.array([[0.1, 0.1, 0.1, 0.1, 0.2, 0.3, 0.1]] * 2)
    out = unanswered(proba, CLASSES, TAXA, [True, False])
    assert np.allclose(out[0], proba[0])
    assert out[1, [2, 4, 5]].sum() == 0 and out[1].sum() == pytest.approx(1)
    assert CLASSES[int(out[1].argmax())] in ("front_kick", "guard", "jab", "step_backward")
    # A row the rule leaves no probability keeps what it had.
    lone = np.array([[0.0, 0.0, 0.5, 0.0, 0.5, 0.0, 0.0]])
    assert np.allclose(unanswered(lone, CLASSES, TAXA, [False]), lone)


def test_the_own_strikes_decide_the_attacks():
    proba = np.array([[0.2, 0.2, 0.1, 0.2, 0.1, 0.1, 0.1]] * 2)
    out = constrained(proba, CLASSES, ["l_hand", None], TAXA)
    assert out[0, 3] == pytest.approx(1.0)
    assert out[1, [0, 3]].sum() == 0 and out[1].sum() == pytest.approx(1)


def test_soft_evidence_weighs_the_classes_instead_of_ruling_them_out():
    proba = np.array([[0.2, 0.2, 0.1, 0.2, 0.1, 0.1, 0.1]] * 2)
    out = constrained(proba, CLASSES, ["l_hand", None], TAXA, unstruck=0.5, struck=0.1)
    # A struck row: the jab (l_hand attack) keeps its weight, every other class a tenth.
    assert out[0, 3] / out[0, 1] == pytest.approx(0.2 / (0.1 * 0.2))
    assert out[0, 0] / out[0, 1] == pytest.approx(1.0)  # the kick has the wrong limb
    # An unstruck row: attacks at half their weight, the rest as they were.
    assert out[1, 3] / out[1, 1] == pytest.approx(0.5) and out[1, 0] / out[1, 1] == 0.5
    assert np.allclose(out.sum(axis=1), 1.0)
    # Weights of 1 leave the forest alone.
    assert np.allclose(constrained(proba, CLASSES, ["l_hand", None], TAXA, 1.0, 1.0), proba)


def test_the_suggester_is_trusted_as_far_as_the_annotators_bear_it_out():
    X = np.array([[0.0], [0.1], [1.0], [1.1]])
    s = LabelSuggester(n_estimators=5, random_state=0).fit(X, np.array(["a", "a", "b", "b"]))
    opinion = s.predict_proba(np.array([[0.05], [1.05], [0.0]]))
    assert s.trust(opinion, {0: "a", 1: "b"}) == 1.0
    assert s.trust(opinion, {0: "a", 1: "a"}) == 0.5
    assert s.trust(opinion, {0: "b", 1: "a", 2: "b"}) == 0.0
    # Labels it has never seen say nothing either way.
    assert s.trust(opinion, {0: "a", 1: "mine"}) == 1.0 and s.trust(opinion, {0: "mine"}) == 0.0


def test_a_segment_is_answered_when_an_opponent_s_attack_comes_near_it():
    segs = pd.DataFrame({"take_id": ["t"] * 5 + ["u"],
                         "fighter": ["A", "A", "B", "B", "B", "B"],
                         "start_t": [0.0, 1.0, 0.5, 1.25, 3.0, 0.5],
                         "end_t": [1.0, 2.0, 1.05, 2.0, 4.0, 1.0]})
    attack = np.array([True, False, False, False, False, False])
    out = answered(segs, attack, 0.2)
    # B's segments starting within 0.2 s of A's attack's end answer it; A's own never do,
    # nor another take's.
    assert out.tolist() == [False, False, True, False, False, False]
    assert answered(segs, attack, 0.3).tolist() == [False, False, True, True, False, False]


def test_the_suggester_s_prior_favours_what_it_believes_and_is_neutral_on_new_classes():
    X = np.array([[0.0], [0.1], [1.0], [1.1]])
    s = LabelSuggester(n_estimators=5, random_state=0).fit(X, np.array(["a", "a", "b", "b"]))
    opinion = s.predict_proba(np.array([[0.05], [1.05]]))
    factor = s.prior(opinion, ["a", "b", "mine"], 1.0)
    assert factor[0, 0] > factor[0, 1] and factor[1, 1] > factor[1, 0]
    assert factor[0, 2] == pytest.approx(0.5) == factor[1, 2]  # uniform share of 2 classes
    assert np.allclose(s.prior(opinion, ["a", "b"], 0.0), 1.0)
