"""Every claim of the paper that the tables can test, checked automatically over the seeds.

Each check returns a :class:`Claim`: the paper's words (``claim_texts``), how they are tested,
the paper's own numbers under the same test, ours, and whether the claim holds here. A claim
whose tables were not run is left out.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from subgoal_rl.experiments.claim_texts import (
    ABLATION_NOT_FOUND,
    C_ZERO,
    D_LARGE,
    D_ZERO,
    DECAY_LEVEL,
    IMPRACTICAL_FACTOR,
    RATIO_BOUND,
    SIMILAR_SEEDS,
    SPEEDUP,
    TEXTS,
)
from subgoal_rl.experiments.reproduce import RowResult, TableResult
from subgoal_rl.experiments.stats import describe
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.paper import TABLES, PaperRow


@dataclass(frozen=True)
class Claim:
    """One claim and its check.

    Attributes:
        id, section, quote, operationalisation: from :data:`claim_texts.CLAIM_TEXTS`.
        paper: the paper's numbers for the claim (or "prose only").
        paper_holds: the same test on the paper's own means; None where it gives no numbers.
        ours: our numbers.
        holds: whether the claim holds on our numbers.
    """

    id: str
    section: str
    quote: str
    operationalisation: str
    paper: str
    paper_holds: bool | None
    ours: str
    holds: bool


Results = Mapping[str, TableResult]

FULL_SEEDS = 20
"""The seeds a row of the full reproduction (docs/reproduction.md); fewer is a smoke run."""

_WRONG_ROWS = ("key2 -> F", "key1 -> key2 -> F", "key2 -> key1 -> F", "key1 -> F; key2 -> F")
_BOTH_ROWS = ("key1 -> key2 -> F", "key2 -> key1 -> F", "key1 -> F; key2 -> F")


def _claim(cid: str, paper: str, paper_holds: bool | None, ours: str, holds: bool) -> Claim:
    """A :class:`Claim` with the texts of ``cid``."""
    t = TEXTS[cid]
    return Claim(t.id, t.section, t.quote, t.operationalisation, paper, paper_holds, ours, holds)


def _row(result: TableResult, subgoals: str) -> RowResult:
    return next(r for r in result.rows if r.row.subgoals == subgoals)


def _paper(table: str, subgoals: str) -> PaperRow:
    return next(r for r in TABLES[table].rows if r.subgoals == subgoals)


def _mean(values: Sequence[int | None] | Sequence[float | None]) -> float | None:
    return describe(values).mean


def _fmt(x: float | None) -> str:
    return "never" if x is None else f"{x:.1f}"


def _sci(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.1e}"


def _lt(a: float | None, b: float | None) -> bool:
    """``a < b``, False when either is missing."""
    return a is not None and b is not None and a < b


def _div(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b == 0.0 else a / b


def _means(row: RowResult) -> tuple[float | None, float | None]:
    """Mean first arrival and mean first optimal episode of a row."""
    return _mean(row.first_arrivals()), _mean(row.first_optimals())


def _paper_means(table: str, subgoals: str) -> tuple[float | None, float | None]:
    p = _paper(table, subgoals)
    return p.paper_first_arrival, p.paper_optimal


def _left_out(row: RowResult) -> str:
    """' (k of n seeds never reached, left out of the mean)', or ''."""
    missing = sum(x is None for x in row.first_optimals())
    return "" if missing == 0 else f" ({missing} of {len(row.seeds)} never optimal, left out)"


def _speedup(results: Results) -> Claim | None:
    if "table1" not in results:
        return None
    none, sub = results["table1"].rows
    ours = [_div(a, b) for a, b in zip(_means(none), _means(sub), strict=True)]
    paper_none, paper_sub = _paper_means("table1", "none"), _paper_means("table1", sub.row.subgoals)
    paper = [_div(a, b) for a, b in zip(paper_none, paper_sub, strict=True)]
    return _claim(
        "C1",
        "speed-up "
        + ", ".join(f"{r:.1f}x" for r in paper if r is not None)
        + " (first arrival, optimal)",
        all(r is not None and r > SPEEDUP for r in paper),
        "speed-up "
        + ", ".join("n/a" if r is None else f"{r:.1f}x" for r in ours)
        + " (first arrival, optimal)"
        + _left_out(none)
        + _left_out(sub),
        all(r is not None and r > SPEEDUP for r in ours),
    )


def _both_below(a: tuple[float | None, float | None], b: tuple[float | None, float | None]) -> bool:
    """Both measures of ``a`` below those of ``b``."""
    return _lt(a[0], b[0]) and _lt(a[1], b[1])


def _pair(x: tuple[float | None, float | None]) -> str:
    return f"{_fmt(x[0])}/{_fmt(x[1])}"


def _correct_faster(results: Results) -> Claim | None:
    names = [n for n in ("table2", "table3", "table4") if n in results]
    if not names:
        return None
    ours, paper, holds, paper_holds = [], [], True, True
    for name in names:
        c, n = _means(_row(results[name], "key1 -> F")), _means(_row(results[name], "none"))
        pc, pn = _paper_means(name, "key1 -> F"), _paper_means(name, "none")
        holds &= _both_below(c, n)
        paper_holds &= _both_below(pc, pn)
        ours.append(f"{name} {_pair(c)} vs {_pair(n)}")
        paper.append(f"{name} {_pair(pc)} vs {_pair(pn)}")
    head = "arrival/optimal, correct vs none: "
    return _claim("C2", head + "; ".join(paper), paper_holds, head + "; ".join(ours), holds)


def _wrong_not_fatal(results: Results) -> Claim | None:
    names = [n for n in ("table2", "table3", "table4", "table5") if n in results]
    if not names:
        return None
    found = total = 0
    worst, where = 0.0, ""
    paper_worst = 0.0
    for name in names:
        base = _mean(_row(results[name], "none").first_optimals())
        paper_base = _paper(name, "none").paper_optimal
        for subgoals in _WRONG_ROWS:
            row = _row(results[name], subgoals)
            runs = zip(row.seeds, row.first_arrivals(), row.first_optimals(), strict=True)
            for seed, a, o in runs:
                total += 1
                if a is None or o is None or base is None:
                    continue
                found += 1
                if o / base > worst:
                    worst, where = o / base, f"{name} {row.row.label}, seed {seed}"
            po = _paper(name, subgoals).paper_optimal
            if po is not None and paper_base:
                paper_worst = max(paper_worst, po / paper_base)
    holds = found == total and worst <= IMPRACTICAL_FACTOR
    return _claim(
        "C3",
        f"every mean is finite; largest row mean / none mean {paper_worst:.2f}",
        paper_worst <= IMPRACTICAL_FACTOR,
        f"{found} of {total} runs reached the goal and found the optimal path "
        f"({', '.join(names)}); largest first optimal / none mean {worst:.2f} ({where})",
        holds,
    )


def _wrong_delays(results: Results) -> Claim | None:
    if "table2" not in results:
        return None
    t = results["table2"]
    correct, paper_correct = _means(_row(t, "key1 -> F")), _paper_means("table2", "key1 -> F")
    ours, paper, holds, paper_holds = [], [], True, True
    for subgoals in _WRONG_ROWS:
        m, p = _means(_row(t, subgoals)), _paper_means("table2", subgoals)
        holds &= _both_below(correct, m)
        paper_holds &= _both_below(paper_correct, p)
        ours.append(f"{_row(t, subgoals).row.label} {_pair(m)}")
        paper.append(f"{_row(t, subgoals).row.label} {_pair(p)}")
    return _claim(
        "C4",
        f"arrival/optimal, correct {_pair(paper_correct)} vs " + "; ".join(paper),
        paper_holds,
        f"arrival/optimal, correct {_pair(correct)} vs " + "; ".join(ours),
        holds,
    )


def _d_separates(results: Results) -> Claim | None:
    if "table2" not in results:
        return None
    t = results["table2"]
    parts, paper, holds, below, total = [], [], True, 0, 0
    for subgoals in _BOTH_ROWS:
        row = _row(t, subgoals)
        ratios = [r for r in row.ratios("correct", "wrong") if r is not None]
        stat = t.ratio_stat(row)
        holds &= stat.mean is not None and stat.mean > RATIO_BOUND
        below += sum(r <= RATIO_BOUND for r in ratios)
        total += len(row.seeds)
        smallest = min(ratios) if ratios else None
        parts.append(
            f"{row.row.label}: mean {_sci(stat.mean)}, median {_sci(stat.median)}, "
            f"smallest {_sci(smallest)}, {sum(r <= RATIO_BOUND for r in ratios)} of "
            f"{len(row.seeds)} seeds <= {RATIO_BOUND:.0e}, {stat.reached} with a ratio"
        )
        paper.append(f"{row.row.label} {_sci(row.row.paper_ratio)}")
    paper_holds = all((_paper("table2", s).paper_ratio or 0.0) > RATIO_BOUND for s in _BOTH_ROWS)
    return _claim(
        "C5",
        "; ".join(paper),
        paper_holds,
        "; ".join(parts) + f"; in all, {below} of {total} seeds <= {RATIO_BOUND:.0e}",
        holds,
    )


def _compare(wrong: float | None, correct: float | None) -> str:
    """``wrong < correct`` with both numbers, or why the claim fails (``>=``, or missing)."""
    if wrong is None or correct is None:
        return f"{_sci(wrong)} vs {_sci(correct)} (a d is missing)"
    sign = "<" if wrong < correct else ">="
    flag = "" if wrong < correct else " (not smaller)"
    return f"{wrong:.1e} {sign} {correct:.1e}{flag}"


def _d_marks_harmful(results: Results) -> Claim | None:
    names = [n for n in ("table2", "table4") if n in results]
    if not names:
        return None
    parts, paper, holds, paper_holds = [], [], True, True
    for name in names:
        t = results[name]
        for subgoals in _BOTH_ROWS:
            row = _row(t, subgoals)
            correct, wrong = row.stat("d:correct").mean, row.stat("d:wrong").mean
            seeds = sum(
                _lt(w, c) for w, c in zip(row.d_of("wrong"), row.d_of("correct"), strict=True)
            )
            holds &= _lt(wrong, correct)
            parts.append(
                f"{name} {row.row.label}: {_compare(wrong, correct)}, "
                f"smaller in {seeds} of {len(row.seeds)} seeds"
            )
            pd = dict(row.row.paper_d)
            paper_holds &= _lt(pd.get("wrong"), pd.get("correct"))
            paper.append(f"{name} {row.row.label}: {_compare(pd.get('wrong'), pd.get('correct'))}")
    head = "mean d_wrong vs d_correct: "
    return _claim("C6", head + "; ".join(paper), paper_holds, head + "; ".join(parts), holds)


def _wrong_not_harmful(results: Results) -> Claim | None:
    if "table3" not in results:
        return None
    t = results["table3"]
    none, wrong = _means(_row(t, "none")), _means(_row(t, "key2 -> F"))
    holds = _both_below(wrong, none)
    paper_holds = _both_below(_paper_means("table3", "key2 -> F"), _paper_means("table3", "none"))
    ours = f"arrival/optimal {_pair(wrong)} with the wrong key vs {_pair(none)} without"
    paper = (
        f"arrival/optimal {_pair(_paper_means('table3', 'key2 -> F'))} vs "
        f"{_pair(_paper_means('table3', 'none'))}"
    )
    d3 = _row(t, "key2 -> F").stat("d:wrong")
    p3, p2 = (dict(_paper(n, "key2 -> F").paper_d)["wrong"] for n in ("table3", "table2"))
    paper += f"; d_wrong {_sci(p3)} (vs {_sci(p2)} on gw2)"
    paper_holds &= p3 > 10.0 * p2
    if "table2" in results:
        d2 = _row(results["table2"], "key2 -> F").stat("d:wrong")
        holds &= d2.mean is not None and d3.mean is not None and d3.mean > 10.0 * d2.mean
        ours += (
            f"; mean d_wrong {_sci(d3.mean)} on gw2x vs {_sci(d2.mean)} on gw2 "
            f"(medians {_sci(d3.median)}, {_sci(d2.median)})"
        )
    else:
        holds = False
        ours += "; gw2 not run, so d_wrong is not compared"
    return _claim("C7", paper, paper_holds, ours, holds)


def _c_vanishes(results: Results) -> Claim | None:
    rows = [
        r
        for name, t in results.items()
        if name.startswith("table") and name != "table1"
        for r in t.rows
        if r.row.roles
    ]
    if not rows:
        return None
    finals = [c for r in rows for s in r.summaries for c in s.at("c", s.episodes)]
    stat = describe(finals)
    below = sum(c < C_ZERO for c in finals)
    return _claim(
        "C8",
        "stated, no numbers",
        None,
        f"c_i after the last episode: median {_sci(stat.median)}; "
        f"{below} of {len(finals)} below {C_ZERO:.0e}",
        below == len(finals),
    )


def _ablation_off(results: Results) -> Claim | None:
    if "ablation-off" not in results:
        return None
    t = results["ablation-off"]
    parts, holds = [], True
    need, of = ABLATION_NOT_FOUND
    for subgoals in _WRONG_ROWS:
        row = _row(t, subgoals)
        missed = sum(x is None for x in row.first_optimals())
        holds &= missed * of >= need * len(row.seeds)
        parts.append(f"{row.row.label} {missed} of {len(row.seeds)}")
    return _claim(
        "C9",
        "not found in 4 of 5 runs (one success in five, prose only)",
        None,
        "not found: " + "; ".join(parts),
        holds,
    )


_CONTROLLED = {"c-only": "c", "d-only": "d"}
"""The coefficient each single-coefficient ablation still controls."""


def _coefficient_end(row: RowResult, kind: str, role: str) -> list[float]:
    """Per seed, coefficient ``kind`` ("c" or "d") of ``role`` after the last episode run."""
    i = SubgoalGraph.parse(row.row.subgoals).index(dict(row.row.roles)[role])
    return [s.at(kind, s.episodes)[i] for s in row.summaries]


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def _smaller_key(row: RowResult, kind: str) -> str | None:
    """The role whose mean coefficient ``kind`` after the last episode is smaller (None: a tie)."""
    wrong = float(np.mean(_coefficient_end(row, kind, "wrong")))
    correct = float(np.mean(_coefficient_end(row, kind, "correct")))
    if wrong == correct:
        return None
    return "wrong" if wrong < correct else "correct"


def _same_separation(on: RowResult, row: RowResult, kind: str) -> tuple[int, str | None]:
    """Seeds of ``row`` whose coefficient ``kind`` is smaller for the key that has the smaller
    mean in ``on`` (both controlled), and that key (None: no separation with both)."""
    key = _smaller_key(on, kind)
    if key is None:
        return 0, None
    other = "correct" if key == "wrong" else "wrong"
    pairs = zip(_coefficient_end(row, kind, key), _coefficient_end(row, kind, other), strict=True)
    return sum(a < b for a, b in pairs), key


def _ablation_single(results: Results) -> Claim | None:
    modes = [m for m in ("c-only", "d-only") if f"ablation-{m}" in results]
    if not modes or "ablation-on" not in results:
        return None
    on = results["ablation-on"]

    def wrong_mean(name: str) -> float | None:
        values = [x for s in _WRONG_ROWS for x in _row(results[name], s).first_optimals()]
        return _mean(values)

    both = wrong_mean("ablation-on")
    need, of = SIMILAR_SEEDS
    parts, holds = [], True
    for mode in modes:
        name, kind = f"ablation-{mode}", _CONTROLLED[mode]
        same = total = found_on = 0
        for row in results[name].rows:
            with_both = _row(on, row.row.subgoals).first_optimals()
            for x, y in zip(with_both, row.first_optimals(), strict=True):
                if x is not None:
                    found_on += 1
                    same += y is not None
            total += len(row.seeds)
        separation, separated = [], True
        for subgoals in _BOTH_ROWS:
            row = _row(results[name], subgoals)
            seeds, key = _same_separation(_row(on, subgoals), row, kind)
            separated &= key is not None and seeds * of >= need * len(row.seeds)
            separation.append(
                f"{row.row.label} {seeds} of {len(row.seeds)}"
                + (" (no separation with both)" if key is None else f" (smaller {kind}_{key})")
            )
        m = wrong_mean(name)
        delayed = m is not None and both is not None and m >= both
        similar = same == found_on and separated
        holds &= similar and delayed
        parts.append(
            f"{mode} (similar: {_yes(similar)}, delayed: {_yes(delayed)}): optimal path found "
            f"in {same} of the {found_on} runs that find it with both "
            f"controlled ({total} runs); {kind} smaller for the same key as with both: "
            + ", ".join(separation)
            + f"; wrong-key rows' mean {_fmt(m)}"
        )
    return _claim(
        "C10",
        "prose only",
        None,
        f"mean episodes to optimal over the wrong-key rows, both controlled {_fmt(both)}; "
        + "; ".join(parts)
        + " (a mean leaves out the runs that never found it)",
        holds,
    )


_NOT_HARMFUL: tuple[tuple[str, str], ...] = (
    ("table1", "key 1"),
    ("table1", "key 2"),
    ("table2", "correct"),
    ("table3", "correct"),
    ("table3", "wrong"),
    ("table4", "correct"),
)
_HARMFUL: tuple[tuple[str, str], ...] = (("table2", "wrong"), ("table4", "wrong"))


def _d_large_or_zero(results: Results) -> Claim | None:
    cases = [(n, r, True) for n, r in _NOT_HARMFUL if n in results]
    cases += [(n, r, False) for n, r in _HARMFUL if n in results]
    if not cases:
        return None
    ok = total = paper_ok = paper_total = 0
    failures, paper_failures = [], []
    for name, role, large in cases:
        for row in results[name].rows:
            if role not in dict(row.row.roles):
                continue
            stat = row.stat(f"d_end:{role}")
            passes = stat.mean is not None and (
                stat.mean >= D_LARGE if large else stat.mean <= D_ZERO
            )
            total += 1
            ok += passes
            if not passes:
                failures.append(f"{name} '{row.row.label}' {role} {_sci(stat.mean)}")
            paper_d = dict(row.row.paper_d).get(role)
            if paper_d is not None:
                paper_total += 1
                p_passes = paper_d >= D_LARGE if large else paper_d <= D_ZERO
                paper_ok += p_passes
                if not p_passes:
                    paper_failures.append(f"{name} '{row.row.label}' {role} {_sci(paper_d)}")
    return _claim(
        "C11",
        f"{paper_ok} of {paper_total} (table, row, key) means pass; failing: "
        + ("; ".join(paper_failures) or "none"),
        paper_ok == paper_total if paper_total else None,
        f"{ok} of {total} pass; failing (mean d after the last episode): "
        + ("; ".join(failures) or "none"),
        ok == total,
    )


def _decay_episode(row: RowResult, role: str) -> list[float]:
    """Per seed, the first episode after which c_i d_i <= DECAY_LEVEL (inf if never)."""
    i = SubgoalGraph.parse(row.row.subgoals).index(dict(row.row.roles)[role])
    out = []
    for s in row.summaries:
        product = s.history("c")[:, i] * s.history("d")[:, i]
        hits = np.flatnonzero(product <= DECAY_LEVEL)
        out.append(float(hits[0] + 1) if hits.size else float("inf"))
    return out


def _decays_faster(results: Results) -> Claim | None:
    if "table2" not in results:
        return None
    parts, holds = [], True
    for subgoals in _BOTH_ROWS:
        row = _row(results["table2"], subgoals)
        correct = float(np.median(_decay_episode(row, "correct")))
        wrong = float(np.median(_decay_episode(row, "wrong")))
        holds &= correct < wrong
        parts.append(f"{row.row.label}: correct {correct:g}, wrong {wrong:g}")
    return _claim(
        "C12",
        "prose only",
        None,
        f"median episode at which c_i d_i <= {DECAY_LEVEL:g}: " + "; ".join(parts),
        holds,
    )


def _gap(row: RowResult) -> float | None:
    """Mean (first optimal - first arrival) over the seeds that found both."""
    return _mean(
        [
            None if a is None or o is None else o - a
            for a, o in zip(row.first_arrivals(), row.first_optimals(), strict=True)
        ]
    )


def _paper_gap(table: str, subgoals: str) -> float | None:
    a, o = _paper_means(table, subgoals)
    return None if a is None or o is None else o - a


def _gap_larger(results: Results) -> Claim | None:
    if "table2" not in results:
        return None
    t = results["table2"]
    base = [_gap(_row(t, s)) for s in ("none", "key1 -> F")]
    paper_base = [_paper_gap("table2", s) for s in ("none", "key1 -> F")]
    ours, paper, holds, paper_holds = [], [], True, True
    for subgoals in _WRONG_ROWS:
        g, pg = _gap(_row(t, subgoals)), _paper_gap("table2", subgoals)
        holds &= all(_lt(b, g) for b in base)
        paper_holds &= all(_lt(b, pg) for b in paper_base)
        ours.append(f"{_row(t, subgoals).row.label} {_fmt(g)}")
        paper.append(f"{_row(t, subgoals).row.label} {_fmt(pg)}")
    return _claim(
        "C13",
        f"none {_fmt(paper_base[0])}, correct {_fmt(paper_base[1])}; " + "; ".join(paper),
        paper_holds,
        f"none {_fmt(base[0])}, correct {_fmt(base[1])}; " + "; ".join(ours),
        holds,
    )


def _harder_world(results: Results) -> Claim | None:
    if "table2" not in results or "table3" not in results:
        return None

    def check(get: Callable[[str, str], tuple[float | None, float | None]]) -> tuple[str, bool]:
        n2, n3 = get("table2", "none"), get("table3", "none")
        s2 = _div(n2[1], get("table2", "key1 -> F")[1])
        s3 = _div(n3[1], get("table3", "key1 -> F")[1])
        ok = _both_below(n2, n3) and _lt(s2, s3)
        text = (
            f"none {_pair(n3)} on gw2x vs {_pair(n2)} on gw2; speed-up {_fmt(s3)}x vs {_fmt(s2)}x"
        )
        return text, ok

    ours, holds = check(lambda n, s: _means(_row(results[n], s)))
    paper, paper_holds = check(_paper_means)
    return _claim("C14", paper, paper_holds, ours, holds)


def _worse_effect(results: Results) -> Claim | None:
    if "table2" not in results or "table4" not in results:
        return None

    def check(get: Callable[[str, str], tuple[float | None, float | None]]) -> tuple[str, bool]:
        slow = {
            n: [_div(w, b) for w, b in zip(get(n, "key2 -> F"), get(n, "none"), strict=True)]
            for n in ("table2", "table4")
        }
        ok = all(_lt(a, b) for a, b in zip(slow["table2"], slow["table4"], strict=True))
        text = "wrong / none (arrival, optimal): " + "; ".join(
            f"{'gw3' if n == 'table4' else 'gw2'} "
            + ", ".join("n/a" if x is None else f"{x:.2f}" for x in v)
            for n, v in slow.items()
        )
        return text, ok

    ours, holds = check(lambda n, s: _means(_row(results[n], s)))
    paper, paper_holds = check(_paper_means)
    return _claim("C15", paper, paper_holds, ours, holds)


def _subgoals_faster(results: Results) -> Claim | None:
    if "table5" not in results:
        return None
    t = results["table5"]

    def check(get: Callable[[str], float | None]) -> tuple[str, bool]:
        none = get("none")
        slower = [r.row.label for r in t.rows if r.row.roles and not _lt(get(r.row.subgoals), none)]
        text = f"none {_fmt(none)}; not faster: " + (
            ", ".join(f"{label}" for label in slower) or "none"
        )
        return text, not slower

    ours, holds = check(lambda s: _means(_row(t, s))[0])
    paper, paper_holds = check(lambda s: _paper_means("table5", s)[0])
    return _claim("C16", paper, paper_holds, ours, holds)


def _parallel_worst(results: Results) -> Claim | None:
    if "table5" not in results:
        return None
    t = results["table5"]
    parallel = "key1 -> F; key2 -> F"

    def check(get: Callable[[str], float | None]) -> tuple[str, bool]:
        values = {r.row.subgoals: get(r.row.subgoals) for r in t.rows}
        known = {s: v for s, v in values.items() if v is not None}
        if not known:
            return "no means", False
        worst = max(known, key=known.__getitem__)
        label = _row(t, worst).row.label
        text = f"parallel {_fmt(values[parallel])}; largest {label} {_fmt(known[worst])}"
        return text, worst == parallel

    ours, holds = check(lambda s: _means(_row(t, s))[1])
    paper, paper_holds = check(lambda s: _paper_means("table5", s)[1])
    return _claim("C17", paper, paper_holds, ours, holds)


CHECKS: tuple[Callable[[Results], Claim | None], ...] = (
    _speedup,
    _correct_faster,
    _wrong_not_fatal,
    _wrong_delays,
    _d_separates,
    _d_marks_harmful,
    _wrong_not_harmful,
    _c_vanishes,
    _ablation_off,
    _ablation_single,
    _d_large_or_zero,
    _decays_faster,
    _gap_larger,
    _harder_world,
    _worse_effect,
    _subgoals_faster,
    _parallel_worst,
)


def check_claims(results: Results) -> list[Claim]:
    """Check every claim whose tables are in ``results`` (keyed by table name).

    Args:
        results: the tables as run, by name (``table1`` .. ``table5``, ``ablation-<mode>``).

    Returns:
        One :class:`Claim` per claim whose tables were run, in id order.
    """
    return [c for c in (check(results) for check in CHECKS) if c is not None]


def _verdict(holds: bool | None) -> str:
    """The paper-side verdict as a bracketed note ('' where the paper gives no numbers)."""
    if holds is None:
        return ""
    return f" [{'holds' if holds else 'does not hold'} on the paper's numbers]"


def claim_tables(results: Results) -> dict[str, tuple[str, ...]]:
    """The tables each claim reads: those without which it changes or is left out.

    Args:
        results: the tables, by name.

    Returns:
        Per claim id of :func:`check_claims`, the names of its tables, in ``results`` order.
    """
    full = {c.id: c for c in check_claims(results)}
    used: dict[str, list[str]] = {cid: [] for cid in full}
    for name in results:
        rest = {k: v for k, v in results.items() if k != name}
        without = {c.id: c for c in check_claims(rest)}
        for cid, claim in full.items():
            if without.get(cid) != claim:
                used[cid].append(name)
    return {cid: tuple(names) for cid, names in used.items()}


def _seed_notes(counts: Mapping[str, int]) -> list[str]:
    """The claims report's notes on the seeds: a smoke run, and counts that differ."""
    fewest = min(counts.values(), default=FULL_SEEDS)
    differ = len(set(counts.values())) > 1
    lines = []
    if fewest < FULL_SEEDS:
        lines.append(
            f"({'as few as ' if differ else ''}{fewest} seeds a row: a smoke run, whose verdicts "
            f"can change with more seeds; the full run is `subgoal-rl reproduce all --seeds "
            f"{FULL_SEEDS}`, discussed in docs/reproduction.md)"
        )
    if differ:
        lines.append(
            "(the tables ran different numbers of seeds: "
            + ", ".join(f"{name} {n}" for name, n in counts.items())
            + "; each claim says its tables' seeds)"
        )
    return lines


