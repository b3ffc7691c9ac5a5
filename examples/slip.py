"""Extension E-2 measured: the paper's Tables 2-5 with slip p, judged by the exact expected return.

For each row of Tables 2-5, each seed and each judgement (the paper's and E-1; one run for the
rows without subgoals, which have no control),
runs the trial with slip p (the compiled engine when numba imports) and reports, from its
tables after episodes 100, 300 and the horizon (runs of the same seed cut there; a trial cut
at k episodes has the tables of the full trial after k episodes): the expected discounted
return of the greedy policy on Q_A under slip p, computed exactly
(``subgoal_rl.worlds.evaluation``), as a fraction of the optimal one; d of the correct and the
wrong key after the horizon; and their verdict counts over the trial with the harm share of
E-3 (``spec/extensions.md``).

    python examples/slip.py --slip 0.1 --seeds 20 --out docs/extensions/slip.json.gz

The greedy path of ``spec/protocol.md`` is the intended path (no slip); its length is no
measure of a policy under slip, so first arrival and first optimal are not reported here.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl import engine
from subgoal_rl.config import LearnConfig
from subgoal_rl.equations import composite_q
from subgoal_rl.experiments import store
from subgoal_rl.experiments.paper import TABLES
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.dynamics import Dynamics
from subgoal_rl.worlds.evaluation import greedy_policy, optimal_return, policy_return

GAMMA = 0.9
CHECKPOINTS = (100, 300)
JUDGEMENTS: dict[str, tuple[str, ...]] = {"paper": (), "E-1": ("E-1",)}


def greedy_return(dyn: Dynamics, result: TrialResult, p: float) -> float:
    """The exact expected return of the greedy policy on Q_A of a trial's final tables."""
    c, d = result.c[-1], result.d[-1]
    q_a = np.array([composite_q(q, result.q_sub[:, s], c, d) for s, q in enumerate(result.q)])
    return policy_return(dyn, greedy_policy(q_a), p, GAMMA)


def run(p: float, seeds: int) -> list[dict[str, Any]]:
    """Every (table, row, judgement, seed) with the returns at the checkpoints and final d."""
    rows: list[dict[str, Any]] = []
    for name in ("table2", "table3", "table4", "table5"):
        table = TABLES[name]
        dyn = load_world(table.world)
        best = optimal_return(dyn, p, GAMMA)
        for row in table.rows:
            graph = SubgoalGraph.parse(row.subgoals)
            roles = dict(row.roles)
            # without subgoals there is no control, so the judgements are the same trial
            judgements = JUDGEMENTS if graph.n else {"paper": ()}
            for judgement, extensions in judgements.items():
                for seed in range(seeds):
                    returns = []
                    for episodes in (*CHECKPOINTS, table.horizon):
                        cfg = LearnConfig(
                            episodes=episodes, seed=seed, delta=row.delta, slip=p,
                            extensions=extensions,
                        )  # fmt: skip
                        result = engine.run(dyn, graph, cfg)
                        returns.append(greedy_return(dyn, result, p) / best)
                    final = result.d[-1]
                    d = {role: float(final[graph.subgoals.index(k)]) for role, k in roles.items()}
                    counts = {
                        role: result.verdicts[graph.subgoals.index(k)].tolist()
                        for role, k in roles.items()
                    }
                    rows.append(
                        {
                            "table": name, "row": row.label, "judgement": judgement,
                            "seed": seed, "returns": returns, "d": d, "optimal": best,
                            "verdicts": counts,
                        }
                    )  # fmt: skip
        print(f"{name} done", file=sys.stderr, flush=True)
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """One line per (table, row, judgement): median return fractions and median d."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["table"], r["row"], r["judgement"]), []).append(r)
    lines = [
        "| table | row | judgement | return / optimal after 100 / 300 / horizon (median) "
        "| seeds within 1% of the optimum at the horizon | d correct (median) "
        "| d wrong (median) | harm share correct / wrong (median; seeds judged) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (table, row, judgement), rs in groups.items():
        med = " / ".join(f"{statistics.median(r['returns'][k] for r in rs):.3f}" for k in range(3))
        near = sum(r["returns"][-1] >= 0.99 for r in rs)

        def d_of(role: str, rs: list[dict[str, Any]] = rs) -> str:
            values = [r["d"][role] for r in rs if role in r["d"]]
            return f"{statistics.median(values):.2g}" if values else "-"

        good = "correct" if "correct" in rs[0]["d"] else "near"
        bad = "wrong" if "wrong" in rs[0]["d"] else "far"
        shares = f"{share_of(rs, good)} / {share_of(rs, bad)}"
        lines.append(
            f"| {table} | {row} | {judgement} | {med} | {near}/{len(rs)} | {d_of(good)} "
            f"| {d_of(bad)} | {shares} |"
        )
    return "\n".join(lines)


def share_of(rows: list[dict[str, Any]], role: str) -> str:
    """The median harm share of ``role`` over the seeds that judged it, and how many did."""
    counts = [x["verdicts"][role] for x in rows if role in x.get("verdicts", {})]
    if not counts:
        return "-"
    known = [h / (r + h) for r, h in counts if r + h]
    return f"{statistics.median(known):.2f} ({len(known)})" if known else "- (0)"


def main() -> int:
    """Run the study (or print the table of a records file with --report)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slip", type=float, default=0.1, help="slip probability (0.1)")
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 (default 20)")
    parser.add_argument("--out", type=Path, help="write the rows here (gzip-compressed JSON)")
    parser.add_argument("--report", type=Path, help="print the table of this file and stop")
    args = parser.parse_args()
    if args.report is not None:
        print(markdown(store.read_records(args.report)["rows"]))
        return 0
    start = time.perf_counter()
    rows = run(args.slip, args.seeds)
    store.write_study(args.out, "examples/slip.py", time.perf_counter() - start, rows)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
