"""Extension E-2 measured: the paper's Tables 1-5 with slip p, judged by the exact expected return.

For each row of Tables 1-5, each seed and each method, runs the trial with slip p and reports,
from its tables after a tenth, three tenths and all of the table's horizon (runs of the same
seed cut there; a trial cut at k episodes has the tables of the full trial after k episodes):
the expected discounted return of the greedy policy under slip p and the probability that it
ever enters the goal, both computed exactly (``subgoal_rl.worlds.evaluation``); d of the two
keys after the horizon; and their verdict counts over the trial with the harm share of E-3
(``spec/extensions.md``). The methods (``docs/ecosystem.md``):

- ``none``: no subgoals (the rows without subgoals, once per seed);
- ``naive``: the subgoals with c = d = 1 (control "off");
- ``shaping``: potential-based shaping by the subgoals on plain Q-learning, on the Gymnasium
  adapter (its policy acts on (s, mask), valued on ``gym.evaluation.masked_dynamics``);
- ``paper``: the paper's controlled method; ``E-1``: the same with extension E-1.

Every method but shaping runs on the compiled engine when numba imports.

    python examples/slip.py --slip 0.1 --seeds 20 --jobs 2 --out docs/extensions/slip.json.gz
    python examples/slip.py --report docs/extensions/slip.json.gz --plots docs/extensions

The greedy path of ``spec/protocol.md`` is the intended path (no slip); its length is no
measure of a policy under slip, so first arrival and first optimal are not reported here.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl import engine
from subgoal_rl.config import LearnConfig
from subgoal_rl.equations import composite_q
from subgoal_rl.extensions import harm_share
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import learn
from subgoal_rl.gym.envs import GridWorldEnv, key_detectors
from subgoal_rl.gym.evaluation import masked_dynamics, masked_policy
from subgoal_rl.learner import subgoal_keys
from subgoal_rl.paper import TABLES
from subgoal_rl.trials import store
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.evaluation import (
    greedy_policy,
    optimal_return,
    policy_goal_probability,
    policy_return,
)

GAMMA = 0.9
TABLE_NAMES = ("table1", "table2", "table3", "table4", "table5")
METHODS = ("naive", "shaping", "paper", "E-1")
Job = tuple[float, str, int, str, int]
"""(slip p, table, row index, method, seed)."""


def checkpoints(horizon: int) -> tuple[int, int, int]:
    """The episodes after which the greedy policy is valued: a tenth, three tenths, all."""
    return horizon // 10, 3 * horizon // 10, horizon


@functools.cache
def best_return(world: str, p: float) -> float:
    """The optimal expected discounted return of a world under slip p (once per process)."""
    return optimal_return(load_world(world), p, GAMMA)


def value(world: str, graph: SubgoalGraph, config: LearnConfig, method: str) -> tuple[Any, ...]:
    """One trial of ``method``: its result, the exact return and goal probability of its
    greedy policy under the config's slip."""
    dyn, p = load_world(world), config.slip
    if method == "shaping":
        result: Any = learn(
            GridWorldEnv(world), graph, key_detectors(graph, dyn), config, shaping=True
        )
        tables = masked_dynamics(dyn, subgoal_keys(graph, dyn))
        policy = masked_policy(result, dyn.n_states, graph.n, shaping=True)
    else:
        result = engine.run(dyn, graph, config)
        c, d = result.c[-1], result.d[-1]
        q_a = np.array([composite_q(q, result.q_sub[:, s], c, d) for s, q in enumerate(result.q)])
        tables, policy = dyn, greedy_policy(q_a)
    return (
        result,
        policy_return(tables, policy, p, GAMMA),
        policy_goal_probability(tables, policy, p),
    )


def one(job: Job) -> dict[str, Any]:
    """One (table, row, method, seed): returns and goal probabilities at the checkpoints, the
    keys' final d and verdict counts."""
    p, name, index, method, seed = job
    table = TABLES[name]
    row = table.rows[index]
    graph = SubgoalGraph.parse(row.subgoals)
    returns, goals = [], []
    for episodes in checkpoints(table.horizon):
        config = LearnConfig(
            episodes=episodes, seed=seed, delta=row.delta or None, slip=p,
            control="off" if method == "naive" else "on",
            extensions=("E-1",) if method == "E-1" else (),
        )  # fmt: skip
        result, ret, goal = value(table.world, graph, config, method)
        returns.append(ret)
        goals.append(goal)
    controlled = method not in ("none", "shaping")
    roles = dict(row.roles) if controlled else {}
    return {
        "table": name, "row": row.label, "method": method, "seed": seed,
        "returns": returns, "goal": goals, "optimal": best_return(table.world, p),
        "d": {role: float(result.d[-1, graph.subgoals.index(k)]) for role, k in roles.items()},
        "verdicts": {
            role: result.verdicts[graph.subgoals.index(k)].tolist() for role, k in roles.items()
        },
    }  # fmt: skip


def jobs(p: float, seeds: int) -> list[Job]:
    """Every run: "none" for the rows without subgoals, every method for the others."""
    out = []
    for name in TABLE_NAMES:
        for index, row in enumerate(TABLES[name].rows):
            methods = METHODS if SubgoalGraph.parse(row.subgoals).n else ("none",)
            out += [(p, name, index, m, s) for m in methods for s in range(seeds)]
    return out


