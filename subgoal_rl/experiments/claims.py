"""Every claim of the paper's Section 3, checked automatically over the seeds.

Each check returns a :class:`Claim`: what the paper says, its evidence, ours, and whether the
claim holds here. A claim whose tables were not run is left out.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from subgoal_rl.experiments.reproduce import RowResult, TableResult
from subgoal_rl.experiments.stats import describe


@dataclass(frozen=True)
class Claim:
    """One claim and its check."""

    id: str
    section: str
    claim: str
    paper: str
    ours: str
    holds: bool


Results = Mapping[str, TableResult]

FULL_SEEDS = 20
"""The seeds a row of the full reproduction (docs/reproduction.md); fewer is a smoke run."""


def _row(result: TableResult, subgoals: str) -> RowResult:
    return next(r for r in result.rows if r.row.subgoals == subgoals)


def _mean(values: list[int | None] | list[float | None]) -> float | None:
    return describe(values).mean


def _fmt(x: float | None) -> str:
    return "never" if x is None else f"{x:.1f}"


def _speedup(results: Results) -> Claim | None:
    if "table1" not in results:
        return None
    none, sub = (r for r in results["table1"].rows)
    ratios = []
    for q in ("first_arrivals", "first_optimals"):
        a, b = _mean(getattr(none, q)()), _mean(getattr(sub, q)())
        ratios.append(None if a is None or b is None else a / b)
    holds = all(r is not None and r > 10.0 for r in ratios)
    return Claim(
        "C1",
        "3.1 / Table 1",
        "correct subgoals make learning more than ten times faster (GW1)",
        "11861.0 / 1063.2 = 11.2x to first arrival, 13295.8 / 1068.0 = 12.4x to optimal",
        "mean speed-up "
        + ", ".join("n/a" if r is None else f"{r:.1f}x" for r in ratios)
        + " (first arrival, optimal)",
        holds,
    )


def _correct_faster(results: Results) -> Claim | None:
    names = [n for n in ("table2", "table3", "table4") if n in results]
    if not names:
        return None
    parts, holds = [], True
    for name in names:
        none, correct = _row(results[name], "none"), _row(results[name], "key1 -> F")
        a, b = _mean(none.first_optimals()), _mean(correct.first_optimals())
        ok = a is not None and b is not None and b < a
        holds &= ok
        parts.append(f"{name}: {_fmt(b)} vs {_fmt(a)}")
    return Claim(
        "C2",
        "3.2-3.3 / Tables 2-4",
        "with the exact subgoal the optimal path is found faster than without subgoals",
        "Table 2: 79.0 vs 103.2; Table 3: 121.2 vs 343.6; Table 4: 99.6 vs 155.8",
        "mean episodes to optimal, correct vs none: " + "; ".join(parts),
        holds,
    )


_WRONG_ROWS = ("key2 -> F", "key1 -> key2 -> F", "key2 -> key1 -> F", "key1 -> F; key2 -> F")


def _wrong_not_fatal(results: Results) -> Claim | None:
    names = [n for n in ("table2", "table3", "table4", "table5") if n in results]
    if not names:
        return None
    found = total = 0
    for name in names:
        for subgoals in _WRONG_ROWS:
            optimals = _row(results[name], subgoals).first_optimals()
            found += sum(x is not None for x in optimals)
            total += len(optimals)
    return Claim(
        "C3",
        "3.2-3.3 / Tables 2-5",
        "with wrong or less preferable subgoals the agent still finds the optimal path",
        "every averaged entry of Tables 2-5 is finite",
        f"{found} of {total} runs with such subgoals found the optimal path ({', '.join(names)})",
        found == total,
    )


def _wrong_delays(results: Results) -> Claim | None:
    if "table2" not in results:
        return None
    t = results["table2"]
    base = _mean(_row(t, "none").first_optimals())
    parts, holds = [], True
    for subgoals in ("key2 -> F", "key1 -> key2 -> F", "key1 -> F; key2 -> F"):
        m = _mean(_row(t, subgoals).first_optimals())
        holds &= base is not None and m is not None and m > base
        parts.append(f"{subgoals}: {_fmt(m)}")
    return Claim(
        "C4",
        "3.2 / Table 2",
        "a wrong subgoal (alone, after the correct one, or in parallel) delays learning",
        "optimal after 206.8, 180.0, 163.4 episodes vs 103.2 without subgoals",
        f"mean episodes to optimal vs {_fmt(base)} without: " + "; ".join(parts),
        holds,
    )


_BOTH_ROWS = ("key1 -> key2 -> F", "key2 -> key1 -> F", "key1 -> F; key2 -> F")


def _d_separates(results: Results) -> Claim | None:
    if "table2" not in results:
        return None
    t = results["table2"]
    parts, holds = [], True
    for subgoals in _BOTH_ROWS:
        ratios = t.ratio_stat(_row(t, subgoals))
        holds &= ratios.mean is not None and ratios.mean > 1e5
        mean = "n/a" if ratios.mean is None else f"{ratios.mean:.2e}"
        median = "n/a" if ratios.median is None else f"{ratios.median:.2e}"
        parts.append(f"{subgoals}: mean {mean}, median {median}")
    return Claim(
        "C5",
        "3.2 / Table 2",
        "d_correct / d_wrong is larger than 1e5 in every structure with both keys",
        "1.30e7, 1.37e5, 1.03e8",
        "; ".join(parts),
        holds,
    )


def _d_marks_harmful(results: Results) -> Claim | None:
    names = [n for n in ("table2", "table4") if n in results]
    if not names:
        return None
    parts, holds = [], True
    for name in names:
        t = results[name]
        for subgoals in _BOTH_ROWS:
            row = _row(t, subgoals)
            correct, wrong = row.stat("d:correct").median, row.stat("d:wrong").median
            ok = correct is not None and wrong is not None and wrong < correct
            holds &= ok
            parts.append(f"{name} {subgoals}: {_compare(wrong, correct)}")
    return Claim(
        "C6",
        "3.2-3.3 / Tables 2, 4",
        "d_i after learning tells the harmful subgoal: d_wrong < d_correct",
        "every row of Tables 2 and 4 with both keys",
        "median d_wrong vs d_correct: " + "; ".join(parts),
        holds,
    )


def _compare(wrong: float | None, correct: float | None) -> str:
    """``wrong < correct`` with both numbers, or why the claim fails (``>=``, or missing)."""
    if wrong is None or correct is None:
        return f"{_sci(wrong)} vs {_sci(correct)} (a d is missing)"
    sign = "<" if wrong < correct else ">="
    flag = "" if wrong < correct else " (not smaller)"
    return f"{wrong:.1e} {sign} {correct:.1e}{flag}"


def _sci(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.1e}"


def _wrong_not_harmful(results: Results) -> Claim | None:
    if "table3" not in results:
        return None
    t = results["table3"]
    none = _mean(_row(t, "none").first_arrivals())
    wrong = _mean(_row(t, "key2 -> F").first_arrivals())
    d3 = _row(t, "key2 -> F").stat("d:wrong").median
    holds = none is not None and wrong is not None and wrong < none
    ours = f"first arrival {_fmt(wrong)} with the wrong key vs {_fmt(none)} without"
    if "table2" in results:
        d2 = _row(results["table2"], "key2 -> F").stat("d:wrong").median
        holds &= d2 is not None and d3 is not None and d3 > 10.0 * d2
        ours += f"; median d_wrong {d3:.1e} on gw2x vs {d2:.1e} on gw2" if d2 and d3 else ""
    return Claim(
        "C7",
        "3.3 / Table 3",
        "on gw2x the wrong key is wrong but not harmful: it speeds learning up and d stays large",
        "first arrival 196.8 vs 323.8; d_wrong 2.23e-2 (vs 9.79e-5 on gw2)",
        ours,
        holds,
    )


def _c_vanishes(results: Results) -> Claim | None:
    rows = [
        (t, r)
        for name, t in results.items()
        if name.startswith("table") and name != "table1"
        for r in t.rows
        if r.row.roles
    ]
    if not rows:
        return None
    finals = [c for t, r in rows for s in r.summaries for c in s.at("c", s.episodes)]
    stat = describe(finals)
    below = sum(c < 1e-2 for c in finals)
    return Claim(
        "C8",
        "2 (after Fig. 3)",
        "all coefficients c_i tend to zero as learning progresses",
        "stated, no numbers",
        f"c_i at the end of the runs: median {stat.median:.1e}; "
        f"{below} of {len(finals)} below 1e-2",
        below == len(finals),
    )


def _ablation_off(results: Results) -> Claim | None:
    if "ablation-off" not in results:
        return None
    t = results["ablation-off"]
    missed = total = 0
    for subgoals in _WRONG_ROWS:
        optimals = _row(t, subgoals).first_optimals()
        missed += sum(x is None for x in optimals)
        total += len(optimals)
    return Claim(
        "C9",
        "3.2 (ablation)",
        "without the control, a wrong subgoal stops the optimal path from being found within "
        "200000 episodes (in most runs)",
        "not found in 4 of 5 runs, in each of the four structures with a wrong subgoal",
        f"not found in {missed} of {total} runs",
        missed * 2 > total,
    )


def _ablation_single(results: Results) -> Claim | None:
    modes = [m for m in ("c-only", "d-only") if f"ablation-{m}" in results]
    if not modes or "ablation-on" not in results:
        return None

    def wrong_mean(name: str) -> float | None:
        values = [x for s in _WRONG_ROWS for x in _row(results[name], s).first_optimals()]
        return _mean(values)

    both = wrong_mean("ablation-on")
    parts, holds = [], True
    for mode in modes:
        name = f"ablation-{mode}"
        found = all(
            x is not None for s in _WRONG_ROWS for x in _row(results[name], s).first_optimals()
        )
        m = wrong_mean(name)
        holds &= found and m is not None and both is not None and m >= both
        parts.append(f"{mode}: mean {_fmt(m)}, all found: {found}")
    return Claim(
        "C10",
        "3.2 (ablation)",
        "with only c or only d controlled, results are similar but learning is delayed "
        "when a wrong subgoal is given",
        "prose only",
        f"mean episodes to optimal over the wrong-subgoal rows, both controlled {_fmt(both)}; "
        + "; ".join(parts),
        holds,
    )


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
)


def check_claims(results: Results) -> list[Claim]:
    """Check every claim whose tables are in ``results`` (keyed by table name)."""
    return [c for c in (check(results) for check in CHECKS) if c is not None]


def render_claims(claims: list[Claim], seeds: int | None = None) -> str:
    """The claims report as text.

    Args:
        claims: the checked claims.
        seeds: the seeds per row; below :data:`FULL_SEEDS` the report says that this is a
            smoke run and how to run the full one.

    Returns:
        The text, one verdict line and the paper's and our evidence per claim.
    """
    lines = ["Claims of Section 3"]
    if seeds is not None and seeds < FULL_SEEDS:
        lines.append(
            f"({seeds} seeds a row: a smoke run, whose verdicts can change with more seeds; "
            f"the full run is `subgoal-rl reproduce all --seeds {FULL_SEEDS}`, discussed in "
            "docs/reproduction.md)"
        )
    for c in claims:
        lines.append(f"[{'holds' if c.holds else 'DOES NOT HOLD'}] {c.id} ({c.section}): {c.claim}")
        lines.append(f"    paper: {c.paper}")
        lines.append(f"    ours:  {c.ours}")
    return "\n".join(lines)
