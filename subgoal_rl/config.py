"""The parameters of one trial: :class:`LearnConfig` as given, :class:`TrialConfig` as checked.

A user writes a :class:`LearnConfig` (the paper's defaults, optional fields allowed);
:meth:`LearnConfig.checked` validates it against the subgoal graph once, at the boundary, and
returns a :class:`TrialConfig`, which has no optional field. The engines take only the
checked type, and the control mode is decoded in one place (its properties).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from subgoal_rl import validate
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds.slip import slip_probability

Control = Literal["on", "off", "c-only", "d-only"]
Selector = Literal["softmax", "epsilon-greedy"]
CONTROLS: tuple[Control, ...] = ("on", "off", "c-only", "d-only")
SELECTORS: tuple[Selector, ...] = ("softmax", "epsilon-greedy")
Judgement = Literal["paper", "goal", "informed", "moved"]
JUDGEMENTS: tuple[Judgement, ...] = ("paper", "goal", "informed", "moved")
EXTENSIONS: dict[str, Judgement] = {"E-1": "goal", "E-1-informed": "informed", "E-1-moved": "moved"}
"""The learner extensions (``spec/extensions.md``) and the judgement of the control each selects.

"E-1" judges against the goal table Q_F (the precondition, the verdicts and d° on Q~^F_i);
"E-1-informed" and "E-1-moved" are the rejected candidates, kept to be run beside it: (9) on
Q~^F_i with the verdicts on Q~_i, and (9) relative to the initial value.
"""
OMIT_WHEN_DEFAULT = {"omit_when_default": True}
"""Field metadata: leave the field out of JSON when it has its default (see ``records``)."""


@dataclass(frozen=True)
class LearnConfig:
    """The parameters of one trial (defaults: the paper's, Section 3.1).

    ``episodes`` episodes are run; if ``max_episodes`` is larger, learning goes on past
    ``episodes`` until the greedy path is optimal or ``max_episodes`` is reached.
    ``delta=None`` takes :func:`default_delta` of the graph; ``max_episodes=None`` means
    ``episodes``. ``extensions`` and ``slip`` go beyond the paper (``spec/extensions.md``): the
    learner extensions by name (E-1), and the slip probability of extension E-2 (0: the
    paper's deterministic moves).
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
    extensions: tuple[str, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    slip: float = field(default=0.0, metadata=OMIT_WHEN_DEFAULT)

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
            extensions=checked_extensions(self.extensions),
            slip=slip_probability(self.slip, "slip"),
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
    extensions: tuple[str, ...]
    slip: float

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

    @property
    def judgement(self) -> Judgement:
        """How the control judges a subgoal: "paper" (Eqs. (9)-(15)) unless E-1 is on."""
        return EXTENSIONS[self.extensions[0]] if self.extensions else "paper"

    @property
    def learns_goal(self) -> bool:
        """Whether the trial learns Q_F, the goal table of extension E-1."""
        return self.judgement in ("goal", "informed")

    def checked(self, graph: SubgoalGraph) -> TrialConfig:
        """This config, after checking that it was made for a graph of ``graph.n`` subgoals.

        Raises:
            ParameterError: ``delta`` has not one rate per subgoal of ``graph``.
        """
        validate.deltas(self.delta, graph.n)
        return self


def checked_extensions(extensions: object) -> tuple[str, ...]:
    """The extensions of a config, checked: known names, at most one of them, as a tuple.

    Raises:
        ParameterError: not a tuple or list of names of :data:`EXTENSIONS`, or two of them.
    """
    if isinstance(extensions, str) or not isinstance(extensions, tuple | list):
        raise ParameterError(
            f"extensions must be a tuple of names, got {validate.shown(extensions)}"
        )
    for name in extensions:
        if not isinstance(name, str) or name not in EXTENSIONS:
            raise ParameterError(
                f"extensions must be among {tuple(EXTENSIONS)}, got {validate.shown(name)}"
            )
    if len(extensions) > 1:
        raise ParameterError(
            f"extensions can hold one E-1 variant only, got {validate.shown(tuple(extensions))}"
        )
    return tuple(extensions)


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
