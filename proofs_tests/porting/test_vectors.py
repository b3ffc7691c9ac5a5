"""The test vectors: fresh, complete, well-formed, and encoded so that every float round-trips.

Checks: the committed ``spec/vectors`` equal what the reference generates now (a stale file
fails); the counts of docs/porting.md and the section of docs/errors.md on the errors of spec
0.4.0 / 0.5.0 are generated from them (:mod:`proofs_tests.tools.vector_docs`);
every function of :mod:`subgoal_rl.equations` and every interpretation I-1..I-16 has
cases; manifests name real spec files, equations and error kinds; the JSON encoding
(``{"float"}``, ``{"u64"}``, ``{"runs"}``) is exact for every binary64 value.
"""

from __future__ import annotations

import inspect
import itertools
import json
import math
import re
import struct
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import SPEC_VERSION, cli
from subgoal_rl import equations as eq
from subgoal_rl.conformance import cases, codec, generate
from subgoal_rl.conformance.codec import U64, CodecError, Runs

from ..conftest import REPO, budget
from ..tools import COMMAND
from ..tools.vector_docs import (
    ERRORS,
    PORTING,
    VECTORS,
    VECTORS_OF_0_5_0,
    committed_records,
    errors_text,
    porting_text,
)

SPEC_FILES = {
    "notation", "learning", "composite", "judgement", "coefficients", "order", "numerics",
    "randomness", "worlds", "learner", "protocol", "interpretations", "extensions",
}  # fmt: skip
ERROR_KINDS = {"ParameterError", "ArrayError", "GraphError", "MapError", "CodecError"}


@pytest.fixture(scope="module")
def built() -> dict[str, str]:
    """The vector files as the reference generates them now (in memory)."""
    return generate.build()


@pytest.fixture(scope="module")
def records(built: dict[str, str]) -> list[dict[str, Any]]:
    """Every generated case."""
    return [case for suite in cases.SUITES for case in json.loads(built[f"{suite}.json"])["cases"]]


@pytest.mark.slow
def test_committed_vectors_are_not_stale(built: dict[str, str]) -> None:
    stale = generate.stale(VECTORS, built)
    assert not stale, f"stale vectors {stale}: run `subgoal-rl vectors generate` and commit"


def test_generation_is_deterministic() -> None:
    subset = [case for case in cases.all_cases() if case.suite in ("equations", "control")]
    first = generate.build(subset)
    assert generate.build(subset) == first
    stored = json.loads(first["equations.json"])["cases"]
    assert [r["manifest"]["case"] for r in stored] == [c.full_name for c in cases.equation_cases()]
    assert first["equations.json"].count("\n") == len(stored) + 5  # one case a line


def test_vector_files_are_modest(built: dict[str, str]) -> None:
    assert sum(len(text) for text in built.values()) < 3_000_000


def test_every_equation_function_has_cases(records: list[dict[str, Any]]) -> None:
    public = {
        name
        for name, obj in inspect.getmembers(eq, inspect.isfunction)
        if obj.__module__ == eq.__name__ and not name.startswith("_")
    }
    covered = {r["manifest"]["function"] for r in records if r["manifest"]["suite"] == "equations"}
    assert public <= covered, f"functions without vectors: {sorted(public - covered)}"


def test_every_function_has_outputs_and_every_validating_one_errors(
    records: list[dict[str, Any]],
) -> None:
    outputs = {r["manifest"]["function"] for r in records if "output" in r}
    errors = {r["manifest"]["function"] for r in records if "error" in r}
    assert outputs == set(cases.FUNCTIONS)
    unchecked = {"flush_to_zero"}
    assert set(cases.FUNCTIONS) - unchecked - {"greedy_rollout"} <= errors


def test_every_interpretation_is_exercised(records: list[dict[str, Any]]) -> None:
    used = {i for r in records for i in r["manifest"]["interpretations"]}
    assert used == {f"I-{k}" for k in range(1, 17)} | {"E-I1", "E-I2"}
    paper = {i for r in records if r["manifest"]["suite"] != "extensions"
             for i in r["manifest"]["interpretations"]}  # fmt: skip
    assert paper == {f"I-{k}" for k in range(1, 17)}


