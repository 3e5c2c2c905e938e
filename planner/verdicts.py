"""The paper's experiments as statistics: per-matchup means with 95% intervals, shares with
Wilson intervals, permutation tests, and the verdict on each claim.

Inputs are the per-bout records ``planner.bouts`` makes (two fighters per bout, listed by
style slot: ``first`` is the matchup's first style, on side A in even bouts and B in odd
ones; ``performers`` says whose actions sides A and B play: one performer's for both, A's
and B's in turn, or crossed, swapped every second pair of bouts).
Everything here is a pure function of those records (and the seed of the permutation tests),
so the same bouts give the same report bytes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

Z = 0.95  # the intervals' confidence
RESAMPLES = 9999  # permutation tests (p resolves to 1e-4)
STEP_IN_S = 0.5  # claim 4: a landed hit this soon after the fighter's step forward


def _r(x: float, digits: int = 3) -> float:
    return round(float(x), digits)


def mean_ci(values: Sequence[float]) -> list[float]:
    """[mean, low, high]: Student's t interval of the mean (a single value: no width)."""
    x = np.asarray(values, dtype=float)
    m = float(x.mean()) if len(x) else 0.0
    if len(x) < 2 or float(x.std()) == 0.0:
        return [_r(m), _r(m), _r(m)]
    half = float(stats.t.ppf(0.5 + Z / 2, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x)))
    return [_r(m), _r(m - half), _r(m + half)]


def wilson(k: int, n: int) -> list[float]:
    """[share, low, high]: ``k`` of ``n`` with its Wilson score interval (scipy)."""
    if n == 0:
        return [0.0, 0.0, 1.0]
    ci = stats.binomtest(int(k), int(n)).proportion_ci(Z, method="wilson")
    return [_r(k / n), _r(ci.low), _r(ci.high)]


def side_bias_p(k: int, n: int) -> float:
    """Two-sided exact binomial p of side A winning ``k`` of ``n`` decided bouts if the sides
    were even (scipy); 1.0 with none decided."""
    return _r(stats.binomtest(int(k), int(n), 0.5).pvalue, 4) if n else 1.0


def fair_band_chance(n: int, low: float = 0.4, high: float = 0.6) -> float:
    """The chance that a side of an even matchup wins a share in [low, high] of ``n`` decided
    bouts: how often claim 5's band passes a fair game at that many bouts."""
    if n == 0:
        return 0.0
    k = np.arange(n + 1)
    inside = (k >= low * n - 1e-9) & (k <= high * n + 1e-9)
    return _r(float(stats.binom.pmf(k[inside], n, 0.5).sum()), 4)


def permutation_p(x: Sequence[float], y: Sequence[float], alternative: str, seed: int) -> float:
    """One-sided p of mean(x) - mean(y) being ``alternative`` ("greater"/"less") than chance
    (scipy's permutation test, seeded); 1.0 (no evidence) with fewer than two bouts a side."""
    if min(len(x), len(y)) < 2:
        return 1.0
    res = stats.permutation_test(
        (np.asarray(x, float), np.asarray(y, float)), lambda a, b: np.mean(a) - np.mean(b),
        alternative=alternative, n_resamples=RESAMPLES, vectorized=False,
        random_state=np.random.default_rng(seed))
    return _r(res.pvalue, 4)


