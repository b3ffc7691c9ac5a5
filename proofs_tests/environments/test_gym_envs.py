"""The built-in worlds as Gymnasium environments (issue 6, item 1).

Checks: every registered id passes Gymnasium's ``check_env``; the environment's transitions,
rewards, terminations and ``info`` are the dynamics tables'; the registered ids truncate at
200 steps; both render modes draw the state; registration is idempotent and the core package
does not import Gymnasium.
"""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.errors import ParameterError
from subgoal_rl.gym import ENV_IDS, MAX_EPISODE_STEPS, GridWorldEnv, register_envs
from subgoal_rl.gym.envs import ansi_frame, rgb_frame
from subgoal_rl.worlds import BUILTIN, load_world

from ..conftest import budget

WORLDS = {world: load_world(world) for world in BUILTIN}


@pytest.mark.parametrize("world", BUILTIN)
def test_check_env_passes_for_every_registered_world(world: str) -> None:
    env = gymnasium.make(ENV_IDS[world])
    assert env.spec is not None and env.spec.max_episode_steps == MAX_EPISODE_STEPS
    check_env(env.unwrapped)
    env.close()


def test_every_builtin_world_has_one_id_in_the_namespace() -> None:
    assert set(ENV_IDS) == set(BUILTIN)
    assert all(i.startswith("subgoal_rl/") and i.endswith("-v0") for i in ENV_IDS.values())
    assert register_envs() == tuple(ENV_IDS[w] for w in BUILTIN)
    assert all(i in gymnasium.registry for i in ENV_IDS.values())


@budget(0.5)
@given(
    world=st.sampled_from(BUILTIN),
    actions=st.lists(st.integers(0, 3), min_size=1, max_size=120),
)
def test_steps_follow_the_dynamics_tables(world: str, actions: list[int]) -> None:
    dyn = WORLDS[world]
    env = GridWorldEnv(dyn)
    s, info = env.reset(seed=0)
    assert s == dyn.start and info["keys"] == () and info["events"] == ()
    for a in actions:
        s2, reward, terminated, truncated, info = env.step(a)
        assert s2 == dyn.next_state[s, a]
        assert reward == dyn.reward[s, a]
        assert terminated == dyn.terminal[s, a] and not truncated
        x, y, keys = dyn.decode(s2)
        assert info["position"] == (x, y) and info["keys"] == tuple(sorted(keys))
        k = int(dyn.picked[s, a])
        assert info["picked"] == k and info["events"] == ((f"key{k}",) if k else ())
        assert env.observation_space.contains(s2)
        s = s2
        if terminated:
            break


@pytest.mark.parametrize("world", ["gw2", "gw1"])
def test_registered_id_truncates_at_200_steps(world: str) -> None:
    env = gymnasium.make(ENV_IDS[world])
    env.reset(seed=1)
    dyn = WORLDS[world]
    assert not dyn.terminal[dyn.start].any()
    flags = [env.step((0, 2)[t % 2])[2:4] for t in range(MAX_EPISODE_STEPS)]
    assert flags[-1] == (False, True)
    assert all(f == (False, False) for f in flags[:-1])


def test_ansi_render_shows_agent_and_keys_held() -> None:
    env = gymnasium.make(ENV_IDS["gw2"], render_mode="ansi")
    env.reset()
    dyn = WORLDS["gw2"]
    text = env.render()
    assert isinstance(text, str)
    assert text.count("@") == 1 and text.endswith("keys held: none\n")
    sx, sy = dyn.grid.start
    assert text.splitlines()[sy][sx] == "@"
    kx, ky = dyn.grid.keys[1]
    s = dyn.state_index(kx, ky, frozenset({1}))
    frame = ansi_frame(dyn, s)
    assert frame.splitlines()[ky][kx] == "@" and frame.endswith("keys held: 1\n")
    assert "1" not in "".join(frame.splitlines()[:-1])


def test_rgb_render_draws_the_agent_where_it_is() -> None:
    env = gymnasium.make(ENV_IDS["gw3"], render_mode="rgb_array")
    env.reset()
    dyn = WORLDS["gw3"]
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.shape == (dyn.grid.height * 16, dyn.grid.width * 16, 3)
    sx, sy = dyn.grid.start
    assert tuple(frame[sy * 16 + 8, sx * 16 + 8]) == (220, 30, 30)
    moved = next(a for a in range(4) if dyn.next_state[dyn.start, a] != dyn.start)
    env.step(moved)
    after = env.render()
    assert isinstance(after, np.ndarray)
    assert tuple(after[sy * 16 + 8, sx * 16 + 8]) != (220, 30, 30)
    assert not np.array_equal(rgb_frame(dyn, dyn.start), after)


def test_invalid_render_mode_and_action_are_rejected() -> None:
    with pytest.raises(ParameterError, match=r"^render_mode must "):
        GridWorldEnv("gw2", render_mode="human")
    env = GridWorldEnv("gw2")
    env.reset()
    with pytest.raises(ParameterError, match=r"^action must "):
        env.step(4)


def _python(code: str) -> str:
    out = subprocess.run(
        [sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, check=True
    )
    return out.stdout


def test_core_runs_without_gymnasium_and_dask() -> None:
    code = (
        "import sys\n"
        "sys.modules.update(gymnasium=None, minigrid=None, dask=None, distributed=None)\n"
        "import subgoal_rl, subgoal_rl.learner, subgoal_rl.engine\n"
        "import subgoal_rl.experiments.sweep\n"
        "from subgoal_rl.graph import SubgoalGraph\n"
        "from subgoal_rl.worlds import load_world\n"
        "r = subgoal_rl.learner.run_trial(load_world('gw2'), SubgoalGraph.parse('key1 -> F'),\n"
        "    subgoal_rl.learner.LearnConfig(episodes=3))\n"
        "print(r.episodes)\n"
    )
    assert int(_python(code)) == 3


def test_make_works_after_importing_the_gym_package_or_with_the_module_prefix() -> None:
    prefix = (
        "import gymnasium\nprint(gymnasium.make('subgoal_rl.gym:subgoal_rl/GW2X-v0').reset()[0])\n"
    )
    package = (
        "import gymnasium, subgoal_rl.gym\nprint(gymnasium.make('subgoal_rl/GW3-v0').reset()[0])\n"
    )
    assert int(_python(prefix)) == WORLDS["gw2x"].start
    assert int(_python(package)) == WORLDS["gw3"].start