def test_the_extensions_suite_holds_e1(records: list[dict[str, Any]]) -> None:
    """E-1's cases: the three functions of (E-1.2)-(E-1.4), control steps under every
    judgement, trials under every extension with Q_F in the tables, and none elsewhere
    (E-2's ``slipped_action``, ``outcome_draw`` and slip trials, and E-3's ``harm_share``, are
    in this suite too)."""
    ext = [r for r in records if r["manifest"]["suite"] == "extensions"]
    assert {r["manifest"]["function"] for r in ext} == {
        "goal_q_tilde", "informed_preconditions_hold", "moved_preconditions_hold",
        "control_step", "trial", "slipped_action", "outcome_draw", "harm_share",
    }  # fmt: skip
    steps = [codec.decode(r["input"]) for r in ext if r["manifest"]["function"] == "control_step"]
    assert {s["judgement"] for s in steps} >= {"paper", "goal", "informed", "moved"}
    assert all({"judgement", "q_f_s"} <= set(s) for s in steps)
    trials = {r["manifest"]["case"]: r for r in ext if r["manifest"]["function"] == "trial"}
    named = {tuple(codec.decode(r["input"]).get("extensions") or ()) for r in trials.values()}
    assert {("E-1",), ("E-1-informed",), ("E-1-moved",)} <= named
    assert "q_f" in trials["trial.e1_bumps"]["output"]
    assert "q_f" not in trials["trial.moved_bumps"]["output"]
    others = [r for r in records if r["manifest"]["suite"] != "extensions"]
    extra = {"judgement", "q_f_s", "extensions", "slip", "verdicts"}
    assert not [r for r in others if extra & set(r["input"])]
    paper_of = codec.decode(trials["trial.e1_bumps"]["input"])
    paper = codec.decode(generate.vector(cases.Case("trial", "x", {**paper_of, "extensions": []},
                                                    "the paper"))["output"])  # fmt: skip
    e1 = codec.decode(trials["trial.e1_bumps"]["output"])
    assert paper["d"] != e1["d"]  # E-1's verdicts differ from the paper's on this trial


def test_the_extensions_suite_holds_e3(records: list[dict[str, Any]]) -> None:
    """E-3's cases: (E-3.1) with null for a subgoal never judged, and trials with
    ``verdicts`` whose counts are those of the reference's TrialResult, zero without control."""
    by_name = {r["manifest"]["case"]: r for r in records}
    never = by_name["harm_share.never_judged"]
    assert never["manifest"]["suite"] == "extensions" and never["output"] is None
    assert codec.decode(by_name["harm_share.quarter"]["output"]) == 0.25
    counted = [
        r
        for r in records
        if r["manifest"]["function"] == "trial" and r["input"].get("verdicts") is True
    ]
    assert len(counted) >= 5 and all("verdicts" in r["output"] for r in counted)
    off = codec.decode(by_name["trial.verdicts_control_off"]["output"])["verdicts"]
    assert off == [[0, 0], [0, 0]]
    (r2, h2), (r1, h1) = codec.decode(by_name["trial.verdicts_gw2_wrong_first"]["output"])[
        "verdicts"
    ]
    assert r2 > 0 and h2 > 0 and r1 + h1 > 0  # key2 judged both ways, key1 judged
    d_only = codec.decode(by_name["trial.verdicts_d_only"]["output"])["verdicts"]
    assert all(r > 0 for r, _ in d_only)  # redundant verdicts counted, c never updated


