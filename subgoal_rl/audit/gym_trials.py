"""The subgoal audit on a Gymnasium problem: its trials run on the tabulated path, one process each.

:func:`problem_trials` is a :data:`subgoal_rl.audit.trials.Trials` function, the contract the
audit takes in place of its grid-world runner: each request becomes one
:func:`subgoal_rl.gym.learn_env.learn_env` run on a fresh environment of the problem, reset
with the request's seed, with the optimum found by
:func:`~subgoal_rl.gym.adapter.shortest_episode`. It runs on the tabulated path (the adapter's
results bit for bit, faster), or on the adapter (``path="adapter"``, and always for a
stochastic problem or a config only the adapter runs).
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from functools import partial

from subgoal_rl.audit.trials import ArrayOutcome, TrialOutcome, TrialRequest, Trials
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import shortest_episode
from subgoal_rl.gym.learn_env import Route, learn_env
from subgoal_rl.gym.problems import PROBLEMS


def run_request(problem: str, request: TrialRequest, path: Route = "auto") -> ArrayOutcome:
    """One audit trial on a fresh environment of ``problem`` (seed = the request's seed).

    Args:
        problem: a name of :data:`~subgoal_rl.gym.problems.PROBLEMS`.
        request: the trial.
        path: ``"auto"`` (the tabulated path), ``"tabulated"`` or ``"adapter"``
            (:func:`~subgoal_rl.gym.learn_env.learn_env`); a stochastic problem runs on the
            adapter.

    Returns:
        The trial's outcome.

    Raises:
        ParameterError: an unknown problem, or invalid parameters.
        GraphError: a subgoal the problem has no detector for.
    """
    spec = PROBLEMS[problem]()
    graph = SubgoalGraph.parse(request.subgoals)
    env = spec.make_env()
    config = request.config
    try:
        seed = config.seed
        optimal = None
        if spec.stochastic:  # no optimum: every trial runs to the horizon
            config = replace(config, episodes=config.checked(graph).max_episodes)
        else:
            optimal = shortest_episode(env, seed, state_key=spec.state_key, actions=spec.actions)
        trial = learn_env(
            env,
            graph,
            spec.detectors,
            config,
            state_key=spec.state_key,
            actions=spec.actions,
            optimal_length=optimal,
            path="adapter" if spec.stochastic else path,
        )
    finally:
        env.close()
    return ArrayOutcome.of(trial.result)


def problem_trials(problem: str, workers: int | None = None, path: Route = "auto") -> Trials:
    """The audit's trials function of a Gymnasium problem of the baseline study.

    Args:
        problem: a name of :data:`~subgoal_rl.gym.problems.PROBLEMS`.
        workers: worker processes (default: all cores; 1 runs in this process).
        path: the path of the trials (:func:`run_request`).

    Returns:
        The function running a batch of requests, outcomes in request order.

    Raises:
        ParameterError: an unknown problem, or fewer than one worker.
    """
    if problem not in PROBLEMS:
        raise ParameterError(f"problem must be one of {sorted(PROBLEMS)}, got {problem!r}")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers must be at least 1, got {workers}")

    def run(requests: Sequence[TrialRequest]) -> Sequence[TrialOutcome]:
        one = partial(run_request, problem, path=path)
        if workers == 1:
            return [one(r) for r in requests]
        with ProcessPoolExecutor(workers) as pool:
            return list(pool.map(one, requests))

    return run
