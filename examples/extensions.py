"""The subgoal audit with and without extension E-1 on tasks with a step cost (docs/extensions.md).

For every problem and judgement (the paper's, E-1 and E-1's rejected candidates), audits the
problem's correct and wrong subgoal structures over seeds 0..N-1 with the audit's rule
(docs/audit.md), once with each evidence of its harm test (every measurement, the default; d
at the horizon; and the harm share of E-3) on the same trials, and prints, per subgoal, how
many seeds call it harmful, how many have a decayed d (the rule's first test), the median d at
the horizon and the median harm share:

    python examples/extensions.py --seeds 10 --out docs/extensions/audits.json.gz
    python examples/extensions.py --problems taxi --judgements paper E-1 --seeds 20 --out F

Needs the extra ``gym``. The trials run through ``problem_trials``: on the tabulated path for a
deterministic problem (the adapter's results bit for bit), on the adapter for a stochastic one.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from subgoal_rl.audit import Thresholds
from subgoal_rl.audit.core import basic_provenance
from subgoal_rl.audit.evidence import assemble
from subgoal_rl.audit.gym_trials import problem_trials
from subgoal_rl.audit.plan import plan_audit
from subgoal_rl.audit.rule import EVIDENCE
from subgoal_rl.audit.trials import execute
from subgoal_rl.config import LearnConfig
from subgoal_rl.gym.problems import PROBLEMS
from subgoal_rl.trials import store

JUDGEMENTS: dict[str, tuple[str, ...]] = {
    "paper": (),
    "E-1": ("E-1",),
    "E-1-informed": ("E-1-informed",),
    "E-1-moved": ("E-1-moved",),
}
PLAN: dict[str, tuple[str, ...]] = {
    "taxi": tuple(JUDGEMENTS),
    "gw2-cost": ("paper", "E-1"),
}
"""The judgements run on each problem (the rejected candidates on Taxi only, for time: a run
that never finds the optimum goes on to 3000 episodes on the adapter)."""
STRUCTURES = ("correct", "wrong", "wrong-correct")


def run(
    seeds: int, jobs: int, plan: dict[str, tuple[str, ...]] | None = None
) -> list[dict[str, Any]]:
    """Every (problem, judgement, structure, evidence) audit, as rows of per-subgoal counts."""
    rows: list[dict[str, Any]] = []
    for problem, judgements in (plan or PLAN).items():
        spec = PROBLEMS[problem]()
        trials = problem_trials(problem, jobs)
        for judgement in judgements:
            config = LearnConfig(extensions=JUDGEMENTS[judgement])
            for structure in STRUCTURES:
                if structure not in spec.structures:
                    continue
                graph = spec.structures[structure]
                start = time.perf_counter()
                audit_plan = plan_audit(problem, graph, seeds, config=config)
                lookup = execute(audit_plan.requests(), trials)
                seconds = round(time.perf_counter() - start, 1)
                for evidence in EVIDENCE:
                    report = assemble(
                        audit_plan,
                        lookup,
                        thresholds=Thresholds(evidence=evidence),
                        provenance=basic_provenance(),
                    )
                    for name, finding in report.findings().items():
                        sub = report.subgoal(name)
                        rows.append(
                            {
                                "problem": problem,
                                "judgement": judgement,
                                "evidence": evidence,
                                "structure": structure,
                                "subgoals": graph,
                                "subgoal": name,
                                "wrong": name in spec.wrong,
                                "finding": finding,
                                "labels": list(sub.labels),
                                "decayed": list(sub.decayed),
                                "d": list(sub.d_final),
                                "share": list(sub.harm_share),
                                "judged": list(sub.judged),
                                "effect": list(sub.effect),
                                "seconds": seconds,
                            }
                        )
                    print(
                        f"{problem} {judgement} {evidence} {graph}: {report.findings()}",
                        file=sys.stderr,
                    )
    return rows


def _median_share(shares: list[float | None]) -> str:
    """The median harm share over the seeds that judged the subgoal ("-" if none did)."""
    known = [x for x in shares if x is not None]
    return f"{statistics.median(known):.3f}" if known else "-"


def markdown(rows: list[dict[str, Any]]) -> str:
    """One line per audited subgoal and evidence: seeds harmful, seeds with d decayed, median d,
    median harm share, median effect, finding."""
    lines = [
        "| problem | judgement | evidence | subgoals | subgoal | seeds harmful | d decayed "
        "| median d | median share | median effect | finding |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        n = len(r["labels"])
        harmful = sum(label == "harmful" for label in r["labels"])
        name = f"{r['subgoal']} (wrong)" if r["wrong"] else r["subgoal"]
        lines.append(
            f"| {r['problem']} | {r['judgement']} | {r.get('evidence', 'd')} | `{r['subgoals']}` "
            f"| {name} | {harmful}/{n} | {sum(r['decayed'])}/{n} "
            f"| {statistics.median(r['d']):.2g} | {_median_share(r.get('share', []))} "
            f"| {statistics.median(r['effect']):+g} | {r['finding']} |"
        )
    return "\n".join(lines)


PLOTTED = {
    "d": ("d at the horizon (per seed)", 1e-3, True),
    "share": ("harm share over the trial (per seed)", 1 / 3, False),
}
"""What each plot shows: its axis label, the threshold line of the audit, log scale."""


def plot(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Per problem: d at the horizon (``d-<problem>.png``) and the harm share
    (``share-<problem>.png``) of each seed, per judgement, for each subgoal alone."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for problem in dict.fromkeys(r["problem"] for r in rows):
        mine = [
            r
            for r in rows
            if r["problem"] == problem
            and r["structure"] != "wrong-correct"
            and r.get("evidence", "d") == "d"
        ]
        judgements = list(dict.fromkeys(r["judgement"] for r in mine))
        for kind, (label, line, log) in PLOTTED.items():
            if not any(r.get(kind) for r in mine):
                continue
            fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(judgements), 3.2))
            for r in mine:
                x = judgements.index(r["judgement"]) + (0.12 if r["wrong"] else -0.12)
                values = [v for v in r.get(kind, []) if v is not None]
                ax.scatter(
                    [x] * len(values), [max(v, 1e-12) for v in values] if log else values,
                    s=14, alpha=0.7, color="tab:red" if r["wrong"] else "tab:blue",
                    label=f"{r['subgoal']} ({'wrong' if r['wrong'] else 'correct'}) alone",
                )  # fmt: skip
            if log:
                ax.set_yscale("log")
            ax.axhline(line, color="grey", lw=0.8, ls="--")
            ax.set_xticks(range(len(judgements)), judgements)
            ax.set_ylabel(label)
            ax.set_title(f"{problem}: the wrong and the correct subgoal, each alone", fontsize=9)
            handles, labels = ax.get_legend_handles_labels()
            unique = dict(zip(labels, handles, strict=True))
            ax.legend(unique.values(), unique.keys(), fontsize=7, loc="best")
            fig.tight_layout()
            path = out / f"{kind}-{problem}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written


def main() -> int:
    """Run the audits (or, with --report, print the table of a records file)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default 10)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, help="write the rows here (gzip-compressed JSON)")
    parser.add_argument("--report", type=Path, help="print the table of this file and stop")
    parser.add_argument("--plots", type=Path, help="with --report: write d-<problem>.png here")
    parser.add_argument("--problems", nargs="+", choices=sorted(PROBLEMS), help="default: PLAN")
    parser.add_argument("--judgements", nargs="+", choices=list(JUDGEMENTS), help="with --problems")
    args = parser.parse_args()
    if args.report is not None:
        rows = store.read_records(args.report)["rows"]
        print(markdown(rows))
        for path in plot(rows, args.plots) if args.plots is not None else []:
            print(f"wrote {path}", file=sys.stderr)
        return 0
    start = time.perf_counter()
    plan = None
    if args.problems is not None:
        plan = {p: tuple(args.judgements or ("paper", "E-1")) for p in args.problems}
    rows = run(args.seeds, args.jobs, plan)
    store.write_study(args.out, "examples/extensions.py", time.perf_counter() - start, rows)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
