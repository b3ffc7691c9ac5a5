"""E-3, the harm share (``spec/extensions.md``), and the audit's ``evidence="share"``.

Checks, each named by the equation or claim:
- (E-3.1): h_i = H_i / (R_i + H_i), None when never judged, and its input checks;
- the verdict counts of a trial are the control step's decisions counted (a recount by a
  wrapped control step), at most one per subgoal and learning step, zero without control;
  the compiled engine and the adapter count the same (``test_fast.assert_identical`` and
  ``test_gym_adapter.assert_same_trial`` compare them);
- the rule with ``evidence="share"``: harmful iff the share reaches the threshold, whatever d
  and the leave-one-out test; otherwise the leave-one-out test decides helpful or redundant;
- the audit carries the shares, refuses the share evidence without counts, and round-trips;
- the cache keeps the counts, checks them, and a cache of the old layout is not read.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import extensions as ext
from subgoal_rl import loop
from subgoal_rl.audit import ArrayOutcome, AuditReport, Thresholds, TrialOutcome, TrialRequest
from subgoal_rl.audit import audit as run_audit
from subgoal_rl.audit.rule import (
    SeedEvidence,
    helps,
    judged_harmful,
    seed_finding,
    shared_harm,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.control import ControlResult, Verdict, control_step
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import run_trial
from subgoal_rl.trials import store
from subgoal_rl.trials.jobs import Job, Summary
from subgoal_rl.worlds import load_world

from ..conftest import budget
from ..strategies import TrialCase, trial_cases

SHARE = Thresholds(evidence="share")
counts = st.integers(0, 2**40)


# --- (E-3.1) ----------------------------------------------------------------------------------


@given(counts, counts)
def test_harm_share_is_the_fraction_of_harmful_verdicts(r: int, h: int) -> None:
    """Eq. (E-3.1): H / (R + H) in [0, 1], one division; None iff the subgoal was never judged."""
    share = ext.harm_share(r, h)
    if r + h == 0:
        assert share is None
    else:
        assert share == h / (r + h) and 0.0 <= share <= 1.0
        assert (share == 0.0) == (h == 0) and (share == 1.0) == (r == 0)


@pytest.mark.parametrize("bad", [-1, 1.0, True, "3", None])
def test_harm_share_refuses_what_is_not_a_count(bad: Any) -> None:
    with pytest.raises(ParameterError, match=r"^redundant must be an integer >= 0"):
        ext.harm_share(bad, 1)
    with pytest.raises(ParameterError, match=r"^harmful must be an integer >= 0"):
        ext.harm_share(1, bad)


# --- the counts of a trial ----------------------------------------------------------------------


def _recount(case: TrialCase, monkeypatch: pytest.MonkeyPatch) -> tuple[Any, np.ndarray]:
    """Run the reference trial with a control step that counts its own decisions."""
    seen = np.zeros((case.graph.n, 2), dtype=np.int64)

    def counting(*args: Any, **kwargs: Any) -> ControlResult:
        result = control_step(*args, **kwargs)
        for decision in result.decisions:
            if decision.verdict is Verdict.REDUNDANT:
                seen[decision.subgoal, 0] += 1
            elif decision.verdict is Verdict.HARMFUL:
                seen[decision.subgoal, 1] += 1
        return result

    with monkeypatch.context() as m:
        m.setattr(loop, "control_step", counting)
        result = run_trial(case.dynamics, case.graph, case.config)
    return result, seen


@budget(0.3)
@given(trial_cases(max_episodes=20, max_steps=40))
def test_the_counts_are_the_control_steps_decisions(case: TrialCase) -> None:
    """E-3: R_i and H_i count the verdicts (10) and (12) of every control step of the trial;
    a failed precondition (9) counts in neither, so R_i + H_i <= the learning steps."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        result, seen = _recount(case, monkeypatch)
    assert result.verdicts.dtype == np.int64 and result.verdicts.shape == (case.graph.n, 2)
    assert result.verdicts.tolist() == seen.tolist()
    assert (result.verdicts.sum(axis=1) <= result.steps).all()
    if case.config.control == "off":
        assert not result.verdicts.any()


@pytest.mark.slow
def test_the_counts_on_gw2_separate_the_keys() -> None:
    """E-3 on Table 2's `key2 -> key1 -> F`, seed 0, 300 episodes: both keys are judged, and
    the wrong key2 is judged harmful in a larger share of its judgements than key1."""
    result = run_trial(
        load_world("gw2"), SubgoalGraph.parse("key2 -> key1 -> F"), LearnConfig(episodes=300)
    )
    (r2, h2), (r1, h1) = result.verdicts.tolist()
    assert min(r2, h2, r1, h1) > 0
    share2, share1 = ext.harm_share(r2, h2), ext.harm_share(r1, h1)
    assert share2 is not None and share1 is not None and share2 > share1