def test_the_extensions_suite_holds_e2(records: list[dict[str, Any]]) -> None:
    """E-2's cases: (E-2.1) for every action on both sides of both thresholds, the tiny and
    the large p, every invalid argument; slip trials with their tables, of which slip 0
    (and -0.0) are the paper's trial bit for bit and a tiny positive slip is not (it draws)."""
    by_name = {r["manifest"]["case"]: r for r in records}
    slipped = [r for r in records if r["manifest"]["function"] == "slipped_action"]
    inputs = [codec.decode(r["input"]) for r in slipped if "output" in r]
    assert {i["action"] for i in inputs} == {0, 1, 2, 3}
    outputs = {r["output"] for r in slipped if "output" in r}
    assert outputs == {0, 1, 2, 3}
    for r in slipped:
        if "output" in r:
            i = codec.decode(r["input"])
            assert r["output"] != (i["action"] + 2) % 4  # never the opposite action
    assert {"ParameterError"} == {r["error"] for r in slipped if "error" in r}
    assert {"p", "action", "u"} <= {
        r["manifest"]["case"].split(".")[1].split("_")[0] for r in slipped if "error" in r
    }
    paper = by_name["trial.series"]
    for name in ("trial.slip_zero_is_the_paper", "trial.slip_negative_zero"):
        assert by_name[name]["output"] == paper["output"], name
        assert {**codec.decode(by_name[name]["input"]), "slip": 0.0} == {
            **codec.decode(paper["input"]),
            "slip": 0.0,
        }
    assert by_name["trial.slip_tiny_draws"]["output"] != paper["output"]
    assert by_name["trial.slip_series"]["output"] != paper["output"]
    assert "q_f" in by_name["trial.slip_e1"]["output"]
    assert by_name["slipped_action.tiny_p_above_2_54"]["output"] != 2  # p < 2^-53 slips here


def test_every_variant_has_catching_cases(records: list[dict[str, Any]]) -> None:
    for variant in cases.VARIANTS:
        assert any(variant in r["manifest"]["catches"] for r in records), variant