def aggregate(styles: Sequence[str], bouts: list[dict[str, Any]]) -> dict[str, Any]:
    """One matchup's figures over its bouts (slot 0: the first style, slot 1: the second)."""
    h = np.array([b["hits"] for b in bouts], dtype=float)
    d = np.array([b["defenses"] for b in bouts], dtype=float)
    c = np.array([b["counters"] for b in bouts], dtype=float)
    a = np.array([b["attacks"] for b in bouts], dtype=float)
    after = np.array([b["hits_after_step"] for b in bouts], dtype=float)
    n = len(bouts)
    first_a = np.array([b["first_side"] == "A" for b in bouts])
    a_hits = np.where(first_a, h[:, 0], h[:, 1])
    b_hits = np.where(first_a, h[:, 1], h[:, 0])
    # Whose actions each side played: the first style's performer, and whether the bout was
    # crossed (the two sides playing different performers) or the same performer's for both.
    perfs = [tuple(b.get("performers", "AB")) for b in bouts]
    first_perf = np.array([p["AB".index(b["first_side"])] for p, b in zip(perfs, bouts,
                                                                          strict=True)])
    crossed = np.array([p[0] != p[1] for p in perfs])
    perf_a = np.array([p[0] == "A" for p in perfs])
    pa_hits, pb_hits = np.where(perf_a, a_hits, b_hits), np.where(perf_a, b_hits, a_hits)
    first_wins = h[:, 0] > h[:, 1]
    decided = int((a_hits != b_hits).sum())
    out = {
        "styles": list(styles), "bouts": n, "label": f"{styles[0]} vs {styles[1]}",
        "hits_mean": [_r(x) for x in h.mean(axis=0)],
        "hits_ci": [mean_ci(h[:, k])[1:] for k in (0, 1)],
        "defenses_mean": [_r(x) for x in d.mean(axis=0)],
        "defenses_ci": [mean_ci(d[:, k])[1:] for k in (0, 1)],
        "counters_mean": [_r(x) for x in c.mean(axis=0)],
        "counters_ci": [mean_ci(c[:, k])[1:] for k in (0, 1)],
        "hits_per_bout": mean_ci(h.sum(axis=1)),
        "defenses_per_bout": mean_ci(d.sum(axis=1)),
        "attacks_per_bout": mean_ci(a.sum(axis=1)),
        # Defenses per strike thrown, both fighters: a pair that faces fewer strikes defends
        # fewer times a bout (claim 3 counts a bout's) though it may answer as many of them.
        "defenses_per_attack": _r(d.sum() / a.sum()) if a.sum() else 0.0,
        # Shares of bouts (Wilson): the first style out-hits, side A out-hits, side B does.
        "first_outhits": wilson(int(first_wins.sum()), n),
        "a_outhits": wilson(int((a_hits > b_hits).sum()), n),
        "b_outhits": wilson(int((b_hits > a_hits).sum()), n),
        "ties": wilson(int((a_hits == b_hits).sum()), n),
        # Of the bouts a side wins (ties are no side's): the sides' evenness (claim 5).
        "a_outhits_decided": wilson(int((a_hits > b_hits).sum()), decided),
        "b_outhits_decided": wilson(int((b_hits > a_hits).sum()), decided),
        "decided": decided,
        # The evidence against even sides, beside the 40-60% band that claim 5 names.
        "side_bias_p": side_bias_p(int((a_hits > b_hits).sum()), decided),
        # The first style out-hits in the bouts where it played performer A's / B's actions.
        "first_outhits_by_performer": {
            p: wilson(int(first_wins[first_perf == p].sum()), int((first_perf == p).sum()))
            for p in sorted(set(first_perf.tolist()))},
        # Crossed bouts only: the fighter playing performer A's actions out-hits B's, or B's A's.
        **({"performer_a_outhits": wilson(int((pa_hits > pb_hits)[crossed].sum()),
                                          int(crossed.sum())),
            "performer_b_outhits": wilson(int((pb_hits > pa_hits)[crossed].sum()),
                                          int(crossed.sum()))} if crossed.any() else {}),
        "first_hits_after_step": wilson(int(after[:, 0].sum()), int(h[:, 0].sum())),
        "mean_distance_m": mean_ci([b["mean_distance_m"] for b in bouts]),
        "nodes_per_bout": round(float(np.mean([b["nodes"] for b in bouts]))),
        "per_bout": bouts,
    }
    out["first_outhits_share"] = out["first_outhits"][0]
    return out


def _lo(x: list[float]) -> float:
    return x[1]