def share_of(rows: list[dict[str, Any]], role: str) -> str:
    """The median harm share of ``role`` over the seeds that judged it, and how many did."""
    counts = [x["verdicts"][role] for x in rows if role in x["verdicts"]]
    if not counts:
        return "-"
    known = [s for s in (harm_share(r, h) for r, h in counts) if s is not None]
    return f"{statistics.median(known):.2f} ({len(known)})" if known else "- (0)"


def grouped(rows: list[dict[str, Any]]) -> dict[tuple[str, str, str], list[dict[str, Any]]]:
    """The runs of each (table, row, method), in the order of the records."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["table"], r["row"], r["method"]), []).append(r)
    return groups


def markdown(rows: list[dict[str, Any]]) -> str:
    """One line per (table, row, method): median return fractions, goal probability, d, share."""
    lines = [
        "| table | row | method | return / optimal after 1/10, 3/10, all of the horizon "
        "(median) | P(goal) at the horizon (median) | runs with P(goal) >= 1/2 "
        "| d (median), first / second role | harm share (median; seeds judged), first / "
        "second role |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (name, label, method), rs in grouped(rows).items():
        first, second = TABLES[name].role_names
        if rs[0]["optimal"] > 0:
            med = " / ".join(
                f"{statistics.median(r['returns'][k] / r['optimal'] for r in rs):.3f}"
                for k in range(3)
            )
        else:
            med = "- (optimum <= 0)"
        goal = statistics.median(r["goal"][-1] for r in rs)
        half = sum(r["goal"][-1] >= 0.5 for r in rs)

        def d_of(role: str, rs: list[dict[str, Any]] = rs) -> str:
            values = [r["d"][role] for r in rs if role in r["d"]]
            return f"{statistics.median(values):.2g}" if values else "-"

        lines.append(
            f"| {name} | {label} | {method} | {med} | {goal:.3f} | {half}/{len(rs)} "
            f"| {d_of(first)} / {d_of(second)} | {share_of(rs, first)} / {share_of(rs, second)} |"
        )
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """``slip-goal.png``: P(goal) at the horizon per seed, each table's rows and methods;
    ``slip-d.png``: d of the first role against the second, paper's judgement and E-1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    colours = {m: f"C{i}" for i, m in enumerate(("none", *METHODS))}
    fig, axes = plt.subplots(1, len(TABLE_NAMES), figsize=(17, 3.6), sharey=True)
    groups = grouped(rows)
    for ax, name in zip(axes, TABLE_NAMES, strict=True):
        labels = [row.label for row in TABLES[name].rows]
        for (table, label, method), rs in groups.items():
            if table != name:
                continue
            x = labels.index(label) + 0.15 * (("none", *METHODS).index(method) - 2)
            ax.scatter([x] * len(rs), [r["goal"][-1] for r in rs], s=8, alpha=0.6,
                       color=colours[method], label=method)  # fmt: skip
        ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=6)
        ax.set_title(f"{name} ({TABLES[name].world})", fontsize=9)
    axes[0].set_ylabel("P(goal) at the horizon")
    handles, names = axes[1].get_legend_handles_labels()
    unique = dict(zip(names, handles, strict=True))
    axes[-1].legend(unique.values(), unique.keys(), fontsize=7, loc="upper right")
    fig.tight_layout()
    written = [out / "slip-goal.png"]
    fig.savefig(written[0], dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(TABLE_NAMES), figsize=(17, 3.6), sharey=True)
    for ax, name in zip(axes, TABLE_NAMES, strict=True):
        first, second = TABLES[name].role_names
        for method, marker in (("paper", "o"), ("E-1", "x")):
            pairs = [
                (r["d"][first], r["d"][second])
                for r in rows
                if r["table"] == name and r["method"] == method and len(r["d"]) == 2
            ]
            if not pairs:
                continue
            xs, ys = ([max(v, 1e-12) for v in side] for side in zip(*pairs, strict=True))
            ax.scatter(xs, ys, s=10, alpha=0.6, marker=marker, color=colours[method], label=method)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.plot([1e-12, 1], [1e-12, 1], color="grey", lw=0.6, ls="--")
        ax.set_xlabel(f"d {first}", fontsize=8)
        ax.set_title(f"{name}: rows with both keys", fontsize=9)
    axes[0].set_ylabel("d of the second role")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    written.append(out / "slip-d.png")
    fig.savefig(written[1], dpi=110)
    plt.close(fig)
    return written


def main() -> int:
    """Run the study (or print the table of a records file with --report)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slip", type=float, default=0.1, help="slip probability (0.1)")
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 (default 20)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, help="write the rows here (gzip-compressed JSON)")
    parser.add_argument("--report", type=Path, help="print the table of this file and stop")
    parser.add_argument("--plots", type=Path, help="with --report: write the plots here")
    args = parser.parse_args()
    if args.report is not None:
        rows = store.read_records(args.report)["rows"]
        print(markdown(rows))
        for path in plot(rows, args.plots) if args.plots is not None else []:
            print(f"wrote {path}", file=sys.stderr)
        return 0
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs(args.slip, args.seeds)))
    store.write_study(args.out, "examples/slip.py", time.perf_counter() - start, rows)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
