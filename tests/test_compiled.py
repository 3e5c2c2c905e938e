"""The compiled engine plays the reference's game: same values, moves, searches and bouts."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import build_small_data
from typer.testing import CliRunner

from pipeline.cli import app
from planner import kernel
from planner.bout import run_bout
from planner.compiled import CompiledPlanner
from planner.decide import Planner, make_planner
from planner.game import BoutGame, answering, decider
from planner.library import load_library
from planner.packed import pack_state, unpack_state
from planner.search import Searcher, minimax
from planner.styles import load_rules, style

PARAMS = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
CFG = PARAMS["planner"]
# The engines' rules under "own": the reference's nested searches (Python inside Python)
# take minutes for a bout; the nested model has tests of its own below, on small beams.
RULES = dataclasses.replace(load_rules(CFG), opponent_model="own")
FULL = (64, 64, 64, 1)  # every move the pruning rules leave, three decisions deep (as bench)
runner = CliRunner()


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("compiled"), takes=2, seconds=40,
                            through="graph")


@pytest.fixture(scope="module")
def lib(data):
    return load_library(data / "curated")


@pytest.fixture(scope="module")
def states(lib):
    """Decision states of a real bout (long against short, strikes drawn)."""
    styles = (style(CFG, "long"), style(CFG, "short"))
    return run_bout(lib, styles, RULES, 12.0, 11, start_distance=1.1,
                    engine="reference").states


@pytest.fixture(scope="module")
def answers(states):
    """The states among them where a fighter answers a strike mid-action."""
    picked = [s for s in states if answering(s[decider(s)])]
    assert len(picked) >= 3  # the game's answer decisions happen in real bouts
    return picked


def both(lib, horizon, beam):
    st = dataclasses.replace(style(CFG, "short"), horizon_s=horizon, beam=beam)
    return BoutGame(lib, (st, st), RULES), CompiledPlanner(lib, (st, st), RULES)


@pytest.mark.parametrize(("horizon", "beam"), [
    (1.0, None), (2.0, None), (3.0, None), (1.0, FULL), (2.0, FULL), (3.0, FULL)])
def test_same_value_and_move_as_the_reference(lib, states, answers, horizon, beam):
    beam = beam or style(CFG, "short").beam
    game, fast = both(lib, horizon, beam)
    # full width: bigger trees; answer decisions (defend or carry on) included
    for s in states[:12] + answers[:4] if beam != FULL else states[:3] + answers[:2]:
        game.for_decision(s)
        want = Searcher(game, order=game.order).search(s, 64)
        got = fast.run(s, nodes=0, deepening=False)
        assert got.value == pytest.approx(want.value, abs=1e-9)
        assert got.label == want.move.label
        assert (got.nodes, got.cutoffs, got.table_hits) == (
            want.stats.nodes, want.stats.cutoffs, want.stats.table_hits)
        if horizon == 1.0 and beam != FULL:
            mm, fast_mm = minimax(game, s, 64), fast.run(s, search="minimax")
            assert fast_mm.label == mm.move.label and fast_mm.nodes == mm.stats.nodes
            assert fast_mm.value == pytest.approx(mm.value, abs=1e-9)


@pytest.mark.parametrize(("horizon", "beam"), [(1.0, (6, 4, 2, 1)), (2.0, (6, 4, 2, 2))])
def test_chance_nodes_give_the_same_expected_values_in_both_engines(lib, states, answers,
                                                                    horizon, beam):
    rules = dataclasses.replace(RULES, landing_model="chance")
    st = dataclasses.replace(style(CFG, "short"), horizon_s=horizon, beam=beam)
    game, fast = BoutGame(lib, (st, st), rules), CompiledPlanner(lib, (st, st), rules)
    threshold = CompiledPlanner(lib, (st, st), RULES)
    differs = 0
    for s in states[:12] + answers[:3]:
        game.for_decision(s)
        want, mm = Searcher(game, order=game.order).search(s, 64), minimax(game, s, 64)
        assert want.value == pytest.approx(mm.value, abs=1e-9)  # alpha-beta over chance nodes
        got, got_mm = fast.run(s, nodes=0, deepening=False), fast.run(s, search="minimax")
        assert got.value == pytest.approx(want.value, abs=1e-9) and got.label == want.move.label
        assert (got.nodes, got.cutoffs, got.table_hits) == (
            want.stats.nodes, want.stats.cutoffs, want.stats.table_hits)
        assert got_mm.nodes == mm.stats.nodes and got_mm.label == mm.move.label
        differs += threshold.run(s, nodes=0, deepening=False).value != pytest.approx(got.value)
    assert differs  # the expected value over landing and missing is another model


def test_decisions_under_the_budget_match_the_reference_exactly(lib, states, answers):
    styles = (style(CFG, "long"), style(CFG, "short"))
    ref, fast = Planner(lib, styles, RULES), make_planner(lib, styles, RULES)
    tight = dataclasses.replace(RULES, budget_nodes=150)  # runs out: the deepest completed
    ref_t, fast_t = Planner(lib, styles, tight), CompiledPlanner(lib, styles, tight)
    once = dataclasses.replace(RULES, deepen=False, budget_nodes=150)  # one search, or deepening
    ref_o, fast_o = Planner(lib, styles, once), CompiledPlanner(lib, styles, once)
    for s in states[:10] + answers[:3]:
        for r, f in ((ref, fast), (ref_t, fast_t), (ref_o, fast_o)):
            (m1, d1), (m2, d2) = r.decide(s), f.decide(s)
            assert m1.label == m2.label and d1.value == pytest.approx(d2.value, abs=1e-9)
            assert (d1.nodes, d1.cutoffs, d1.table_hits, d1.depth, d1.complete) == (
                d2.nodes, d2.cutoffs, d2.table_hits, d2.depth, d2.complete)
    assert not all(fast_t.decide(s)[1].complete for s in states[:10])
    once_decisions = [fast_o.decide(s)[1] for s in states[:10]]
    assert {d.complete for d in once_decisions} == {True, False}  # some fit in 150 nodes
    # One that ran out answers with the deepest search that fits, not the first legal move.
    assert all(d.nodes > 0 and d.depth >= 1 for d in once_decisions)


def test_a_tiny_table_changes_the_cost_not_the_answer(lib, states):
    st = dataclasses.replace(style(CFG, "long"), beam=(8, 6, 3, 2))
    big = CompiledPlanner(lib, (st, st), RULES)
    small = CompiledPlanner(lib, (st, st), dataclasses.replace(RULES, table_entries=2))
    for s in states[:6]:
        a, b = big.run(s), small.run(s)
        assert (a.label, a.value) == (b.label, b.value)


def test_whole_bouts_are_the_same_bytes_with_either_engine(data, tmp_path):
    # Seed 3 with the defaults (the long fighter nests the short one's searches: 4 s, as
    # the reference's nested searches are slow), seeds 4 and 5 under "own" for 8 s.
    own = tmp_path / "own.yaml"
    own.write_text(yaml.safe_dump({**PARAMS, "planner": {**CFG, "opponent_model": "own"}}))
    for seed in (3, 4, 5):
        files = {}
        for engine in ("reference", "compiled"):
            out = tmp_path / engine / f"bout_{seed}"  # the folder name is the bout id
            args = ["bout", "--tables", str(data / "curated"), "--raw", str(data / "raw"),
                    "--out", str(out), "--a", "long", "--b", "short",
                    "--seconds", "4" if seed == 3 else "8", "--seed", str(seed),
                    "--engine", engine]
            result = runner.invoke(app, args + (["--html"] if seed == 3 else
                                                ["--params", str(own)]))
            assert result.exit_code == 0, result.output
            files[engine] = {p.name: p.read_bytes() for p in out.iterdir()
                             if p.name != "summary.json"}
        assert files["reference"] == files["compiled"]
        assert {"bout.parquet", "A.bvh", "B.bvh"} <= set(files["compiled"])


def test_decisions_hinted_by_the_last_one_cost_less_and_the_same_in_both_engines(lib):
    styles = (style(CFG, "long"), style(CFG, "short"))
    bouts = {(engine, hints): run_bout(lib, styles, dataclasses.replace(RULES, hints=hints),
                                       8.0, 11, start_distance=1.1, engine=engine)
             for engine in ("reference", "compiled") for hints in (True, False)}
    first = bouts["compiled", True].table()
    assert all(b.table().equals(first) for b in bouts.values())  # ordering changes no move
    for hints in (True, False):
        nodes = {e: [d.nodes for d in bouts[e, hints].decisions]
                 for e in ("reference", "compiled")}
        assert nodes["reference"] == nodes["compiled"]  # node for node, hints and all
    total = {h: sum(d.nodes for d in bouts["compiled", h].decisions) for h in (True, False)}
    assert total[True] < total[False]


def test_the_ring_is_the_same_in_both_engines_and_moves_the_searches(lib, states):
    st = style(CFG, "short")
    tight = dataclasses.replace(RULES, ring_m=0.7)  # the start alone is at its ropes
    game, fast = BoutGame(lib, (st, st), tight), CompiledPlanner(lib, (st, st), tight)
    free = BoutGame(lib, (st, st), dataclasses.replace(RULES, ring_m=0.0))
    moved = 0
    for s in states[:12]:
        want = Searcher(game.for_decision(s), order=game.order).search(s, 64)
        got = fast.run(s, nodes=0, deepening=False)
        assert got.value == pytest.approx(want.value, abs=1e-9)
        assert got.label == want.move.label and got.nodes == want.stats.nodes
        unroped = Searcher(free.for_decision(s), order=free.order).search(s, 64)
        moved += abs(unroped.value - want.value) > 1e-6
    assert moved >= 4  # the ropes count in a third or more of these decisions


# A compiled bout's every decision and score, to the bit (run here and in a child process).
_BOUT_BITS = """
import json, sys, yaml
from planner.bout import run_bout
from planner.library import load_library
from planner.styles import load_rules, style
cfg = yaml.safe_load(open(sys.argv[1]))["planner"]
bout = run_bout(load_library(sys.argv[2]), (style(cfg, "long"), style(cfg, "short")),
                load_rules(cfg), 10.0, 11, start_distance=1.1, engine="compiled")