# --- the rule with evidence="share" ---------------------------------------------------------


@st.composite
def share_evidence(draw: st.DrawFn) -> SeedEvidence:
    horizon = draw(st.integers(1, 500))
    optimal = st.one_of(st.none(), st.integers(1, horizon))
    return SeedEvidence(
        d=draw(st.floats(0.0, 1.0)),
        d_others=tuple(draw(st.lists(st.floats(0.0, 1.0), max_size=3))),
        with_optimal=draw(optimal),
        without_optimal=draw(optimal),
        horizon=horizon,
        harm_share=draw(st.one_of(st.none(), st.floats(0.0, 1.0))),
    )


@given(share_evidence(), st.floats(0.0, 1.0))
def test_the_share_rule_reads_the_share_and_never_d(evidence: SeedEvidence, d: float) -> None:
    """docs/audit.md, the harm share: harmful iff share >= 1/3 (the default), whatever d, the
    other d_j and the leave-one-out test; otherwise the leave-one-out test decides."""
    finding = seed_finding(evidence, SHARE)
    assert finding == seed_finding(replace(evidence, d=d, d_others=()), SHARE)
    share = evidence.harm_share
    harmful = share is not None and share >= 1 / 3
    assert (finding == "harmful") == harmful == judged_harmful(evidence, SHARE)
    if not harmful:
        delays = helps(evidence.with_optimal, evidence.without_optimal, evidence.horizon)
        assert finding == ("helpful" if delays else "redundant-but-harmless")


@given(st.floats(0.0, 1.0, exclude_min=True), st.floats(0.0, 1.0))
def test_the_share_threshold_is_inclusive(threshold: float, share: float) -> None:
    rule = Thresholds(evidence="share", share=threshold).checked()
    assert shared_harm(share, rule) == (share >= threshold)
    assert shared_harm(threshold, rule) and not shared_harm(None, rule)


