"""Every claim of the paper that the tables can test, checked automatically over the seeds.

Each check returns a :class:`Claim`: the paper's words (``claim_texts``), how they are tested,
the paper's own numbers under the same test, ours, and whether the claim holds here. A claim
whose tables were not run is left out.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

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
from subgoal_rl.paper import PaperRow, PaperTable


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


Pair = tuple[float | None, float | None]
"""Mean first arrival and mean first optimal episode of a row."""


class Side(Protocol):
    """One side of a claim: our runs, or the paper's published means.

    A two-sided claim is one function of a side, applied to both; where the paper prints only
    means, the paper's side (:class:`_Paper`) answers with those and shows less.
    """

    def has(self, table: str) -> bool:
        """Whether the side has ``table`` (the paper's side has the tables that were run)."""

    def rows(self, table: str) -> tuple[PaperRow, ...]:
        """The rows of ``table``."""

    def means(self, table: str, subgoals: str) -> Pair:
        """Mean first arrival and mean first optimal episode of a row."""

    def gap(self, table: str, subgoals: str) -> float | None:
        """Mean (first optimal - first arrival) of a row."""

    def d_mean(self, table: str, subgoals: str, role: str) -> float | None:
        """Mean d_i after the horizon of the subgoal playing ``role`` in a row."""

    def d_end(self, table: str, subgoals: str, role: str) -> float | None:
        """Mean d_i after the last episode of the subgoal playing ``role`` in a row."""

    def ratio(self, table: str, subgoals: str) -> float | None:
        """Mean d_{role 0} / d_{role 1} after the horizon of a row (the paper's last column)."""

    def left_out(self, table: str, subgoals: str) -> str:
        """' (k of n never optimal, left out)' for a row whose mean leaves seeds out, or ''."""


@dataclass(frozen=True)
class _Ours:
    """Our side: the tables as run."""

    results: Results

    def has(self, table: str) -> bool:
        return table in self.results

    def rows(self, table: str) -> tuple[PaperRow, ...]:
        return tuple(r.row for r in self.results[table].rows)

    def row(self, table: str, subgoals: str) -> RowResult:
        return _row(self.results[table], subgoals)

    def means(self, table: str, subgoals: str) -> Pair:
        row = self.row(table, subgoals)
        return _mean(row.first_arrivals()), _mean(row.first_optimals())

    def gap(self, table: str, subgoals: str) -> float | None:
        row = self.row(table, subgoals)
        runs = zip(row.first_arrivals(), row.first_optimals(), strict=True)
        return _mean([None if a is None or o is None else o - a for a, o in runs])

    def d_mean(self, table: str, subgoals: str, role: str) -> float | None:
        return self.row(table, subgoals).stat(f"d:{role}").mean

    def d_end(self, table: str, subgoals: str, role: str) -> float | None:
        return self.row(table, subgoals).stat(f"d_end:{role}").mean

    def ratio(self, table: str, subgoals: str) -> float | None:
        return self.results[table].ratio_stat(self.row(table, subgoals)).mean

    def left_out(self, table: str, subgoals: str) -> str:
        row = self.row(table, subgoals)
        missing = sum(x is None for x in row.first_optimals())
        return "" if missing == 0 else f" ({missing} of {len(row.seeds)} never optimal, left out)"


@dataclass(frozen=True)
class _Paper:
    """The paper's side: its means, of the tables that were run (``PaperTable`` rows)."""

    tables: Mapping[str, PaperTable]

    def has(self, table: str) -> bool:
        return table in self.tables

    def rows(self, table: str) -> tuple[PaperRow, ...]:
        return self.tables[table].rows

    def row(self, table: str, subgoals: str) -> PaperRow:
        return next(r for r in self.tables[table].rows if r.subgoals == subgoals)

    def means(self, table: str, subgoals: str) -> Pair:
        row = self.row(table, subgoals)
        return row.paper_first_arrival, row.paper_optimal

    def gap(self, table: str, subgoals: str) -> float | None:
        a, o = self.means(table, subgoals)
        return None if a is None or o is None else o - a

    def d_mean(self, table: str, subgoals: str, role: str) -> float | None:
        return dict(self.row(table, subgoals).paper_d).get(role)

    def d_end(self, table: str, subgoals: str, role: str) -> float | None:
        return self.d_mean(table, subgoals, role)

    def ratio(self, table: str, subgoals: str) -> float | None:
        return self.row(table, subgoals).paper_ratio

    def left_out(self, table: str, subgoals: str) -> str:
        return ""


Measure = Callable[[Side], tuple[str, bool | None]]
"""A two-sided claim's test: the numbers it shows and whether it holds, on one side."""


@dataclass(frozen=True)
class TwoSided:
    """A claim tested the same way on the paper's means and on our runs.

    Attributes:
        cid: the claim's id in :data:`claim_texts.TEXTS`.
        needs: the tables of which at least one (``any``) or all must have been run.
        measure: the test, applied to each side.
        any_of: whether one of ``needs`` suffices.
    """

    cid: str
    needs: tuple[str, ...]
    measure: Measure
    any_of: bool = False

    def check(self, results: Results) -> Claim | None:
        """The claim on ``results`` (None when its tables were not run)."""
        found = [t in results for t in self.needs]
        if not (any(found) if self.any_of else all(found)):
            return None
        paper, paper_holds = self.measure(_Paper({n: r.table for n, r in results.items()}))
        ours, holds = self.measure(_Ours(results))
        return _claim(self.cid, paper, paper_holds, ours, bool(holds))


def _claim(cid: str, paper: str, paper_holds: bool | None, ours: str, holds: bool) -> Claim:
    """A :class:`Claim` with the texts of ``cid``."""
    t = TEXTS[cid]
    return Claim(t.id, t.section, t.quote, t.operationalisation, paper, paper_holds, ours, holds)


def _row(result: TableResult, subgoals: str) -> RowResult:
    return next(r for r in result.rows if r.row.subgoals == subgoals)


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


def _both_below(a: Pair, b: Pair) -> bool:
    """Both measures of ``a`` below those of ``b``."""
    return _lt(a[0], b[0]) and _lt(a[1], b[1])


def _pair(x: Pair) -> str:
    return f"{_fmt(x[0])}/{_fmt(x[1])}"


def _label(side: Side, table: str, subgoals: str) -> str:
    return next(r.label for r in side.rows(table) if r.subgoals == subgoals)


def _speedup(side: Side) -> tuple[str, bool]:
    sub = side.rows("table1")[1].subgoals
    none, with_sub = side.means("table1", "none"), side.means("table1", sub)
    ratios = [_div(a, b) for a, b in zip(none, with_sub, strict=True)]
    text = (
        "speed-up "
        + ", ".join("n/a" if r is None else f"{r:.1f}x" for r in ratios)
        + " (first arrival, optimal)"
        + side.left_out("table1", "none")
        + side.left_out("table1", sub)
    )
    return text, all(r is not None and r > SPEEDUP for r in ratios)


def _correct_faster(side: Side) -> tuple[str, bool]:
    parts, holds = [], True
    for name in (n for n in ("table2", "table3", "table4") if side.has(n)):
        c, n = side.means(name, "key1 -> F"), side.means(name, "none")
        holds &= _both_below(c, n)
        parts.append(f"{name} {_pair(c)} vs {_pair(n)}")
    return "arrival/optimal, correct vs none: " + "; ".join(parts), holds


def _wrong_delays(side: Side) -> tuple[str, bool]:
    correct = side.means("table2", "key1 -> F")
    parts, holds = [], True
    for subgoals in _WRONG_ROWS:
        m = side.means("table2", subgoals)
        holds &= _both_below(correct, m)
        parts.append(f"{_label(side, 'table2', subgoals)} {_pair(m)}")
    return f"arrival/optimal, correct {_pair(correct)} vs " + "; ".join(parts), holds


def _ratio_detail(side: Side, subgoals: str) -> str:
    """Our per-seed account of a Table 2 row's ratio: median, smallest, seeds below the bound."""
    if not isinstance(side, _Ours):
        return f" {_sci(side.ratio('table2', subgoals))}"
    t = side.results["table2"]
    row = _row(t, subgoals)
    ratios = [r for r in row.ratios("correct", "wrong") if r is not None]
    stat = t.ratio_stat(row)
    return (
        f": mean {_sci(stat.mean)}, median {_sci(stat.median)}, "
        f"smallest {_sci(min(ratios) if ratios else None)}, "
        f"{sum(r <= RATIO_BOUND for r in ratios)} of {len(row.seeds)} seeds "
        f"<= {RATIO_BOUND:.0e}, {stat.reached} with a ratio"
    )


def _d_separates(side: Side) -> tuple[str, bool]:
    parts, holds = [], True
    for subgoals in _BOTH_ROWS:
        ratio = side.ratio("table2", subgoals)
        holds &= ratio is not None and ratio > RATIO_BOUND
        parts.append(_label(side, "table2", subgoals) + _ratio_detail(side, subgoals))
    text = "; ".join(parts)
    if isinstance(side, _Ours):
        rows = [side.row("table2", s) for s in _BOTH_ROWS]
        ratios = [r for row in rows for r in row.ratios("correct", "wrong") if r is not None]
        below = sum(r <= RATIO_BOUND for r in ratios)
        total = sum(len(row.seeds) for row in rows)
        text += f"; in all, {below} of {total} seeds <= {RATIO_BOUND:.0e}"
    return text, holds


def _compare(wrong: float | None, correct: float | None) -> str:
    """``wrong < correct`` with both numbers, or why the claim fails (``>=``, or missing)."""
    if wrong is None or correct is None:
        return f"{_sci(wrong)} vs {_sci(correct)} (a d is missing)"
    sign = "<" if wrong < correct else ">="
    flag = "" if wrong < correct else " (not smaller)"
    return f"{wrong:.1e} {sign} {correct:.1e}{flag}"


def _seeds_smaller(side: Side, table: str, subgoals: str) -> str:
    """', smaller in k of n seeds' (d_wrong < d_correct per seed) on our side, else ''."""
    if not isinstance(side, _Ours):
        return ""
    row = side.row(table, subgoals)
    pairs = zip(row.d_of("wrong"), row.d_of("correct"), strict=True)
    return f", smaller in {sum(_lt(w, c) for w, c in pairs)} of {len(row.seeds)} seeds"


def _d_marks_harmful(side: Side) -> tuple[str, bool]:
    parts, holds = [], True
    for name in (n for n in ("table2", "table4") if side.has(n)):
        for subgoals in _BOTH_ROWS:
            wrong = side.d_mean(name, subgoals, "wrong")
            correct = side.d_mean(name, subgoals, "correct")
            holds &= _lt(wrong, correct)
            parts.append(
                f"{name} {_label(side, name, subgoals)}: {_compare(wrong, correct)}"
                + _seeds_smaller(side, name, subgoals)
            )
    return "mean d_wrong vs d_correct: " + "; ".join(parts), holds


def _medians(side: Side) -> str:
    """' (medians x, y)' of d_wrong on gw2x and gw2 on our side, else ''."""
    if not isinstance(side, _Ours):
        return ""
    d3, d2 = (side.row(n, "key2 -> F").stat("d:wrong") for n in ("table3", "table2"))
    return f" (medians {_sci(d3.median)}, {_sci(d2.median)})"


def _wrong_not_harmful(side: Side) -> tuple[str, bool]:
    none, wrong = side.means("table3", "none"), side.means("table3", "key2 -> F")
    holds = _both_below(wrong, none)
    if isinstance(side, _Ours):
        text = f"arrival/optimal {_pair(wrong)} with the wrong key vs {_pair(none)} without"
    else:
        text = f"arrival/optimal {_pair(wrong)} vs {_pair(none)}"
    if not side.has("table2"):
        return text + "; gw2 not run, so d_wrong is not compared", False
    d3, d2 = (side.d_mean(n, "key2 -> F", "wrong") for n in ("table3", "table2"))
    holds &= d3 is not None and d2 is not None and d3 > 10.0 * d2
    if isinstance(side, _Ours):
        text += f"; mean d_wrong {_sci(d3)} on gw2x vs {_sci(d2)} on gw2" + _medians(side)
    else:
        text += f"; d_wrong {_sci(d3)} (vs {_sci(d2)} on gw2)"
    return text, holds


def _wrong_not_fatal(side: Side) -> tuple[str, bool]:
    names = [n for n in ("table2", "table3", "table4", "table5") if side.has(n)]
    if not isinstance(side, _Ours):
        worst = 0.0
        for name in names:
            base = side.means(name, "none")[1]
            for subgoals in _WRONG_ROWS:
                optimal = side.means(name, subgoals)[1]
                if optimal is not None and base:
                    worst = max(worst, optimal / base)
        text = f"every mean is finite; largest row mean / none mean {worst:.2f}"
        return text, worst <= IMPRACTICAL_FACTOR
    found = total = 0
    worst, where = 0.0, ""
    for name in names:
        base = side.means(name, "none")[1]
        for subgoals in _WRONG_ROWS:
            row = side.row(name, subgoals)
            for seed, a, o in zip(
                row.seeds, row.first_arrivals(), row.first_optimals(), strict=True
            ):
                total += 1
                if a is None or o is None or base is None:
                    continue
                found += 1
                if o / base > worst:
                    worst, where = o / base, f"{name} {row.row.label}, seed {seed}"
    text = (
        f"{found} of {total} runs reached the goal and found the optimal path "
        f"({', '.join(names)}); largest first optimal / none mean {worst:.2f} ({where})"
    )
    return text, found == total and worst <= IMPRACTICAL_FACTOR


_NOT_HARMFUL: tuple[tuple[str, str], ...] = (
    ("table1", "key 1"),
    ("table1", "key 2"),
    ("table2", "correct"),
    ("table3", "correct"),
    ("table3", "wrong"),
    ("table4", "correct"),
)
_HARMFUL: tuple[tuple[str, str], ...] = (("table2", "wrong"), ("table4", "wrong"))


def _d_large_or_zero(side: Side) -> tuple[str, bool | None]:
    cases = [(n, r, True) for n, r in _NOT_HARMFUL if side.has(n)]
    cases += [(n, r, False) for n, r in _HARMFUL if side.has(n)]
    ok = total = 0
    failures = []
    for name, role, large in cases:
        for row in side.rows(name):
            if role not in dict(row.roles):
                continue
            d = side.d_end(name, row.subgoals, role)
            if d is None and not isinstance(side, _Ours):
                continue
            passes = d is not None and (d >= D_LARGE if large else d <= D_ZERO)
            total += 1
            ok += passes
            if not passes:
                failures.append(f"{name} '{row.label}' {role} {_sci(d)}")
    failing = "; ".join(failures) or "none"
    if isinstance(side, _Ours):
        return f"{ok} of {total} pass; failing (mean d after the last episode): {failing}", (
            ok == total
        )
    text = f"{ok} of {total} (table, row, key) means pass; failing: {failing}"
    return text, ok == total if total else None


def _gap_larger(side: Side) -> tuple[str, bool]:
    base = [side.gap("table2", s) for s in ("none", "key1 -> F")]
    parts, holds = [], True
    for subgoals in _WRONG_ROWS:
        g = side.gap("table2", subgoals)
        holds &= all(_lt(b, g) for b in base)
        parts.append(f"{_label(side, 'table2', subgoals)} {_fmt(g)}")
    return f"none {_fmt(base[0])}, correct {_fmt(base[1])}; " + "; ".join(parts), holds


def _harder_world(side: Side) -> tuple[str, bool]:
    n2, n3 = side.means("table2", "none"), side.means("table3", "none")
    s2 = _div(n2[1], side.means("table2", "key1 -> F")[1])
    s3 = _div(n3[1], side.means("table3", "key1 -> F")[1])
    text = f"none {_pair(n3)} on gw2x vs {_pair(n2)} on gw2; speed-up {_fmt(s3)}x vs {_fmt(s2)}x"
    return text, _both_below(n2, n3) and _lt(s2, s3)


def _worse_effect(side: Side) -> tuple[str, bool]:
    slow = {
        n: [
            _div(w, b)
            for w, b in zip(side.means(n, "key2 -> F"), side.means(n, "none"), strict=True)
        ]
        for n in ("table2", "table4")
    }
    text = "wrong / none (arrival, optimal): " + "; ".join(
        f"{'gw3' if n == 'table4' else 'gw2'} "
        + ", ".join("n/a" if x is None else f"{x:.2f}" for x in v)
        for n, v in slow.items()
    )
    return text, all(_lt(a, b) for a, b in zip(slow["table2"], slow["table4"], strict=True))


def _subgoals_faster(side: Side) -> tuple[str, bool]:
    none = side.means("table5", "none")[0]
    slower = [
        r.label
        for r in side.rows("table5")
        if r.roles and not _lt(side.means("table5", r.subgoals)[0], none)
    ]
    return f"none {_fmt(none)}; not faster: " + (", ".join(slower) or "none"), not slower


def _parallel_worst(side: Side) -> tuple[str, bool]:
    parallel = "key1 -> F; key2 -> F"
    values = {r.subgoals: side.means("table5", r.subgoals)[1] for r in side.rows("table5")}
    known = {s: v for s, v in values.items() if v is not None}
    if not known:
        return "no means", False
    worst = max(known, key=known.__getitem__)
    text = (
        f"parallel {_fmt(values[parallel])}; "
        f"largest {_label(side, 'table5', worst)} {_fmt(known[worst])}"
    )
    return text, worst == parallel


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


CHECKS: tuple[Callable[[Results], Claim | None], ...] = (
    TwoSided("C1", ("table1",), _speedup).check,
    TwoSided("C2", ("table2", "table3", "table4"), _correct_faster, any_of=True).check,
    TwoSided("C3", ("table2", "table3", "table4", "table5"), _wrong_not_fatal, any_of=True).check,
    TwoSided("C4", ("table2",), _wrong_delays).check,
    TwoSided("C5", ("table2",), _d_separates).check,
    TwoSided("C6", ("table2", "table4"), _d_marks_harmful, any_of=True).check,
    TwoSided("C7", ("table3",), _wrong_not_harmful).check,
    _c_vanishes,
    _ablation_off,
    _ablation_single,
    TwoSided("C11", ("table1", "table2", "table3", "table4"), _d_large_or_zero, any_of=True).check,
    _decays_faster,
    TwoSided("C13", ("table2",), _gap_larger).check,
    TwoSided("C14", ("table2", "table3"), _harder_world).check,
    TwoSided("C15", ("table2", "table4"), _worse_effect).check,
    TwoSided("C16", ("table5",), _subgoals_faster).check,
    TwoSided("C17", ("table5",), _parallel_worst).check,
)
"""Every claim, in id order: the two-sided ones test the paper's means and our runs with one
function of a side (:class:`TwoSided`); C8, C9, C10 and C12 have no numbers in the paper."""


def check_claims(results: Results) -> list[Claim]:
    """Check every claim whose tables are in ``results`` (keyed by table name).

    Args:
        results: the tables as run, by name (``table1`` .. ``table5``, ``ablation-<mode>``).

    Returns:
        One :class:`Claim` per claim whose tables were run, in id order.
    """
    return [c for c in (check(results) for check in CHECKS) if c is not None]


def _paper_outcome(holds: bool | None) -> str:
    """Whether the claim holds on the paper's numbers, as a note ('': the paper gives none)."""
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
            f"({'as few as ' if differ else ''}{fewest} seeds a row: a smoke run, whose outcomes "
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
        The text: per claim, whether it holds, the quote with its section, the test, and the
        paper's and our numbers (with the same test's outcome on the paper's numbers).
    """
    counts = {"": seeds} if isinstance(seeds, int) else dict(seeds or {})
    lines = ["Claims of the paper (Sections 2-3)", *_seed_notes(counts)]
    differ = len(set(counts.values())) > 1
    for c in claims:
        lines.append(f"[{'holds' if c.holds else 'DOES NOT HOLD'}] {c.id} (Section {c.section})")
        lines.append(f'    paper says: "{c.quote}"')
        lines.append(f"    tested as:  {c.operationalisation}")
        lines.append(f"    paper:      {c.paper}{_paper_outcome(c.paper_holds)}")
        lines.append(f"    ours:       {c.ours}")
        if differ and tables is not None:
            seeds_of = ", ".join(f"{t} {counts[t]}" for t in tables.get(c.id, ()))
            lines.append(f"    seeds:      {seeds_of}")
    return "\n".join(lines)