print(json.dumps([[d.nodes, d.label, d.value.hex()] for d in bout.decisions]
                 + [s.score.hex() for s in bout.states]))
"""


def _has_avx512() -> bool:
    try:  # numpy's own record of the CPU features it dispatches on (private, hence the guard)
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:
        return False
    return bool(__cpu_features__.get("AVX512_SKX"))


@pytest.mark.skipif(not _has_avx512(), reason="no AVX-512: both runs take the same kernels")
def test_a_bout_is_the_same_bits_with_numpys_avx512_kernels_off(data):
    """numpy's float64 exp, sin and cos run AVX-512 kernels where the CPU has them, with other
    last bits than the C library's; a bout's scores and its searches' node counts must not
    follow them (they moved experiments.json's bytes between machines)."""
    args = [sys.executable, "-c", _BOUT_BITS, str(Path(__file__).resolve().parents[1]
                                                 / "params.yaml"), str(data / "curated")]
    runs = [subprocess.run(args, capture_output=True, text=True, check=True,
                           env={**os.environ, **extra}).stdout
            for extra in ({}, {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"})]
    here, plain = (json.loads(r) for r in runs)
    assert len(here) > 20 and here == plain


def test_answers_from_guard_only_are_the_same_bouts_in_both_engines(lib):
    styles = (style(CFG, "long"), style(CFG, "short"))
    guard_only = dataclasses.replace(RULES, answer_from=("idle",))
    bouts = {e: run_bout(lib, styles, guard_only, 8.0, 11, start_distance=1.1, engine=e)
             for e in ("reference", "compiled")}
    assert bouts["reference"].table().equals(bouts["compiled"].table())
    assert ([d.nodes for d in bouts["reference"].decisions]
            == [d.nodes for d in bouts["compiled"].decisions])

    def answered_from(bout):
        game = BoutGame(lib, styles, RULES)
        return {game.kinds[side][s[side].label].category for s in bout.states
                for side in (decider(s),) if answering(s[side])}

    assert answered_from(bouts["compiled"]) == {"idle"}
    default = run_bout(lib, styles, RULES, 8.0, 11, start_distance=1.1, engine="compiled")
    assert "transition" in answered_from(default)  # what guard-only takes away


def test_each_style_s_half_life_is_the_same_bouts_in_both_engines(lib):
    """planner.half_life_share: the 3-s fighter weighs its line over 1.5 s, the 1-s one over
    0.5 s; the kernel reads the decider's from the packed styles as the game does."""
    cfg = {**CFG, "half_life_share": 0.5}
    styles = (style(cfg, "long"), style(cfg, "short"))
    bouts = {e: run_bout(lib, styles, RULES, 8.0, 11, start_distance=1.1, engine=e)
             for e in ("reference", "compiled")}
    assert bouts["reference"].table().equals(bouts["compiled"].table())
    assert ([d.nodes for d in bouts["reference"].decisions]
            == [d.nodes for d in bouts["compiled"].decisions])
    assert ([d.value for d in bouts["reference"].decisions]
            == pytest.approx([d.value for d in bouts["compiled"].decisions]))
    flat = {**CFG, "half_life_share": 0}
    common = (style(flat, "long"), style(flat, "short"))  # both at planner.half_life_s
    default = run_bout(lib, common, RULES, 8.0, 11, start_distance=1.1, engine="compiled")
    assert ([d.value for d in default.decisions]
            != pytest.approx([d.value for d in bouts["compiled"].decisions]))


def test_b_first_at_ties_is_the_same_bouts_in_both_engines(lib):
    """planner.first_at_ties: the kernel reads the tie order from the packed rules, for who
    decides and whose strike resolves first, as the game does."""
    styles = (style(CFG, "short"), style(CFG, "short"))
    b_first = dataclasses.replace(RULES, first_at_ties="B")
    bouts = {e: run_bout(lib, styles, b_first, 8.0, 5, start_distance=0.9, engine=e,
                         performers=("A", "A"))  # one performer's guard: both due together
             for e in ("reference", "compiled")}
    assert bouts["reference"].table().equals(bouts["compiled"].table())
    assert ([(d.fighter, d.nodes) for d in bouts["reference"].decisions]
            == [(d.fighter, d.nodes) for d in bouts["compiled"].decisions])
    assert bouts["compiled"].decisions[0].fighter == "B"
    a_first = run_bout(lib, styles, RULES, 8.0, 5, start_distance=0.9, engine="compiled",
                       performers=("A", "A"))
    assert not a_first.table().equals(bouts["compiled"].table())


def test_a_strike_landing_after_the_bell_counts_for_nothing(lib):
    """The last decision resolves the strikes up to the next one, past the bell too: those
    are not hits, defenses or cuts of the bout (every hit of its table lands before the
    bell, on a victim reacting then: a reaction it starts, or one an earlier hit started,
    since a hit does not restart a reaction)."""
    styles = (style(CFG, "long"), style(CFG, "short"))
    past_the_bell = 0
    for seconds in np.arange(2.0, 6.01, 0.25):
        bout = run_bout(lib, styles, RULES, float(seconds), 3, start_distance=0.9)
        t, s = bout.table(), bout.summary
        for r in t[t.hit_landed == True].itertuples():  # noqa: E712
            # the clip proper starts after the frames bridging it to the action before
            before = t[(t.fighter == r.fighter) & (t.start_t < r.start_t)].sort_values("start_t")
            bridge = lib.successors[r.fighter].get(before.label.iloc[-1], {}).get(r.label, 0.0) \
                if len(before) else 0.0
            lands = r.start_t + bridge + lib.kinds[r.fighter][r.label].impact_s
            assert lands < seconds, r
            assert len(t[(t.fighter != r.fighter) & (t.category == "reaction")
                         & (t.start_t <= lands + 1e-9) & (t.end_t > lands)]), r
        resolved = sum(b.hits + b.defenses for b in (bout.final.a, bout.final.b))
        counted = sum(s["hits"].values()) + sum(s["defenses"].values())
        assert counted <= resolved
        past_the_bell += counted < resolved
    assert past_the_bell  # some of these bouts had a strike resolved after the bell


def test_packing_keeps_every_field(states, answers):
    n = len(states[0].a.usage)
    for s in states[:5] + answers[:2]:
        assert unpack_state(pack_state(s, n), n) == s


def test_pythons_hypot_to_the_last_bit():
    rng = np.random.default_rng(0)
    xy = np.concatenate([rng.uniform(-3, 3, (20000, 2)), rng.normal(0, 1e-4, (2000, 2))])
    assert all(kernel.pyhypot(x, y) == math.hypot(x, y) for x, y in xy)


def test_a_time_limit_still_answers(lib, states):
    st = dataclasses.replace(style(CFG, "long"), beam=FULL)
    fast = CompiledPlanner(lib, (st, st), RULES)
    got = fast.run(states[0], nodes=0, seconds=1e-4)
    assert got.label is not None and not got.complete


def test_unknown_engine_is_refused(lib):
    with pytest.raises(ValueError, match="engine must be one of compiled, reference"):
        make_planner(lib, (style(CFG, "short"),) * 2, RULES, engine="gpu")


def test_the_nested_opponent_model_matches_the_reference(lib, states, answers):
    # The longer-sighted fighter cuts the other's decisions to its own search's choice; the
    # shorter one searches as "own" does. Small beams keep the reference's nested searches
    # (Python inside Python) short.
    far = dataclasses.replace(style(CFG, "long"), horizon_s=1.6, beam=(4, 3, 2))
    near = dataclasses.replace(style(CFG, "short"), horizon_s=0.8, beam=(4, 2))
    nested = dataclasses.replace(RULES, opponent_model="nested")
    styles = (far, near)
    ref, fast = Planner(lib, styles, nested), CompiledPlanner(lib, styles, nested)
    own = CompiledPlanner(lib, styles, RULES)
    for s in states[:8] + answers[:2]:
        (m1, d1), (m2, d2) = ref.decide(s), fast.decide(s)
        assert m1.label == m2.label and d1.value == pytest.approx(d2.value, abs=1e-9)
        assert (d1.nodes, d1.cutoffs, d1.table_hits, d1.depth, d1.complete) == (
            d2.nodes, d2.cutoffs, d2.table_hits, d2.depth, d2.complete)
    # Both engines ask for the same replies and remember them alike.
    assert ref.replies == fast.replies and ref.replies[0] > 0
    # reply_horizon decider (params.yaml): replies whose own horizon reaches past the
    # decider's were cut there, and remembered with that end; the others were not.
    assert nested.reply_horizon == "decider"
    cut = [k for k in ref._replies.memo if type(k) is tuple]
    assert 0 < len(cut) < len(ref._replies.memo)
    asked, recalled = fast.replies
    changed = 0
    for s in states[:8] + answers[:2]:
        plain = own.run(s, hints=False)
        mine = fast.run(s, hints=False)
        if decider(s) == 1:  # the 0.8-s fighter does not nest: "own" to the last bit
            assert (mine.label, mine.value, mine.nodes) == (plain.label, plain.value,
                                                            plain.nodes)
        else:
            changed += (mine.value, mine.nodes) != (plain.value, plain.nodes)
    assert changed  # modelling the opponent's own search is another model
    assert {decider(s) for s in states[:8]} == {0, 1}
    # The same states searched again: every reply comes from the memo.
    assert fast.replies == (2 * asked, recalled + asked) and own.replies == (0, 0)
    ref_mm, fast_mm = (Planner(lib, styles, nested, "minimax"),
                       CompiledPlanner(lib, styles, nested, "minimax"))
    for s in [s for s in states[:8] if decider(s) == 0][:2]:
        (m1, d1), (m2, d2) = ref_mm.decide(s), fast_mm.decide(s)
        assert (m1.label, d1.nodes) == (m2.label, d2.nodes)
        assert d1.value == pytest.approx(d2.value, abs=1e-9)


def test_a_nested_reply_is_the_same_whatever_the_past_and_the_memo_changes_no_decision(
        lib, states):
    # A reply is the opponent's search from the state settled (score and tallies 0): the
    # opponent's own search answers the same whatever score and tallies the state carries,
    # so the bout's memo may hand a reply on wherever the state recurs.
    from planner.decide import settled

    far = dataclasses.replace(style(CFG, "long"), horizon_s=1.6, beam=(4, 3, 2))
    near = dataclasses.replace(style(CFG, "short"), horizon_s=0.8, beam=(4, 2))
    nested = dataclasses.replace(RULES, opponent_model="nested")
    opponent = CompiledPlanner(lib, (far, near), dataclasses.replace(RULES,
                                                                     opponent_model="own"))
    theirs = [s for s in states if decider(s) == 1][:6]
    assert len(theirs) == 6
    for s in theirs:
        other = s._replace(a=s.a._replace(damage=s.a.damage + 2.5, hits=s.a.hits + 3),
                           b=s.b._replace(defenses=s.b.defenses + 4), score=s.score - 7.25)
        assert settled(other) == settled(s) != s
        assert opponent.run(other).label == opponent.run(settled(s)).label == \
            opponent.run(s).label
    mine = [s for s in states if decider(s) == 0][:6]
    warm = CompiledPlanner(lib, (far, near), nested)
    seen = [warm.run(s, hints=False) for s in mine + mine]  # the second pass: all remembered
    asked, recalled = warm.replies
    assert asked > 0 and recalled >= asked // 2
    for s, got in zip(mine + mine, seen, strict=True):
        cold = CompiledPlanner(lib, (far, near), nested).run(s, hints=False)
        assert (got.label, got.value, got.nodes) == (cold.label, cold.value, cold.nodes)
    own = dataclasses.replace(RULES, opponent_model="own")
    assert CompiledPlanner(lib, (far, near), own).replies == (0, 0)


def test_a_nested_reply_is_the_opponents_own_choice(lib, states):
    from planner.decide import _Nested, _Replies

    styles = (dataclasses.replace(style(CFG, "long"), horizon_s=2.0), style(CFG, "short"))
    nested = dataclasses.replace(RULES, opponent_model="nested", reply_horizon="own")
    model, replies = BoutGame(lib, styles, nested), _Replies(BoutGame(lib, styles, nested),
                                                             nested)
    opponent = CompiledPlanner(lib, styles, RULES)  # B's own search, as it plays
    checked = wide = 0
    for state in states[:12]:
        if decider(state) != 0:
            continue
        own = [m.label for m in model.for_decision(state).moves(state)]
        game = _Nested(model.for_decision(state), replies, 0)
        mine = game.moves(state)
        assert [m.label for m in mine] == own  # the decider's own moves: its beam
        wide += len(mine) > 1
        for move in mine[:3]:
            child = move.child
            if decider(child) == 1 and not model.is_terminal(child):
                (reply,) = game.moves(child)  # B's moves in A's tree: the one it would play
                assert reply.label == opponent.run(child).label
                checked += 1
    assert checked >= 3 and wide >= 2


def test_a_reply_cut_at_the_deciders_horizon_looks_no_further_and_is_kept_by_its_end(
        lib, states):
    # reply_horizon decider: the opponent's search that the decider plays out ends where the
    # decider's own horizon does, when the opponent's would reach further; an end beyond the
    # opponent's own horizon cuts nothing.
    from planner.decide import _Replies, settled
    from planner.search import Budget

    styles = (dataclasses.replace(style(CFG, "long"), horizon_s=2.0), style(CFG, "short"))
    h = styles[1].horizon_s
    cut_rules = dataclasses.replace(RULES, opponent_model="nested", reply_horizon="decider")
    whole_rules = dataclasses.replace(cut_rules, reply_horizon="own")
    theirs = [s for s in states if decider(s) == 1][:8]
    assert len(theirs) == 8
    differs = 0
    for s in theirs:
        cut = _Replies(BoutGame(lib, styles, cut_rules), cut_rules)
        whole = _Replies(BoutGame(lib, styles, whole_rules), whole_rules)
        own = whole(s, s.t + 0.2)  # "own" ignores the decider's end
        assert cut(s) == cut(s, s.t + h + 0.5) == own  # no cut: one reply, the second recalled
        assert cut.tally == [2, 1] and list(cut.memo) == [settled(s)]
        near = cut(s, s.t + 0.2)
        assert cut(s, s.t + 0.2) == near and cut.tally == [4, 2]  # kept by state and end
        cut(s, s.t + 0.4)
        assert cut.tally == [5, 2] and len(cut.memo) == 3
        differs += near != own
        # The cut reply is the opponent's search with its horizon ending at the cut.
        game = BoutGame(lib, styles, whole_rules).for_decision(s)
        game.horizon_end = s.t + 0.2
        found = Searcher(game, order=game.order).once(
            settled(s), 64, Budget(nodes=cut_rules.budget_nodes, depth=64)).move
        assert near == found.label
    assert differs  # looking 0.2 s ahead, not 1 s, changes some replies
