"""The experiments' statistics: intervals, permutation tests and the claims' verdicts."""

from __future__ import annotations

import pytest

from planner.verdicts import (
    aggregate,
    claims,
    fair_band_chance,
    horizon_curve,
    mean_ci,
    permutation_p,
    side_bias_p,
    wilson,
)


def test_wilson_interval_matches_the_textbook_formula():
    share, lo, hi = wilson(9, 10)
    assert share == 0.9 and lo == pytest.approx(0.596, abs=1e-3) and hi == pytest.approx(
        0.982, abs=1e-3)
    assert wilson(0, 40)[1] == 0.0 and wilson(40, 40)[2] == 1.0


def test_mean_interval_widens_with_spread_and_narrows_with_count():
    narrow, wide = mean_ci([4, 5, 6] * 10), mean_ci([0, 5, 10] * 10)
    assert narrow[0] == wide[0] == 5.0
    assert wide[2] - wide[1] > narrow[2] - narrow[1] > 0
    assert mean_ci([3.0])[1:] == [3.0, 3.0]


def test_permutation_test_tells_a_real_difference_from_none():
    assert permutation_p([5, 6, 7, 6, 5, 7] * 3, [1, 2, 3, 2, 1, 3] * 3, "greater", 0) < 0.01
    assert permutation_p([1, 2, 3] * 6, [1, 2, 3] * 6, "greater", 0) > 0.3
    assert permutation_p([5], [1, 2], "greater", 0) == 1.0  # one bout: no test


def _bout(k, hits, defenses=(0, 0), counters=(0, 0), after=(0, 0), distance=1.0):
    return {"seed": k, "first_side": "A" if k % 2 == 0 else "B", "hits": list(hits),
            "defenses": list(defenses), "counters": list(counters),
            "hits_after_step": list(after), "attacks": [9, 9],
            "mean_distance_m": distance, "nodes": 10, "decisions": 5}


def test_claims_read_the_figures_they_name():
    n = 20
    ss = aggregate(("short", "short"), [_bout(k, (6, 5 + k % 2), (1, 1)) for k in range(n)])
    ll = aggregate(("long", "long"), [_bout(k, (2, 2), (3, 4)) for k in range(n)])
    ls = aggregate(("long", "short"), [_bout(k, (6, 2), (3, 1), (2, 0)) for k in range(n)])
    table = {"short_vs_short": ss, "long_vs_long": ll, "long_vs_short": ls}
    got = claims(table, seed=1)
    assert got["1_short_pair_trades_the_most_hits"]["holds"]
    assert got["2_long_beats_short"]["holds"] and ls["first_outhits"][0] == 1.0
    assert got["3_long_pair_defends_more_hits_less"]["holds"]
    # 7 and 2 defenses a bout against the 18 strikes both fighters throw in each
    assert got["3_long_pair_defends_more_hits_less"]["long_defenses_per_attack"] == 0.389
    assert ss["defenses_per_attack"] == 0.111 and ss["attacks_per_bout"][0] == 18
    # short vs short: A's 6 against B's 5 or 6, sides alternating: neither side 40-60%
    sides = got["5_same_style_sides_even"]["matchups"]["short_vs_short"]
    assert sides["a_outhits"][0] == 0.5 and sides["b_outhits"][0] == 0.0
    assert sides["ties"][0] == 0.5 and sides["a_outhits_decided"][0] == 1.0
    assert not got["5_same_style_sides_even"]["holds"]
    weak = aggregate(("long", "short"), [_bout(k, (3, 2), (3, 1), (2, 0)) for k in range(n)])
    assert not claims({**table, "long_vs_short": weak}, 1)["2_long_beats_short"]["holds"]


