"""Extensions E-2 and E-3 on an environment that is stochastic by itself: FrozenLake 8x8.

Gymnasium's ``FrozenLake-v1`` 8x8, slippery (problem ``frozenlake8`` of the baseline study:
holes end an episode as a truncation, the seed is given once), with a correct subgoal
``east`` and a wrong one ``southwest``. For each method (none, naive, shaping, the paper's
controlled method; E-1 is the paper's method here bit for bit, since the only reward is the
goal's) and subgoal structure, seeds 0..N-1, it runs the adapter for 1000 and for 3000
episodes and reports the exact expected discounted return of the greedy policy
(:mod:`subgoal_rl.gym.evaluation`) as a fraction of the optimal one, d after the horizon, the
verdict counts with the harm share of E-3 and the share rule's finding per seed:

    python examples/frozenlake.py --seeds 20 --jobs 2 --out docs/extensions/frozenlake.json.gz
    python examples/frozenlake.py --report docs/extensions/frozenlake.json.gz
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from subgoal_rl.audit.rule import Thresholds, shared_harm
from subgoal_rl.config import LearnConfig
from subgoal_rl.extensions import harm_share
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import action_list, learn, ordered_detectors
from subgoal_rl.gym.evaluation import greedy_return, optimal_return
from subgoal_rl.gym.problems import PROBLEMS
from subgoal_rl.trials import store

PROBLEM = "frozenlake8"
GAMMA = 0.9
CHECKPOINTS = (1000, 3000)
METHODS = ("naive", "shaping", "controlled")


def one(job: tuple[str, str, int]) -> dict[str, Any]:
    """One (method, structure, seed): the return fractions at the checkpoints, d, counts."""
    method, structure, seed = job
    spec = PROBLEMS[PROBLEM]()
    text = "none" if structure == "none" else spec.structures[structure]
    graph = SubgoalGraph.parse(text)
    detectors = {name: spec.detectors[name] for name in graph.subgoals}
    returns, result, best = [], None, 0.0
    for episodes in CHECKPOINTS:
        env = spec.make_env()
        config = LearnConfig(
            seed=seed, episodes=episodes, control="off" if method == "naive" else "on"
        )
        result = learn(env, graph, detectors, config, shaping=method == "shaping")
        table = env.unwrapped.P  # type: ignore[attr-defined]
        shaped = method == "shaping"
        value = greedy_return(
            table,
            0,
            result,
            ordered_detectors(graph, detectors),
            action_list(env, None),
            GAMMA,
            shaping=shaped,
        )
        best = best or optimal_return(table, 0, GAMMA)
        returns.append(value / best)
        env.close()
    assert result is not None
    names = graph.subgoals if method != "shaping" else ()
    return {
        "method": method, "structure": structure, "seed": seed, "returns": returns,
        "d": {n: float(result.d[-1, i]) for i, n in enumerate(names)},
        "verdicts": {n: result.verdicts[i].tolist() for i, n in enumerate(names)},
    }  # fmt: skip


def jobs(seeds: int) -> list[tuple[str, str, int]]:
    """Every run: no subgoals once per seed, then each method and structure."""
    structures = tuple(PROBLEMS[PROBLEM]().structures)
    out = [("none", "none", s) for s in range(seeds)]
    return out + [(m, st, s) for m in METHODS for st in structures for s in range(seeds)]


def markdown(rows: list[dict[str, Any]]) -> str:
    """One line per (method, structure): returns, d, harm shares and share findings."""
    spec = PROBLEMS[PROBLEM]()
    rule = Thresholds(evidence="share").checked()
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["method"], r["structure"]), []).append(r)
    lines = [
        "| method | subgoals | return / optimal after 1000 / 3000 (median) | runs at >= 1/2 of "
        "the optimum at 3000 | subgoal | median d | median harm share | seeds harmful (share) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (method, structure), rs in groups.items():
        med = " / ".join(f"{statistics.median(r['returns'][k] for r in rs):.3f}" for k in range(2))
        half = f"{sum(r['returns'][1] >= 0.5 for r in rs)}/{len(rs)}"
        text = "none" if structure == "none" else spec.structures[structure]
        names = list(rs[0]["d"]) or ["-"]
        for name in names:
            if name == "-":
                lines.append(f"| {method} | `{text}` | {med} | {half} | - | - | - | - |")
                continue
            shares = [harm_share(*r["verdicts"][name]) for r in rs]
            known = [x for x in shares if x is not None]
            harmful = sum(shared_harm(x, rule) for x in shares)
            role = f"{name} (wrong)" if name in spec.wrong else name
            share = f"{statistics.median(known):.3f}" if known else "-"
            lines.append(
                f"| {method} | `{text}` | {med} | {half} | {role} "
                f"| {statistics.median(r['d'][name] for r in rs):.2g} | {share} "
                f"| {harmful}/{len(rs)} |"
            )
    return "\n".join(lines)


def main() -> int:
    """Run the study (or print the table of a records file with --report)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 (default 20)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, help="write the rows here (gzip-compressed JSON)")
    parser.add_argument("--report", type=Path, help="print the table of this file and stop")
    args = parser.parse_args()
    if args.report is not None:
        print(markdown(store.read_records(args.report)["rows"]))
        return 0
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs(args.seeds)))
    store.write_study(args.out, "examples/frozenlake.py", time.perf_counter() - start, rows)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
