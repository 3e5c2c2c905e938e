"""The bout game: temporal expansion, forced reactions, the objective, pruning and styles."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pandas as pd
import pytest
import yaml

from planner.game import CARRY_ON, BoutGame, State, answering, decider, position, striking
from planner.library import build_library
from planner.search import MAX, MIN, Searcher, minimax
from planner.styles import StyleError, load_rules, load_styles, style

PARAMS = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
CFG = PARAMS["planner"]
RULES = load_rules(CFG)

# label: (category, duration s, dz m, impact s, limb)
TOY = {
    "guard": ("idle", 0.5, 0.0, None, None),
    "jab": ("attack", 0.4, 0.0, 0.2, "l_hand"),
    "parry": ("defense", 0.3, 0.0, None, None),
    "step_forward": ("transition", 0.4, 0.25, None, None),
    "step_backward": ("transition", 0.4, -0.25, None, None),
    "head_hit": ("reaction", 0.5, -0.1, None, None),
}


def toy_library(success: float = 0.9, latest: float = 0.15, kinds=TOY):
    rows = []
    for fighter in "AB":
        for label, (cat, dur, dz, imp, limb) in kinds.items():
            rows.append(dict(fighter=fighter, label=label, category=cat, duration_s=dur,
                             dx=0.0, dz=dz, dyaw=0.0, start_t=10.0,
                             impact_t=None if imp is None else 10.0 + imp, limb=limb,
                             start_frame=600, end_frame=600 + round(dur * 60)))
    table = pd.DataFrame([
        dict(attack_label="jab", defense_label="parry", success_rate=success,
             delay_p90_s=latest),
        dict(attack_label="jab", defense_label="none", success_rate=0.0, delay_p90_s=None)])
    return build_library(pd.DataFrame(rows), table)


def toy_game(a="short", b="short", beam=None, **rules):
    styles = [style(CFG, a), style(CFG, b)]
    if beam is not None:
        styles = [dataclasses.replace(st, beam=beam) for st in styles]
    if "half_life_s" in rules:  # every fighter at the rules' half-life, not its style's share
        styles = [dataclasses.replace(st, half_life_s=None, half_life_share=0.0)
                  for st in styles]
    return BoutGame(toy_library(), tuple(styles), dataclasses.replace(RULES, **rules))


def labels(game, moves):
    return [m.label for m in moves]


def test_decision_appears_when_an_action_ends_and_the_other_keeps_running():
    game = toy_game()
    s0 = game.start(distance=1.5)
    # Simultaneity rule: both guards end together, A decides first, then B at the same time.
    assert game.to_move(s0) == MAX and s0.t == pytest.approx(0.5)
    s1 = game.for_decision(s0).choose(s0, "step_forward").child
    assert game.to_move(s1) == MIN and s1.t == pytest.approx(0.5)
    s2 = game.choose(s1, "guard").child  # B: 0.5 .. 1.0; A: step 0.5 .. 0.9
    assert game.to_move(s2) == MAX and s2.t == pytest.approx(0.9)
    s3 = game.choose(s2, "guard").child  # A: 0.9 .. 1.4, B's guard still running
    assert s3.b == s2.b and game.to_move(s3) == MIN and s3.t == pytest.approx(1.0)
    # A stepped 0.25 m towards B along +z (the two start either side of the ring's centre).
    assert position(s3.a, 0.9)[1] == pytest.approx(-0.75 + 0.25)


def test_strike_that_lands_cuts_the_victim_with_a_forced_reaction():
    game = toy_game()
    s0 = game.start(distance=0.6)  # inside the jab's reach
    s1 = game.for_decision(s0).choose(s0, "jab").child  # impact at 0.7
    s2 = game.choose(s1, "guard").child  # B does nothing about it
    b = s2.b
    assert game.labels[b.label] == "head_hit" and b.start == pytest.approx(0.7)
    assert b.damage == pytest.approx(RULES.damage["jab"]) and s2.a.hits == 1
    assert s2.score > s1.score  # A's F_fight
    # Parried in time (started 0.0 s after the jab, latest 0.15): it does not land.
    s2p = game.choose(s1, "parry").child
    assert game.labels[s2p.b.label] == "parry" and s2p.a.hits == 0 and s2p.b.defenses == 1
    assert s2p.b.damage == pytest.approx(0.1 * RULES.damage["jab"])  # 10% still gets through


def _jab_mid_guard(game):
    """A steps in (0.5 .. 0.9) while B guards (0.5 .. 1.0); A jabs at 0.9 (impact 1.1)."""
    s0 = game.start(distance=0.85)
    s1 = game.for_decision(s0).choose(s0, "step_forward").child
    s2 = game.choose(s1, "guard").child
    return game.for_decision(s2).choose(s2, "jab").child


def test_a_strike_launched_opens_an_answer_decision_for_a_guarding_defender():
    game = toy_game()
    s3 = _jab_mid_guard(game)
    # B sees the jab after the perception delay, mid-guard: its decision, before its end.
    assert game.side(s3) == 1 and answering(s3.b)
    assert s3.t == pytest.approx(0.9 + RULES.perception_s) and s3.b.end == pytest.approx(1.0)
    game.for_decision(s3)
    assert labels(game, game.moves(s3)) == ["parry", CARRY_ON]  # defenses, or carry on
    parried = game.choose(s3, "parry").child
    b = parried.b
    assert game.labels[b.label] == "parry" and b.start == pytest.approx(s3.t)
    assert (b.x0, b.z0) == pytest.approx(position(s3.b, s3.t)[:2])  # cut where it got to
    assert parried.a.hits == 0 and b.defenses == 1 and b.usage[game.index["parry"]] == 1
    carried = game.choose(s3, CARRY_ON).child
    assert carried.b[:10] == s3.b[:10] and carried.b.alert == math.inf
    assert sum(carried.b.usage) == sum(s3.b.usage)  # no action started
    landed = game.for_decision(carried).choose(carried, "guard").child  # 1.0: B guards on
    assert landed.a.hits == 1 and game.labels[landed.b.label] == "head_hit"
    # The search weighs the answer: when a parry at B's own decision (1.0, 0.1 s after the
    # jab's launch) would be too late, it parries now rather than let the jab land.
    late = BoutGame(toy_library(latest=0.06), (style(CFG, "short"),) * 2, RULES)
    s3 = _jab_mid_guard(late)
    late.for_decision(s3)
    assert Searcher(late, order=late.order).search(s3, 64).move.label == "parry"


def test_no_answer_when_busy_or_when_the_strike_comes_before_the_delay():
    game = toy_game()
    s0 = game.start(distance=0.6)
    # Both decide at 0.5: B's own decision comes before it could answer.
    s1 = game.for_decision(s0).choose(s0, "jab").child
    assert not answering(s1.b) and s1.b.alert == math.inf
    # A defender in a strike of its own (not guard or a transition) has no answer.
    busy = s0._replace(b=s0.b._replace(label=game.index["jab"], end=1.2))
    s2 = game.for_decision(busy).choose(busy, "jab").child
    assert s2.b.alert == math.inf
    late = toy_game(perception_s=0.3)  # seen only after the jab would land
    s3 = _jab_mid_guard(late)
    assert not answering(s3.b)


@pytest.mark.parametrize(("answer_from", "answers"), [
    (("idle", "transition"), {"guard", "step_backward"}),  # the default: the rule
    (("idle",), {"guard"}),
    (("idle", "transition", "defense"), {"guard", "step_backward", "parry"})])
def test_answers_cut_short_only_the_categories_of_answer_from(answer_from, answers):
    game = toy_game(answer_from=answer_from)
    s0 = game.start(distance=0.85)
    s1 = game.for_decision(s0).choose(s0, "step_forward").child
    s2 = game.choose(s1, "guard").child  # A steps in (0.5 .. 0.9), B guards (0.5 .. 1.0)
    got = set()
    for label in ("guard", "step_backward", "parry"):  # B doing this, A jabs at 0.9
        doing = s2._replace(b=s2.b._replace(label=game.index[label]))
        s3 = game.for_decision(doing).choose(doing, "jab").child
        if answering(s3.b):
            got.add(label)
    assert got == answers


@pytest.mark.parametrize(("latest", "parried"), [(0.15, True), (0.05, False)])
def test_a_defense_later_than_any_that_worked_does_not_count(latest, parried):
    # Seen too late to answer mid-guard (0.65 > 0.6): B's own decision comes at 0.6.
    rules = dataclasses.replace(RULES, perception_s=0.15)
    game = BoutGame(toy_library(latest=latest), (style(CFG, "short"),) * 2, rules)
    s0 = game.start(distance=0.6)
    s0 = s0._replace(b=s0.b._replace(end=0.6))  # B is busy until 0.6
    s1 = game.for_decision(s0).choose(s0, "jab").child  # A: jab at 0.5, impact at 0.7
    s2 = game.choose(s1, "parry").child  # B parries 0.1 s after the jab started
    assert (game.labels[s2.b.label] == "parry") is parried
    assert s2.a.hits == (0 if parried else 1)


def test_moves_prune_interpenetration_back_turning_and_ignoring_a_strike():
    game = toy_game(beam=(9,))
    s0 = game.for_decision(game.start(distance=0.62)).start(distance=0.62)
    # Stepping 0.25 m forward from 0.62 m would leave the bodies 0.37 m apart.
    assert labels(game, game.moves(s0)) == ["guard", "jab", "parry", "step_backward"]
    # A's jab is coming (in reach): B may parry it or step out of reach, nothing else.
    s1 = game.choose(s0, "jab").child
    assert labels(game, game.moves(s1)) == ["parry", "step_backward"]
    # With its back to A and no re-facing allowed, every move of B's ends with its back
    # turned: then none is pruned (a fighter always has a move).
    g2 = toy_game(beam=(9,), max_turn_rad=0.0)
    far = g2.start(distance=1.6)
    turned = far._replace(b=far.b._replace(yaw0=0.0, yaw1=0.0))
    s2 = g2.for_decision(turned).choose(turned, "guard").child
    assert len(g2.moves(s2)) == len(g2._table[1][s2.b.label].labels) == 5
    # Facing A again (re-facing allowed), B keeps them all but the step into A.
    s3 = game.for_decision(far).choose(far, "guard").child
    assert len(game.moves(s3)) == 5


def test_an_opponent_lunging_in_does_not_prune_the_defense_that_stands_its_ground():
    # A jab that closes 0.3 m by itself (as the synthetic strikes do), thrown from 0.6 m:
    # it ends 0.3 m from B, inside min_separation_m, whatever B does short of retreating.
    lunge = {**TOY, "jab": ("attack", 0.4, 0.3, 0.2, "l_hand")}
    game = BoutGame(toy_library(kinds=lunge), (style(CFG, "short"),) * 2, RULES)
    s3 = _jab_mid_guard(game)
    assert answering(s3.b)
    game.for_decision(s3)
    # The parry stands where B is: the overlap is A's doing, so B may still parry (the rule
    # that pruned it left B only carrying on, and the jab landed).
    assert labels(game, game.moves(s3)) == ["parry", CARRY_ON]
    parried = game.choose(s3, "parry").child
    assert parried.a.hits == 0 and parried.b.defenses == 1
    # A step into the other is still the mover's doing: the test above prunes it.


@pytest.mark.parametrize(("share", "lands"), [(None, False), (1.0, True)])
def test_a_striker_is_where_its_clips_are_when_they_land(share, lands):
    # A 0.4-s jab lunging 0.3 m that lands at 0.1 s: by time a quarter of the lunge is done
    # (0.075 m), by its clips (share 1.0) all of it. From 0.9 m only the latter reaches.
    lunge = {**TOY, "jab": ("attack", 0.4, 0.3, 0.1, "l_hand")}
    lib = toy_library(kinds=lunge)
    if share is not None:
        for kinds in lib.kinds.values():
            kinds["jab"] = dataclasses.replace(kinds["jab"], impact_share=share)
    game = BoutGame(lib, (style(CFG, "short"),) * 2, RULES)
    s0 = game.start(distance=0.9)
    s1 = game.for_decision(s0).choose(s0, "jab").child  # impact at 0.6, B guards to 0.5
    s2 = game.choose(s1, "guard").child  # B carries on guarding
    assert (s2.a.hits == 1) is lands
    struck = s1.a._replace(impact=0.6)
    x, z, _ = striking(struck, game.kinds[0][game.index["jab"]], 0.6)
    along = 0.3 if share else 0.3 * 0.1 / 0.4
    assert (x, z) == pytest.approx((0.0, -0.45 + along))


def test_re_facing_turns_each_action_towards_the_opponent_within_a_limit():
    game = toy_game()
    s0 = game.start(distance=1.2)
    off = s0._replace(a=s0.a._replace(yaw0=math.radians(60), yaw1=math.radians(60)))
    s1 = game.for_decision(off).choose(off, "guard").child
    assert s1.a.yaw0 == pytest.approx(math.radians(60 - 40))  # max_turn_deg 40


def test_beam_keeps_the_best_immediate_moves_and_narrows_with_time():
    game = toy_game(beam=(2, 1))
    s0 = game.start(distance=1.5)
    game.for_decision(s0)
    ms = game.moves(s0)
    assert len(ms) == 2 and labels(game, ms) == sorted(labels(game, ms))
    s1 = ms[0].child  # one decision later: B's, with the second width
    assert game.beam_width(sum(s1.a.usage) + sum(s1.b.usage)) == 1
    assert len(game.moves(s1)) == 1


def test_styles_prefer_their_range():
    lib = toy_library()
    close = BoutGame(lib, (style(CFG, "infighter"), style(CFG, "short")), RULES)
    far = BoutGame(lib, (style(CFG, "outboxer"), style(CFG, "short")), RULES)
    s0 = close.start(distance=1.0)
    for g, want in ((close, "step_forward"), (far, "step_backward")):
        g.for_decision(s0)
        gains = {m.label: m.gain for m in g.moves(s0) if m.label.startswith("step")}
        assert max(gains, key=gains.get) == want


def test_horizon_ends_the_search_and_values_add_up_the_route():
    game = toy_game()
    s0 = game.start(distance=1.5)
    game.for_decision(s0)
    assert game.horizon_end == pytest.approx(0.5 + 1.0)
    result = Searcher(game, order=game.order).search(s0, 64)
    assert result.stats.complete and result.value == minimax(game, s0, 64).value
    # Following the best line by hand gives a leaf whose score is the value.
    s = s0
    while not game.is_terminal(s):
        pick = minimax(game, s, 64)
        s = game.play(s, pick.move)
    assert s.score == pytest.approx(result.value)


def test_a_strike_in_flight_at_the_horizon_counts_its_expected_damage():
    # A jabs at 0.5 s (impact 0.7 s); B, guarding until 2 s, answers at 0.55 s: past a
    # horizon at 0.54 s, so the line ends with the jab in the air.
    values = {}
    for mode in ("expected", "ignore"):
        for hl in (0.0, 0.4):
            game = toy_game(horizon_strikes=mode, half_life_s=hl)
            s0 = game.start(distance=0.6)
            s0 = s0._replace(b=s0.b._replace(end=2.0))
            game.for_decision(s0)
            game.horizon_end = 0.54
            child = game.play(s0, game.choose(s0, "jab"))
            assert game.is_terminal(child) and child.a.impact == pytest.approx(0.7)
            values[mode, hl] = game.value(child)
    # In reach, aimed, no defense running: the jab's whole damage (1.0, wf 1.0) for A, as
    # much of it as comes 0.2 s after the decision under a half-life.
    assert values["expected", 0.0] - values["ignore", 0.0] == pytest.approx(1.0)
    assert values["expected", 0.4] - values["ignore", 0.4] == pytest.approx(0.5 ** 0.5)
    # Before the horizon nothing is settled: the strike resolves when it lands.
    game = toy_game(horizon_strikes="expected")
    s0 = game.start(distance=0.6)
    game.for_decision(s0)
    child = game.play(s0, game.choose(s0, "jab"))
    assert not game.is_terminal(child) and child.score == toy_game(
        horizon_strikes="ignore").for_decision(s0).play(s0, game.choose(s0, "jab")).score


def test_real_state_equality_of_minimax_and_alphabeta_on_toy_trees():
    game = toy_game("infighter", "outboxer", beam=(3, 2))
    s0 = game.start(distance=0.9)
    game.for_decision(s0)
    want = minimax(game, s0, 64)
    for order, table in ((None, False), (game.order, False), (game.order, True)):
        got = Searcher(game, order=order, use_table=table).search(s0, 64)
        assert (got.value, got.move.label) == (want.value, want.move.label)
        assert got.stats.nodes < want.stats.nodes


def test_the_tie_order_picks_who_decides_and_whose_strike_lands_first():
    # Both guards end at 0.5 s; both jab then, so the two impacts coincide too.
    for first, side, hit in (("A", 0, "b"), ("B", 1, "a")):
        game = toy_game(first_at_ties=first)
        s0 = game.start(distance=0.6)
        assert game.side(s0) == decider(s0, side) == side and s0.t == pytest.approx(0.5)
        s1 = game.for_decision(s0).choose(s0, "jab").child
        assert game.side(s1) == 1 - side and s1.t == pytest.approx(0.5)
        s2 = game.for_decision(s1).choose(s1, "jab").child
        # The first side's jab resolves first and cuts the other's short: one hit, not two.
        victim, striker = getattr(s2, hit), getattr(s2, "a" if hit == "b" else "b")
        assert game.labels[victim.label] == "head_hit" and striker.hits == 1
        assert victim.hits == 0
    with pytest.raises(StyleError, match="planner.first_at_ties must be one of A, B, got 'C'"):
        load_rules({**CFG, "first_at_ties": "C"})


def test_style_and_rule_errors_name_the_field():
    good = {"horizon_s": 1, "range_m": 1, "wl": 1, "wf": 1, "wc": 1, "beam": [3, 2]}
    assert load_styles({"styles": {"x": good}})["x"].beam == (3, 2)
    with pytest.raises(StyleError, match="planner.styles.x lacks wf"):
        load_styles({"styles": {"x": {k: v for k, v in good.items() if k != "wf"}}})
    with pytest.raises(StyleError, match=r"planner.styles.x.horizon_s must be > 0"):
        load_styles({"styles": {"x": {**good, "horizon_s": 0}}})
    with pytest.raises(StyleError, match="planner.styles.x.beam must be a list of widths"):
        load_styles({"styles": {"x": {**good, "beam": [3, 0]}}})
    with pytest.raises(StyleError, match="unknown style 'brawler'.*infighter"):
        style(CFG, "brawler")
    with pytest.raises(StyleError, match="planner.reach_m.l_hand must be a number"):
        load_rules({**CFG, "reach_m": {"l_hand": "far"}})
    with pytest.raises(StyleError, match="planner.answer_from must be a list of idle, "
                                         "transition, defense, got 'guard'"):
        load_rules({**CFG, "answer_from": "guard"})
    with pytest.raises(StyleError, match="planner.half_life_share must be >= 0"):
        style({**CFG, "half_life_share": -0.5}, "long")
    with pytest.raises(StyleError, match="planner.styles.x.half_life_s must be a number"):
        load_styles({"styles": {"x": {**good, "half_life_s": "long"}}})


def test_states_are_immutable_and_hashable():
    game = toy_game()
    s0 = game.start()
    assert isinstance(s0, State) and hash(s0) == hash(game.start())
    with pytest.raises(AttributeError):
        s0.a.x0 = 1.0  # type: ignore[misc]


def test_later_effects_count_less_by_the_half_life():
    """A gain counts 0.5 ** (dt / half_life_s) of itself, dt after the searched decision: in
    full at the decision, half one half-life later, and in full everywhere when it is 0."""
    games = {hl: toy_game(half_life_s=hl) for hl in (0.0, 0.4, 0.2)}
    s0 = games[0.0].start(distance=1.5)

    def deltas(game, line, start=s0):
        game.for_decision(start)  # every search starts at t0 = 0.5 s
        s, out = start, []
        for label in line:
            child = game.choose(s, label).child
            out.append((s.t, child.score - s.score))
            s = child
        return out

    # A steps at 0.5 s, B guards at 0.5 s, A guards at 0.9 s: no strike on this line
    full, half = (deltas(games[hl], ("step_forward", "guard", "guard")) for hl in (0.0, 0.4))
    for (t, d_full), (_, d_half) in zip(full, half, strict=True):
        assert d_half == pytest.approx(d_full * 0.5 ** ((t - 0.5) / 0.4))
    assert abs(half[2][1]) == pytest.approx(abs(full[2][1]) / 2) and full[2][1] != 0.0
    # A jabs at 0.5 s; B's guard at 0.5 s counts in full, the jab resolving at 0.7 s (in
    # B's move) counts w = 0.5 ** (0.2 / half_life): d = gain + w * effect
    close = games[0.0].start(distance=0.7)  # in reach
    d = {hl: deltas(g, ("jab", "guard"), close)[1][1] for hl, g in games.items()}
    w4, w2 = 0.5 ** (0.2 / 0.4), 0.5 ** (0.2 / 0.2)
    assert d[0.0] != pytest.approx(d[0.4])
    assert (d[0.0] - d[0.4]) / (d[0.0] - d[0.2]) == pytest.approx((1 - w4) / (1 - w2))


def test_each_fighter_weighs_the_future_by_its_own_half_life():
    """A style's half-life (its own, or planner.half_life_share of its horizon) is what the
    searches it decides weigh the future with: A's search as one where every style has A's,
    B's as one where every style has B's."""
    assert style({**CFG, "half_life_share": 0.5}, "long").half_life(RULES) == pytest.approx(1.5)
    assert style({**CFG, "half_life_share": 0.5}, "short").half_life(RULES) == pytest.approx(0.5)
    assert style({**CFG, "half_life_share": 0}, "long").half_life(RULES) == RULES.half_life_s
    own = {**CFG, "half_life_share": 0.5,
           "styles": {**CFG["styles"], "long": {**CFG["styles"]["long"], "half_life_s": 0.3}}}
    assert style(own, "long").half_life(RULES) == pytest.approx(0.3)  # its own wins
    # The share follows the horizon: the same style looking 2 s ahead trusts 1 s of it.
    two = dataclasses.replace(style({**CFG, "half_life_share": 0.5}, "long"), horizon_s=2.0)
    assert two.half_life(RULES) == pytest.approx(1.0)
    short = style(CFG, "short")
    mixed = BoutGame(toy_library(), (dataclasses.replace(short, half_life_s=0.4),
                                     dataclasses.replace(short, half_life_s=0.2)), RULES)
    same = {hl: toy_game(half_life_s=hl) for hl in (0.4, 0.2)}
    s0 = mixed.start(distance=0.7)  # A decides first, a jab in reach

    def delta(game, state, line):
        game.for_decision(state)
        s = state
        for label in line:
            s = game.choose(s, label).child
        return s.score - state.score

    assert delta(mixed, s0, ("jab", "guard")) == pytest.approx(
        delta(same[0.4], s0, ("jab", "guard")))
    s1 = mixed.for_decision(s0).choose(s0, "step_backward").child  # B decides next
    assert mixed.to_move(s1) == MIN
    d = {hl: delta(g, s1, ("jab", "guard")) for hl, g in same.items()}
    assert d[0.4] != pytest.approx(d[0.2])
    assert delta(mixed, s1, ("jab", "guard")) == pytest.approx(d[0.2])


def test_the_ropes_turn_a_retreat_back_in():
    """An outboxer at 1 m wants to back off (test above); at the ropes, backing off costs
    what overlapping would: the same step ending outside the ring loses exactly that."""
    lib = toy_library()
    styles = (style(CFG, "outboxer"), style(CFG, "short"))
    gains = {}
    for ring in (0.0, 0.55):  # A starts 0.5 m from the centre; a step back ends 0.75 m out
        g = BoutGame(lib, styles, dataclasses.replace(RULES, ring_m=ring))
        s0 = g.start(distance=1.0)
        g.for_decision(s0)
        gains[ring] = {m.label: m.gain for m in g.moves(s0) if m.label.startswith("step")}
    assert max(gains[0.0], key=gains[0.0].get) == "step_backward"
    assert max(gains[0.55], key=gains[0.55].get) == "step_forward"
    outside = (0.75 - 0.55) / RULES.min_separation_m * RULES.overlap_penalty
    lost = gains[0.0]["step_backward"] - gains[0.55]["step_backward"]
    assert lost == pytest.approx(styles[0].wl * outside, rel=1e-9)  # a move's gain: F_loc's rate
    assert gains[0.0]["step_forward"] == pytest.approx(gains[0.55]["step_forward"])