def test_sides_are_judged_on_the_bouts_a_side_wins():
    # side A wins bouts 0, 1 (of every 4), side B bout 2, bout 3 is a tie: A and B out-hit in
    # 50% and 25% of all bouts, but A wins two thirds of the decided ones: uneven.
    def hits(k):
        return [(5, 3), (3, 5), (3, 5), (4, 4)][k % 4]  # per slot; slot 0 on A in even bouts

    uneven = aggregate(("short", "short"), [_bout(k, hits(k)) for k in range(40)])
    assert uneven["a_outhits"][0] == 0.5 and uneven["b_outhits"][0] == 0.25
    assert uneven["a_outhits_decided"][0] == pytest.approx(0.667, abs=1e-3)
    assert not claims({"short_vs_short": uneven}, 1)["5_same_style_sides_even"]["holds"]
    # a quarter of the bouts tied and the rest split evenly: even, though no side reaches 40%
    cycle = [(5, 3), (5, 3), (4, 4), (5, 3), (5, 3), (3, 5), (4, 4), (5, 3)]  # A B - B A A - B
    tied = aggregate(("short", "short"), [_bout(k, cycle[k % 8]) for k in range(40)])
    assert tied["a_outhits"][0] == 0.375 and tied["ties"][0] == 0.25
    assert tied["a_outhits_decided"][0] == 0.5
    assert claims({"short_vs_short": tied}, 1)["5_same_style_sides_even"]["holds"]


def test_a_fair_games_band_misses_are_told_from_a_bias():
    from math import comb

    # by hand: 4, 5 or 6 of 10 decided bouts; two-sided, 2 of 10 is as unlikely as 8 of 10
    assert fair_band_chance(10) == pytest.approx((comb(10, 4) + comb(10, 5) + comb(10, 6))
                                                 / 2 ** 10, abs=1e-4)
    assert side_bias_p(2, 10) == pytest.approx(2 * sum(comb(10, k) for k in range(3)) / 2 ** 10,
                                               abs=1e-4)

    def matchup(a_wins, decided=40):  # side A wins a_wins of 40 bouts, B the rest, no ties
        return aggregate(("short", "short"), [
            _bout(k, (5, 3) if (k < a_wins) == (k % 2 == 0) else (3, 5)) for k in range(decided)])

    near = matchup(15)  # 37.5%: out of the band, but well within what even sides draw
    assert near["a_outhits_decided"][0] == 0.375 and near["decided"] == 40
    got = claims({"short_vs_short": near}, 1)["5_same_style_sides_even"]
    assert not got["holds"] and not got["bias_shown"]
    assert got["fair_pass_chance"] == fair_band_chance(40)
    far = claims({"short_vs_short": matchup(32), "long_vs_long": matchup(20)}, 1)
    assert far["5_same_style_sides_even"]["bias_shown"]  # 80%: p < 0.05 / 2
    assert far["5_same_style_sides_even"]["fair_pass_chance"] == pytest.approx(
        fair_band_chance(40) ** 2, abs=1e-4)


def test_shares_are_kept_per_performer_and_crossed_bouts_apart():
    def bout(k, performers, hits):
        return {**_bout(k, hits), "performers": list(performers)}

    # the first style wins every bout of performer A's actions and none of B's
    same = aggregate(("x", "y"), [bout(k, "AA" if k % 4 < 2 else "BB", (3, 1) if k % 4 < 2
                                       else (1, 3)) for k in range(8)])
    assert same["first_outhits_by_performer"] == {"A": [1.0, 0.51, 1.0],  # 4 of 4, Wilson
                                                  "B": [0.0, 0.0, 0.49]}
    assert "performer_a_outhits" not in same  # no bout was crossed
    # crossed: side A plays A's actions in bouts 0, 1 and B's in 2, 3; the fighter with A's wins
    crossed = aggregate(("x", "x"), [bout(k, "AB" if k % 4 < 2 else "BA",
                                          (3, 1) if k % 4 in (0, 3) else (1, 3))
                                     for k in range(8)])
    assert crossed["performer_a_outhits"][0] == 1.0 and crossed["a_outhits"][0] == 0.5


def test_horizon_curve_must_rise_and_end_high():
    def point(wins):
        return aggregate(("x", "short"), [_bout(k, (3, 1) if k < wins else (1, 3))
                                          for k in range(40)])
    rising = horizon_curve({0.5: point(10), 1.0: point(20), 3.0: point(38)})
    assert rising["rising"] and rising["holds"] and rising["horizons_s"] == [0.5, 1.0, 3.0]
    falling = horizon_curve({0.5: point(30), 1.0: point(5), 3.0: point(38)})
    assert not falling["rising"] and not falling["holds"]
    low = horizon_curve({0.5: point(10), 3.0: point(30)})
    assert low["rising"] and not low["holds"]