def _anchors(path: Path) -> set[str]:
    """The GitHub anchors of a markdown file's headings ("### Eq. (15)" -> "eq-15")."""
    headings = re.findall(r"^#+ (.+)$", path.read_text(encoding="utf-8"), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


def _section_exists(link: str) -> bool:
    file, _, anchor = link.partition("#")
    path = REPO / file
    return (
        Path(file).stem in SPEC_FILES
        and path.is_file()
        and (not anchor or anchor in _anchors(path))
    )


def test_anchor_slugs() -> None:
    assert _anchors(REPO / "spec" / "coefficients.md") >= {"eq-15", "eq-16"}
    assert not _section_exists("spec/coefficients.md#eq-99")
    assert not _section_exists("spec/nonexistent.md")


def test_manifests_are_well_formed(records: list[dict[str, Any]]) -> None:
    names = [r["manifest"]["case"] for r in records]
    assert len(names) == len(set(names))
    for r in records:
        m = r["manifest"]
        assert set(r) in ({"manifest", "input", "output"}, {"manifest", "input", "error"})
        assert m["spec_version"] == SPEC_VERSION
        assert m["function"] in cases.FUNCTIONS and m["case"].startswith(m["function"] + ".")
        assert m["spec"] and all(_section_exists(link) for link in m["spec"]), m["spec"]
        assert all(e.startswith(("(", "Fig.")) for e in m["equations"])
        assert set(m["catches"]) <= set(cases.VARIANTS)
        assert m["description"]
        if "error" in r:
            assert r["error"] in ERROR_KINDS
            assert r["error"] in m["description"], m["case"]


def test_edge_cases_are_present(records: list[dict[str, Any]]) -> None:
    by_name = {r["manifest"]["case"]: r for r in records}
    inf = {"float": "inf"}
    assert by_name["d_circ.empty_conflict"]["output"] == inf
    assert by_name["d_circ.c_zero"]["output"] == inf
    assert by_name["reduce_c.below_smallest_normal"]["output"] == {"float": "0.0"}
    assert by_name["reduce_c.lands_on_smallest_normal"]["output"] == {
        "float": repr(eq.SMALLEST_NORMAL)
    }
    assert by_name["downstream_greedy_action.tie"]["output"] == 1
    assert by_name["is_harmful.negative_q_i"]["output"] is False
    assert by_name["control_step.initial_zeros"]["output"]["decisions"][0]["verdict"] == (
        "preconditions_failed"
    )
    flush = codec.decode(by_name["trial.long_flush"]["output"])
    assert flush["c"][-1] == [0.0] and flush["c"][-200][0] > 0.0


def test_reciprocal_case_differs_in_the_last_bit(records: list[dict[str, Any]]) -> None:
    record = next(r for r in records if r["manifest"]["case"] == "d_circ.reciprocal_differs")
    inp = codec.decode(record["input"])
    m = eq.d_circ(inp["q_i"], inp["q_tilde_i"], 1.0)
    assert m / inp["c_i"] != (1.0 / inp["c_i"]) * m


def test_trials_cover_every_builtin_world(records: list[dict[str, Any]]) -> None:
    from subgoal_rl.worlds.maps import BUILTIN, load_map

    maps = {tuple(r["input"]["map"]) for r in records if r["manifest"]["function"] == "trial"}
    for world in BUILTIN:
        assert tuple(load_map(world).text.splitlines()) in maps, world


def test_cli_generate_and_check(tmp_path: Path, built: dict[str, str],
                                monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    monkeypatch.setattr(generate, "build", lambda: built)
    assert cli.main(["vectors", "check", "--dir", str(tmp_path)]) == 1
    assert cli.main(["vectors", "generate", "--out", str(tmp_path)]) == 0
    assert cli.main(["vectors", "check", "--dir", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == set(built)
    (tmp_path / "rng.json").write_text("{}", encoding="utf-8")
    assert cli.main(["vectors", "check", "--dir", str(tmp_path)]) == 1


# --- the encoding -----------------------------------------------------------------------------


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


@given(st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
def test_every_float_round_trips(x: float) -> None:
    back = codec.decode(json.loads(json.dumps(codec.encode(x))))
    assert _bits(back) == _bits(x) or (math.isnan(x) and math.isnan(back))


@given(st.integers(min_value=0, max_value=2**64 - 1))
def test_u64_round_trips(z: int) -> None:
    assert codec.decode(json.loads(json.dumps(codec.encode(U64(z))))) == U64(z)


values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**53), 2**53) | st.floats(allow_nan=False)
    | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=4),
    max_leaves=12,
)  # fmt: skip


@budget(0.25)
@given(st.lists(values, max_size=30))
def test_runs_expand_to_the_list(items: list[Any]) -> None:
    encoded = codec.encode(Runs(tuple(items)))
    runs = encoded["runs"]
    assert sum(count for _, count in runs) == len(items)
    assert all(a[0] != b[0] for a, b in itertools.pairwise(runs))  # maximal runs
    assert codec.encode(codec.decode(encoded)) == codec.encode(items)


@pytest.mark.parametrize(
    "bad",
    [{"float": 0.5}, {"float": "0x1p-1"}, {"float": "1_0"}, {"float": "Infinity"},
     {"u64": "-1"}, {"u64": str(2**64)}, {"u64": 5}, {"runs": [[1, 0]]}, {"runs": [[1]]},
     {"runs": 3}],
)  # fmt: skip
def test_malformed_tags_are_refused(bad: dict[str, Any]) -> None:
    with pytest.raises(CodecError):
        codec.decode(bad)


def test_encode_refuses_what_json_cannot_carry() -> None:
    with pytest.raises(CodecError):
        codec.encode(2**60)
    with pytest.raises(CodecError):
        codec.encode(U64(2**64))
    with pytest.raises(CodecError):
        codec.encode(object())
    assert codec.encode(-0.0) == {"float": "-0.0"}
    assert codec.encode(math.nan) == {"float": "nan"}


def test_the_vectors_ship_in_the_package() -> None:
    """The vector files live in the package and pyproject.toml makes them package data."""
    import tomllib

    assert generate.VECTORS_DIR.parent == Path(generate.__file__).resolve().parent
    assert VECTORS.resolve() == generate.VECTORS_DIR
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    data = pyproject["tool"]["setuptools"]["package-data"]["subgoal_rl"]
    assert "conformance/vectors/*.json" in data
    assert not list((REPO / "spec" / "vectors").glob("*.json"))  # one place only


# --- the docs generated from the vectors ---------------------------------------------------------


def test_porting_counts_are_the_vectors() -> None:
    """docs/porting.md's case counts and its number of wrong readings are generated."""
    text = PORTING.read_text(encoding="utf-8")
    assert porting_text(text, committed_records()) == text, (
        f"docs/porting.md is stale: run `{COMMAND}`"
    )


def test_errors_of_0_5_0_are_the_vectors() -> None:
    """docs/errors.md's section on the vectors' errors is generated, and names every case of
    :data:`VECTORS_OF_0_5_0`, each an error case."""
    records = committed_records()
    errors = {r["manifest"]["case"] for r in records if "error" in r}
    assert set(VECTORS_OF_0_5_0) <= errors
    text = ERRORS.read_text(encoding="utf-8")
    assert errors_text(text, records) == text, (
        f"docs/errors.md is stale: run `{COMMAND}`"
    )
