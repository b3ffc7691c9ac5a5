"""The audit's trials on the user's own Gymnasium environment: :func:`env_trials`.

:func:`env_trials` is a :data:`subgoal_rl.audit.trials.Trials` function, the contract the audit
takes in place of its grid-world runner: each request becomes one
:func:`subgoal_rl.gym.learn_env.learn_env` trial (the tabulated path by default, bit for bit
the adapter's result), every episode reset with the request's seed, with the shortest
episode found from that reset so that the trials without a subgoal can stop at the first
optimal greedy episode, as on a grid world. With ``optimal_length=None`` (a stochastic
environment, where no shortest episode means anything) every trial runs to its last episode
instead, as the baseline study's stochastic problems do.

The trials run in this process by default. With ``workers`` > 1 they run in worker
processes, and the environment (or its id), the detectors and the state key are sent to them
by pickling: module-level functions and the declarative detectors of
:mod:`subgoal_rl.gym.detectors` pickle, lambdas do not (a one-line error says so).
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from functools import partial
from typing import Literal

from subgoal_rl.audit.trials import ArrayOutcome, TrialOutcome, TrialRequest, Trials
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import Detector, Env, StateKey
from subgoal_rl.gym.learn_env import ROUTES, Route, learn_env, make_env
from subgoal_rl.gym.tabulate import DEFAULT_MAX_STATES

Optimum = int | Literal["shortest"] | None
"""The shortest episode length: known, ``"shortest"`` (found per trial), or None (unknown)."""


@dataclass(frozen=True)
class EnvTask:
    """Everything but the request that an audit trial on an environment needs.

    Attributes:
        env: the environment, or its registered id (then made afresh for each trial).
        detectors: a detector per subgoal name (names not in a trial's graph are ignored).
        state_key: ``(obs, env) -> x``, or None for a Discrete observation space.
        actions: the env actions to learn over (None: all of a Discrete space).
        optimal_length: see :data:`Optimum`.
        path: ``"auto"``, ``"tabulated"`` or ``"adapter"``
            (:func:`~subgoal_rl.gym.learn_env.learn_env`).
        max_states: the tabulated path's cap on states (x, mask).
    """

    env: Env | str
    detectors: Mapping[str, Detector]
    state_key: StateKey | None = None
    actions: tuple[int, ...] | None = None
    optimal_length: Optimum = "shortest"
    path: Route = "auto"
    max_states: int = DEFAULT_MAX_STATES


def run_env_request(task: EnvTask, request: TrialRequest) -> ArrayOutcome:
    """One audit trial on the task's environment (every reset with the request's seed).

    Args:
        task: the environment and how to learn on it.
        request: the trial (graph text and parameters).

    Returns:
        The trial's outcome (its d history, verdict counts and walks).

    Raises:
        ParameterError: invalid parameters, an unknown env id, or an env that cannot be
            tabulated on the tabulated path (the tabulator's one line).
        GraphError: a subgoal without a detector.
    """
    graph = SubgoalGraph.parse(request.subgoals)
    config = request.config
    if task.optimal_length is None:  # no optimum: every trial runs to its last episode
        config = replace(config, episodes=config.checked(graph).max_episodes)
    env = make_env(task.env)
    try:
        trial = learn_env(
            env,
            graph,
            task.detectors,
            config,
            state_key=task.state_key,
            actions=task.actions,
            optimal_length=task.optimal_length,
            path=task.path,
            max_states=task.max_states,
        )
    finally:
        if isinstance(task.env, str):
            env.close()
    return ArrayOutcome.of(trial.result)


def check_picklable(task: EnvTask) -> None:
    """Check that a task can be sent to worker processes.

    Raises:
        ParameterError: the environment, a detector or the state key does not pickle.
    """
    try:
        pickle.dumps(task)
    except (pickle.PicklingError, AttributeError, TypeError) as err:
        raise ParameterError(
            "to run the trials in worker processes the env (or its id), the detectors and "
            f"the state key must pickle, and these do not ({err}); use module-level functions "
            "and the detectors of subgoal_rl.gym.detectors, a registered id, or workers=1"
        ) from None


def env_trials(
    task: EnvTask,
    *,
    workers: int | None = 1,
    progress: Callable[[int, int], None] | None = None,
) -> Trials:
    """The audit's trials function of an environment (see the module's text).

    Args:
        task: the environment and how to learn on it.
        workers: worker processes (1, the default: in this process; None: every core).
        progress: called with (finished, total) after each trial.

    Returns:
        The function running a batch of requests, outcomes in request order.

    Raises:
        ParameterError: fewer than one worker, an unknown path, or (with workers other than
            1) a task that does not pickle.
    """
    if workers is not None and workers < 1:
        raise ParameterError(f"workers must be at least 1, got {workers}")
    if task.path not in ROUTES:
        raise ParameterError(f"path must be one of {list(ROUTES)}, got {task.path!r}")
    if workers != 1:
        check_picklable(task)

    def run(requests: Sequence[TrialRequest]) -> Sequence[TrialOutcome]:
        one = partial(run_env_request, task)
        out: list[TrialOutcome] = []
        if workers == 1 or len(requests) <= 1:
            for request in requests:
                out.append(one(request))
                _tell(progress, len(out), len(requests))
            return out
        with ProcessPoolExecutor(workers) as pool:
            for outcome in pool.map(one, requests):
                out.append(outcome)
                _tell(progress, len(out), len(requests))
        return out

    return run


def _tell(progress: Callable[[int, int], None] | None, done: int, total: int) -> None:
    """Report progress, if asked for."""
    if progress is not None:
        progress(done, total)
