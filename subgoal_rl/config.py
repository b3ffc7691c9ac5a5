"""The parameters of one trial: :class:`LearnConfig` as given, :class:`TrialConfig` as checked.

A user writes a :class:`LearnConfig` (the paper's defaults, optional fields allowed);
:meth:`LearnConfig.checked` validates it against the subgoal graph once, at the boundary, and
returns a :class:`TrialConfig`, which has no optional field. The engines take only the
checked type, and the control mode is decoded in one place (its properties).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from subgoal_rl import validate
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph

Control = Literal["on", "off", "c-only", "d-only"]
Selector = Literal["softmax", "epsilon-greedy"]
CONTROLS: tuple[Control, ...] = ("on", "off", "c-only", "d-only")
SELECTORS: tuple[Selector, ...] = ("softmax", "epsilon-greedy")


@dataclass(frozen=True)
class LearnConfig:
    """The parameters of one trial (defaults: the paper's, Section 3.1).

    ``episodes`` episodes are run; if ``max_episodes`` is larger, learning goes on past
    ``episodes`` until the greedy path is optimal or ``max_episodes`` is reached.
    ``delta=None`` takes :func:`default_delta` of the graph; ``max_episodes=None`` means
    ``episodes``.
    """

    episodes: int = 1000
    seed: int = 0
    alpha: float = 0.05
    gamma: float = 0.9
    temperature: float = 0.1
    beta: float = 0.99
    delta: tuple[float, ...] | None = None
    max_steps: int = 200
    control: Control = "on"
    selector: Selector = "softmax"
    epsilon: float = 0.1
    max_episodes: int | None = None

    def checked(self, graph: SubgoalGraph) -> TrialConfig:
        """Validate every parameter for ``graph`` and fill in delta and max_episodes.

        Raises:
            ParameterError: a parameter outside its domain, or delta of the wrong length.
        """
        episodes = validate.positive_int("episodes", self.episodes, at_most=validate.MAX_COUNT)
        max_episodes = (
            episodes
            if self.max_episodes is None
            else validate.positive_int(
                "max_episodes", self.max_episodes, at_most=validate.MAX_COUNT
            )
        )
        if max_episodes < episodes:
            raise ParameterError(f"max_episodes ({max_episodes}) must be >= episodes ({episodes})")
        seed = validate.seed(self.seed)
        if not isinstance(self.control, str) or self.control not in CONTROLS:
            raise ParameterError(
                f"control must be one of {CONTROLS}, got {validate.shown(self.control)}"
            )
        if not isinstance(self.selector, str) or self.selector not in SELECTORS:
            raise ParameterError(
                f"selector must be one of {SELECTORS}, got {validate.shown(self.selector)}"
            )
        delta = default_delta(graph) if self.delta is None else self.delta
        return TrialConfig(
            episodes=episodes,
            seed=seed,
            alpha=validate.alpha(self.alpha),
            gamma=validate.gamma(self.gamma),
            temperature=validate.temperature(self.temperature),
            beta=validate.beta(self.beta),
            delta=validate.deltas(delta, graph.n),
            max_steps=validate.positive_int(
                "max_steps", self.max_steps, at_most=validate.MAX_COUNT
            ),
            control=self.control,
            selector=self.selector,
            epsilon=validate.in_interval(
                "epsilon", self.epsilon, 0.0, 1.0, low_open=False, high_open=False
            ),
            max_episodes=max_episodes,
        )


@dataclass(frozen=True)
class TrialConfig:
    """A :class:`LearnConfig` validated for one graph: every field set, every value in domain.

    Made by :meth:`LearnConfig.checked`; ``delta`` has one rate per subgoal and
    ``max_episodes >= episodes``.
    """

    episodes: int
    seed: int
    alpha: float
    gamma: float
    temperature: float
    beta: float
    delta: tuple[float, ...]
    max_steps: int
    control: Control
    selector: Selector
    epsilon: float
    max_episodes: int

    @property
    def update_c(self) -> bool:
        """Whether the control applies Eq. (11) (not in the "d only" ablation)."""
        return self.control in ("on", "c-only")

    @property
    def update_d(self) -> bool:
        """Whether the control applies Eq. (16) (not in the "c only" ablation)."""
        return self.control in ("on", "d-only")

    @property
    def controlled(self) -> bool:
        """Whether the control runs at all: it updates c or d (control is not "off")."""
        return self.update_c or self.update_d

    def checked(self, graph: SubgoalGraph) -> TrialConfig:
        """This config, after checking that it was made for a graph of ``graph.n`` subgoals.

        Raises:
            ParameterError: ``delta`` has not one rate per subgoal of ``graph``.
        """
        validate.deltas(self.delta, graph.n)
        return self


def default_delta(graph: SubgoalGraph) -> tuple[float, ...]:
    """The paper's delta_i (interpretation I-9): 0.01 halved once per subgoal downstream in series.

    0.01 for a subgoal with no downstream subgoal (single, parallel, or last in series) and
    0.01 * 0.5^k for one whose longest downstream chain has k subgoals (0.005 for the upstream
    subgoal of two in series, as in Sections 3.1-3.3).
    """
    depth: dict[int, int] = {}
    for i in graph.update_order():
        depth[i] = max((depth[j] + 1 for j in graph.downstream(i)), default=0)
    return tuple(0.01 * 0.5 ** depth[i] for i in range(graph.n))