@given(share_evidence())
def test_the_d_rule_ignores_the_share(evidence: SeedEvidence) -> None:
    """With the evidence d (the paper's rule) the share changes no finding."""
    rule = Thresholds(evidence="d")
    assert seed_finding(evidence, rule) == seed_finding(replace(evidence, harm_share=None), rule)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"evidence": "shares"}, "evidence must be one of combined, d, share"),
        ({"evidence": "share", "share": 0.0}, "share"),
        ({"evidence": "share", "share": 1.5}, "share"),
    ],
)
def test_share_thresholds_are_checked(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        Thresholds(**kwargs).checked()


def test_the_default_thresholds_write_no_share_fields() -> None:
    """An audit with the default rule writes the JSON it wrote before E-3."""
    from subgoal_rl import records

    assert set(records.to_json(Thresholds())) == {"decayed", "soft", "gap"}
    assert records.to_json(SHARE)["evidence"] == "share"


# --- the audit --------------------------------------------------------------------------------

HORIZON = 30
SEEDS = 4
COUNTS = {"h": (60, 40), "g": (90, 10), "r": (100, 0)}
"""Constructed counts: h judged harmful in 40 % of its judgements, g in 10 %, r never."""


def _constructed(with_counts: bool) -> Any:
    def trials(requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
        out: list[TrialOutcome] = []
        for req in requests:
            names = SubgoalGraph.parse(req.subgoals).subgoals
            optimal = 15 if "g" not in names else 10  # removing g delays learning, h and r not
            rows = 1 if req.until_optimal else req.config.episodes
            d = np.full((rows, len(names)), 0.5)
            tally = np.array([COUNTS[n] for n in names], dtype=np.int64).reshape(-1, 2)
            out.append(ArrayOutcome(optimal, optimal, d, tally if with_counts else None))
        return out

    return trials


def test_audit_with_the_share_evidence_on_constructed_counts() -> None:
    report = run_audit(
        "constructed",
        "h -> F; g -> F; r -> F",
        SEEDS,
        HORIZON,
        trials=_constructed(True),
        thresholds=SHARE,
    )
    assert report.findings() == {"h": "harmful", "g": "helpful", "r": "redundant-but-harmless"}
    h, g, r = report.subgoal_audits
    assert h.harm_share == (0.4,) * SEEDS and r.harm_share == (0.0,) * SEEDS
    assert g.harm_share == (0.1,) * SEEDS and g.labels == ("helpful",) * SEEDS
    assert h.judged == (100,) * SEEDS
    back = AuditReport.from_json(json.loads(json.dumps(report.to_json(), allow_nan=False)))
    assert back == report
    paper = run_audit(
        "constructed",
        "h -> F; g -> F; r -> F",
        SEEDS,
        HORIZON,
        trials=_constructed(True),
        thresholds=Thresholds(evidence="d"),
    )
    assert paper.findings()["h"] == "redundant-but-harmless"  # d = 0.5 has not decayed
    combined = run_audit(
        "constructed", "h -> F; g -> F; r -> F", SEEDS, HORIZON, trials=_constructed(True)
    )
    assert combined.findings()["h"] == "harmful"  # no walks to tell: the share decides


def test_audit_without_counts_keeps_no_shares_and_refuses_the_share_evidence() -> None:
    report = run_audit("constructed", "h -> F", SEEDS, HORIZON, trials=_constructed(False))
    assert report.subgoal_audits[0].harm_share == ()
    assert "harm_share" not in report.to_json()["subgoal_audits"][0]
    with pytest.raises(ParameterError, match="verdict counts"):
        run_audit(
            "constructed", "h -> F", SEEDS, HORIZON, trials=_constructed(False), thresholds=SHARE
        )


@pytest.mark.parametrize("tally", [np.ones((1, 3), dtype=np.int64), np.array([[1, -1]])])
def test_audit_refuses_counts_of_the_wrong_shape_or_sign(tally: np.ndarray) -> None:
    def bad(requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
        return [ArrayOutcome(1, 1, np.ones((HORIZON, 1)), tally) for _ in requests]

    with pytest.raises(ParameterError, match="pairs of counts"):
        run_audit("constructed", "a -> F", [0], HORIZON, trials=bad)


def test_audit_on_gw2_with_the_share_evidence() -> None:
    """Table 2, `key2 -> key1 -> F`, 3 seeds of 300 episodes: key2 harmful, key1 not."""
    report = run_audit("gw2", "key2 -> key1 -> F", 3, 300, workers=1, thresholds=SHARE)
    assert report.findings()["key2"] == "harmful"
    assert report.findings()["key1"] != "harmful"


# --- the cache --------------------------------------------------------------------------------


def test_a_summary_keeps_the_counts_and_the_cache_checks_them() -> None:
    graph = SubgoalGraph.parse("key2 -> key1 -> F")
    result = run_trial(load_world("gw2"), graph, LearnConfig(episodes=20))
    summary = Summary.of(result)
    data = json.loads(json.dumps(summary.to_json()))
    assert [list(p) for p in summary.verdicts] == result.verdicts.tolist()
    assert store.check_summary(data, graph.n) == summary
    for bad in (None, [[1, 2]], [[1, 2], [3, -1]], [[1, 2], [3, 4.0]], [[1, 2], [3]]):
        with pytest.raises(ValueError, match="verdicts"):
            store.check_summary({**data, "verdicts": bad}, graph.n)


def test_the_cache_key_holds_the_summary_layout(monkeypatch: pytest.MonkeyPatch) -> None:
    """A cache written before the counts (layout 1) is recomputed, not read as damaged."""
    job = Job("gw2", "key1 -> F", LearnConfig(seed=0), "reference")
    key = store.job_key(job)
    monkeypatch.setattr(store, "SUMMARY_FORMAT", store.SUMMARY_FORMAT - 1)
    assert store.job_key(job) != key


def test_learn_prints_the_counts(capsys: pytest.CaptureFixture[str]) -> None:
    """`subgoal-rl learn`: the JSON has the counts of the trial, the summary their shares."""
    from subgoal_rl.cli import main

    args = ["learn", "--world", "gw2", "--subgoals", "key2 -> key1 -> F", "--episodes", "40"]
    assert main([*args, "--max-episodes", "40", "--engine", "reference", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    expected = run_trial(
        load_world("gw2"), SubgoalGraph.parse("key2 -> key1 -> F"), LearnConfig(episodes=40)
    )
    assert out["verdicts"] == expected.verdicts.tolist()
    assert main([*args, "--max-episodes", "40", "--engine", "reference"]) == 0
    text = capsys.readouterr().out
    (r2, h2), _ = expected.verdicts.tolist()
    assert f"key2: {r2} redundant, {h2} harmful (harm share {h2 / (r2 + h2):.3f})" in text
