"""The short terminal table of an audit."""

from __future__ import annotations

import statistics
from collections.abc import Sequence

from subgoal_rl.audit.report import AuditReport, SubgoalAudit
from subgoal_rl.audit.rule import censored


def median_episodes(values: Sequence[int | None], horizon: int) -> str:
    """The median episode count over seeds, ``>H`` when most seeds never got there.

    Args:
        values: one episode per seed, None where not within the horizon.
        horizon: the horizon H (None counts as H + 1).

    Returns:
        The median as text, with ``(k/N)`` appended when only k of N seeds got there.
    """
    m = statistics.median([censored(v, horizon) for v in values])
    text = f">{horizon}" if m > horizon else f"{m:g}"
    reached = sum(v is not None for v in values)
    return text if reached == len(values) else f"{text} ({reached}/{len(values)})"


def align(rows: Sequence[Sequence[str]], right: Sequence[bool] = ()) -> list[str]:
    """Pad each column to its widest cell, so that no cell is cut and the columns line up.

    Args:
        rows: the header row, then the data rows (all of one length).
        right: per column, whether it is right-aligned (numbers); default left.

    Returns:
        One line per row, columns separated by two spaces, trailing spaces removed.
    """
    widths = [max(len(row[k]) for row in rows) for k in range(len(rows[0]))]
    flags = [k < len(right) and right[k] for k in range(len(widths))]
    return [
        "  ".join(
            cell.rjust(w) if flag else cell.ljust(w)
            for cell, w, flag in zip(row, widths, flags, strict=True)
        ).rstrip()
        for row in rows
    ]


def render(report: AuditReport) -> str:
    """The audit as a short text table (one line per subgoal) with the rule in one line."""
    h, n = report.horizon, len(report.seeds)
    t = report.thresholds
    lines = [
        f"audit of {report.subgoals} on {report.world}: {n} seeds, d read after episode {h}",
        "episodes to the optimal path (median over seeds): "
        f"all subgoals {median_episodes(report.optimal_with, h)}, "
        f"no subgoal {median_episodes(report.optimal_none, h)}",
        "",
    ]
    table = [
        [
            "subgoal",
            "d: median [q25, q75]",
            "decayed",
            "without it",
            "effect [95% CI]",
            "harmful? agree [95% CI]",
            "finding",
            "agree [95% CI]",
            "stable",
        ]
    ]
    for s in report.subgoal_audits:
        a = s.agreement
        harm = "harmful" if a.finding == "harmful" else "not harmful"
        table.append(
            [
                s.name,
                f"{s.d_median:.2e} [{s.d_q25:.2e}, {s.d_q75:.2e}]",
                f"{sum(s.decayed)}/{n}",
                median_episodes(s.optimal_without, h),
                f"{s.effect_median:+.1f} [{s.effect_low:+.1f}, {s.effect_high:+.1f}]",
                f"{harm} {a.harm_agree}/{a.seeds} [{a.harm_low:.2f}, {a.harm_high:.2f}]",
                s.finding,
                f"{a.agree}/{a.seeds} [{a.low:.2f}, {a.high:.2f}]",
                f"{a.stability:.2f}" + _doubt(s),
            ]
        )
    if t.evidence != "d" and any(s.harm_share for s in report.subgoal_audits):
        table[0].insert(3, "share: median")
        for row, s in zip(table[1:], report.subgoal_audits, strict=True):
            row.insert(3, _median_share(s.harm_share))
    if t.evidence == "combined":
        table[0].insert(3, "walk longer")
        table[0].insert(-2, "paper's d rule")
        for row, s in zip(table[1:], report.subgoal_audits, strict=True):
            row.insert(3, _walks(s.detour, n))
            row.insert(-2, s.d_finding or "-")
    lines += align(table, right=(False, False, True, True))
    lines += ["", _rule_line(report)]
    lines += [
        "effect = episodes to the optimal path without the subgoal minus with it (median, "
        f"never = {h + 1}); agree = seeds giving the same answer, with a 95% bootstrap "
        "interval; stable = fraction of bootstrap resamples giving the same finding.",
    ]
    return "\n".join(lines)


def _doubt(audit: SubgoalAudit) -> str:
    """Why a finding is not confident: its evidence disagrees, no trial found an optimal path,
    or its seeds split."""
    if audit.votes.disagree:
        said = ", ".join(
            f"{name} {vote}"
            for name, vote in (
                ("effect", audit.votes.effect),
                ("walk", audit.votes.detour),
                ("share", audit.votes.share),
                ("d", audit.votes.d),
                ("blame", audit.votes.blame),
                ("unused", audit.votes.unused),
                ("excess", audit.votes.excess),
                ("avoid", audit.votes.avoided),
            )
            if vote is not None
        )
        return f"  (not confident: the evidence disagrees: {said})"
    if audit.votes.no_optimal_path:
        return "  (not confident: no trial found an optimal path, so removing it showed nothing)"
    return "" if audit.agreement.confident else "  (not confident: the seeds split)"


def _walks(detours: Sequence[int | None], n: int) -> str:
    """Seeds whose walk through the subgoal is longer than the learnt path, of those measured."""
    if not detours:
        return "not measured"
    known = [x for x in detours if x is not None]
    return f"{sum(x > 0 for x in known)}/{len(known)}" + ("" if len(known) == n else f" of {n}")


def _median_share(shares: Sequence[float | None]) -> str:
    """The median harm share over the seeds that judged the subgoal, or "never judged"."""
    known = [x for x in shares if x is not None]
    return f"{statistics.median(known):.3f} ({len(known)})" if known else "never judged"


def _rule_line(report: AuditReport) -> str:
    """The rule of the report's evidence in one line."""
    t = report.thresholds
    if t.evidence == "combined":
        return (
            "rule (docs/audit.md, combined): harmful if removing it clearly speeds learning "
            f"(sign test on the effects, level {t.level:g}), or its walk (greedy on Q_i to it, "
            "then on Q_A) is longer than the learnt path in most seeds, or its walk is longer "
            "than a shortest path in most seeds and removing it speeds learning in more seeds "
            "than it slows it and than removing any other such subgoal, or in most seeds the "
            "path became optimal while its walk failed and removing it did not delay that "
            "(unused), or its walk is longer than a shortest path in most seeds, removing it "
            "changed no seed's first optimal episode and every other subgoal's walk is on a "
            "shortest path in most seeds (excess), or in most seeds the agent learnt a shortest "
            "path with it out of reach (its key's cell a wall) but none without it in the "
            "graph (avoid), or no walk is as short "
            f"and most seeds have share >= {t.share:.4g} or d decayed; else helpful if it helps "
            "in most seeds, else redundant-but-harmless."
        )
    tail = (
        "else redundant-but-harmless; per seed, then harmful if most seeds say so, else "
        "helpful or redundant by count."
    )
    if t.evidence == "share":
        return (
            f"rule (docs/audit.md, evidence share): harmful = harm share >= {t.share:.4g} "
            "(harmful verdicts / verdicts, E-3), whatever d; else helpful = without it the "
            f"optimal path comes later (effect > 0); {tail}"
        )
    return (
        f"rule (docs/audit.md): decayed = d <= {t.decayed:g}, or d <= {t.soft:g} and {t.gap:g}x "
        "below another subgoal's d; helpful = without it the optimal path comes later "
        f"(effect > 0); harmful = decayed and not helpful; {tail}"
    )