def render_claims(
    claims: list[Claim],
    seeds: int | Mapping[str, int] | None = None,
    tables: Mapping[str, Sequence[str]] | None = None,
) -> str:
    """The claims report as text.

    Args:
        claims: the checked claims.
        seeds: the seeds per row, or per table name; below :data:`FULL_SEEDS` the report says
            that this is a smoke run and how to run the full one, and when the tables' counts
            differ it says so.
        tables: per claim id, the tables it reads (:func:`claim_tables`); with seeds per
            table whose counts differ, each claim gets a line with its tables' seeds.

    Returns:
        The text: per claim, the verdict, the quote with its section, the test, and the
        paper's and our numbers (with the same test's verdict on the paper's numbers).
    """
    counts = {"": seeds} if isinstance(seeds, int) else dict(seeds or {})
    lines = ["Claims of the paper (Sections 2-3)", *_seed_notes(counts)]
    differ = len(set(counts.values())) > 1
    for c in claims:
        lines.append(f"[{'holds' if c.holds else 'DOES NOT HOLD'}] {c.id} (Section {c.section})")
        lines.append(f'    paper says: "{c.quote}"')
        lines.append(f"    tested as:  {c.operationalisation}")
        lines.append(f"    paper:      {c.paper}{_verdict(c.paper_holds)}")
        lines.append(f"    ours:       {c.ours}")
        if differ and tables is not None:
            seeds_of = ", ".join(f"{t} {counts[t]}" for t in tables.get(c.id, ()))
            lines.append(f"    seeds:      {seeds_of}")
    return "\n".join(lines)
