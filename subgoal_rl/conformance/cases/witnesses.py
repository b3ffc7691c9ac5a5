"""Inputs found by a short deterministic search: numbers on which two readings differ.

Where a case needs numbers on which two readings of a rule differ in the last bit, these
searches find them from a fixed seed, so that the cases are the same on every run.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import Any

import numpy as np

from subgoal_rl import equations as eq


def search(predicate: Callable[[random.Random], Any | None], seed: int) -> Any:
    """The first non-None value of ``predicate`` over a seeded random stream."""
    rnd = random.Random(seed)
    for _ in range(100_000):
        found = predicate(rnd)
        if found is not None:
            return found
    raise RuntimeError("no case found")  # pragma: no cover - the searches succeed quickly


def q_learning_order(rnd: random.Random) -> dict[str, Any] | None:
    """A case where q + alpha*(target - q) != (1 - alpha)*q + alpha*target."""
    q_sa, reward = rnd.uniform(-1, 1), rnd.choice((0.0, 1.0, -1.0))
    q_next = [rnd.uniform(-1, 1) for _ in range(4)]
    target = reward + 0.9 * max(q_next)
    if q_sa + 0.05 * (target - q_sa) == (1 - 0.05) * q_sa + 0.05 * target:
        return None
    return {"q_sa": q_sa, "reward": reward, "q_next": q_next, "alpha": 0.05, "gamma": 0.9}


def product_order(rnd: random.Random) -> dict[str, Any] | None:
    """A composite case where (c*d)*q_i != c*(d*q_i) and the sum order matters."""
    q = [rnd.uniform(-1, 1) for _ in range(4)]
    q_sub = [[rnd.uniform(-1, 1) for _ in range(4)] for _ in range(3)]
    c = [rnd.uniform(0, 1) for _ in range(3)]
    d = [rnd.uniform(0, 1) for _ in range(3)]
    ok = any(
        (c[i] * d[i]) * q_sub[i][a] != c[i] * (d[i] * q_sub[i][a])
        for i in range(3)
        for a in range(4)
    )
    reverse = list(q)
    for i in (2, 1, 0):
        reverse = [v + (c[i] * d[i]) * q_sub[i][a] for a, v in enumerate(reverse)]
    forward = eq.composite_q(np.array(q), np.array(q_sub), np.array(c), np.array(d)).tolist()
    return {"q": q, "q_sub": q_sub, "c": c, "d": d} if ok and reverse != forward else None


def update_d_order(rnd: random.Random) -> dict[str, Any] | None:
    """A case where (1 - delta)*d + delta*d_circ != d - delta*(d - d_circ)."""
    d, dc = rnd.uniform(0.5, 1), rnd.uniform(0, 0.5)
    if (1 - 0.01) * d + 0.01 * dc == d - 0.01 * (d - dc):
        return None
    return {"d_i": d, "d_circ_i": dc, "delta_i": 0.01}


def reciprocal_c(q_i: list[float], q_tilde_i: list[float]) -> float:
    """The first c = 0.99^k for which m / c and (1/c) * m differ in the last bit."""
    m = eq.d_circ(np.array(q_i), np.array(q_tilde_i), 1.0)
    for k in range(1, 1000):
        c = 0.99**k
        if m / c != (1.0 / c) * m:
            return c
    raise RuntimeError("no such c")  # pragma: no cover