def claims(t: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """The paper's claims (issue #17, item 5) as verdicts over the matchup table; a claim
    whose matchups are missing is left out. ``holds`` reads the means and shares as measured;
    each verdict says which figures decide it."""
    out: dict[str, Any] = {}
    ss, ls, ll = t.get("short_vs_short"), t.get("long_vs_short"), t.get("long_vs_long")
    oi, ii = t.get("outboxer_vs_infighter"), t.get("infighter_vs_infighter")
    same = {k: m for k, m in t.items() if m["styles"][0] == m["styles"][1]}
    if ss and len(same) > 1:
        others = {k: m["hits_per_bout"][0] for k, m in same.items() if k != "short_vs_short"}
        out["1_short_pair_trades_the_most_hits"] = {
            "short_hits_per_bout": ss["hits_per_bout"], "other_same_style": others,
            "holds": all(ss["hits_per_bout"][0] > v for v in others.values()),
            "verdict": "short vs short hits per bout above every other same-style matchup's"}
    if ls:
        h, d, c = ls["hits_mean"], ls["defenses_mean"], ls["counters_mean"]
        parts = {"outhits_share": ls["first_outhits"][0] >= 0.9, "twice_the_hits": h[0] >= 2 * h[1],
                 "defends_more": d[0] > d[1], "counters_more": c[0] > c[1]}
        out["2_long_beats_short"] = {
            "outhits": ls["first_outhits"], "hits": h, "defenses": d, "counters": c,
            "parts": parts, "holds": all(parts.values()),
            "verdict": "long out-hits short in >= 90% of bouts, lands >= 2x its hits, "
                       "defends and counters more (means)"}
    if ss and ll:
        pd_ = permutation_p(_per(ll, "defenses"), _per(ss, "defenses"), "greater", seed)
        ph = permutation_p(_per(ll, "hits"), _per(ss, "hits"), "less", seed + 1)
        out["3_long_pair_defends_more_hits_less"] = {
            "long_defenses": ll["defenses_per_bout"], "short_defenses": ss["defenses_per_bout"],
            "long_hits": ll["hits_per_bout"], "short_hits": ss["hits_per_bout"],
            "long_defenses_per_attack": ll["defenses_per_attack"],
            "short_defenses_per_attack": ss["defenses_per_attack"],
            "p_more_defenses": pd_, "p_fewer_hits": ph, "holds": pd_ < 0.05 and ph < 0.05,
            "verdict": "long vs long: more defenses and fewer hits per bout than short vs short "
                       "(one-sided permutation tests, p < 0.05)"}
    if oi and ii:
        gap = _r(oi["mean_distance_m"][0] - ii["mean_distance_m"][0], 4)
        after = oi["first_hits_after_step"]
        out["4_outboxer_keeps_distance_and_steps_in"] = {
            "outboxer_distance_m": oi["mean_distance_m"],
            "infighters_distance_m": ii["mean_distance_m"], "gap_m": gap,
            "hits_after_step_forward": after, "outboxer_hits_mean": oi["hits_mean"][0],
            "holds": gap >= 0.1 and after[0] > 0.5,
            "verdict": f"outboxer vs infighter >= 0.1 m further apart than infighter vs "
                       f"infighter; most outboxer hits within {STEP_IN_S:g} s of a step forward"}
    if same:
        # Judged on the bouts a side wins: a tie is neither side's, and with a fifth of the
        # bouts tied (same-style bouts of one performer's actions) no side could reach 40%.
        # The shares of all bouts and the performers' shares are reported beside.
        sides = {k: {w: m[w] for w in ("a_outhits_decided", "b_outhits_decided", "a_outhits",
                                        "b_outhits", "ties", "decided", "side_bias_p",
                                        "first_outhits_by_performer",
                                        "performer_a_outhits", "performer_b_outhits")
                     if w in m}
                 for k, m in same.items()}
        # Read beside the band: at 40 bouts even sides miss 40-60% about one matchup in
        # five, so the band alone cannot tell a biased game from the draws of a fair one.
        # fair_pass_chance: how often perfectly even sides pass every matchup's band at
        # these bouts; bias_shown: some matchup's side share is unlikely for even sides
        # (exact binomial, Bonferroni over the matchups).
        ps = {k: m["side_bias_p"] for k, m in same.items()}
        out["5_same_style_sides_even"] = {
            "matchups": sides,
            "fair_pass_chance": _r(float(np.prod([fair_band_chance(m["decided"])
                                                  for m in same.values()])), 4),
            "bias_shown": any(p < 0.05 / len(ps) for p in ps.values()),
            "holds": all(0.4 <= s[w][0] <= 0.6 for s in sides.values()
                         for w in ("a_outhits_decided", "b_outhits_decided")),
            "verdict": "in every same-style matchup each side out-hits in 40-60% of the bouts "
                       "a side wins (ties apart); bias_shown: a side's share unlikely for even "
                       "sides (exact binomial, Bonferroni)"}
    return out


def _per(m: Mapping[str, Any], key: str) -> list[float]:
    return [float(sum(b[key])) for b in m["per_bout"]]


def horizon_curve(points: Mapping[float, Mapping[str, Any]]) -> dict[str, Any]:
    """Out-hit share (Wilson) against the fixed opponent per horizon, and the verdict: rising
    (each share at least the one before, within its interval) and >= 0.9 at the longest."""
    hs = sorted(points)
    shares = [points[h]["first_outhits"] for h in hs]
    # No significant step down: each interval reaches the one before it.
    rising = len(hs) > 1 and shares[-1][0] > shares[0][0] and all(
        shares[k + 1][2] >= shares[k][1] for k in range(len(hs) - 1))
    return {"horizons_s": hs, "outhits": shares,
            "hits": [points[h]["hits_mean"] for h in hs],
            "rising": rising, "last_share": shares[-1][0] if shares else 0.0,
            "holds": bool(hs) and rising and shares[-1][0] >= 0.9,
            "verdict": "out-hit share rising with the horizon (higher at the longest than at "
                       "the shortest, no step down beyond the intervals), >= 0.9 at the longest"}
