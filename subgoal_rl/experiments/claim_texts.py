"""The paper's claims as data: each quoted verbatim with its section, and how it is tested.

The thresholds of the tests are constants here, and every operationalisation names them, so
that a change of either is a visible change of this file (``proofs_tests/studies/test_claims.py``
pins both). The quotes are from the chapter's text (Sections 2, 3.1-3.3).
"""

from __future__ import annotations

from dataclasses import dataclass

SPEEDUP = 10.0
"""C1: "more than ten times faster"."""

RATIO_BOUND = 1e5
"""C5: "Each ratio in the table is larger than 10^5"."""

IMPRACTICAL_FACTOR = 10.0
"""C3: a run is impractically long when its first optimal episode is more than this many times
the mean first optimal episode without subgoals in the same table."""

ABLATION_NOT_FOUND = (4, 5)
"""C9: the optimal path is not found in at least 4 of every 5 runs of each structure."""

C_ZERO = 1e-2
"""C8: c_i has tended to zero when it is below this after the last episode."""

D_LARGE = 1e-2
"""C11: d_i "remains large": its mean after learning is at least this."""

D_ZERO = 1e-3
"""C11: d_i "decreases to zero": its mean after learning is at most this."""

DECAY_LEVEL = 0.5
"""C12: a subgoal has decayed once c_i d_i is at most this (half its initial 1.0)."""

SIMILAR_SEEDS = (4, 5)
"""C10, "similar results": in each row with both keys, the coefficient still controlled must
order the two keys as with both controlled in at least 4 of every 5 seeds."""


@dataclass(frozen=True)
class ClaimText:
    """One claim of the paper and how it is tested here.

    Attributes:
        id: C1, C2, ...
        section: where the paper says it (and the table it rests on).
        quote: the paper's sentence(s), verbatim (formulas in plain text).
        operationalisation: the test, in one sentence, with its thresholds.
    """

    id: str
    section: str
    quote: str
    operationalisation: str


CLAIM_TEXTS: tuple[ClaimText, ...] = (
    ClaimText(
        "C1",
        "3.1 / Table 1",
        "The table indicates that consideration of the correct subgoals makes the learning more "
        "than ten times faster in this small environment",
        f"on gw1, mean episodes without subgoals / mean episodes with them exceeds {SPEEDUP:g}, "
        "both to the first arrival and to the first optimal path",
    ),
    ClaimText(
        "C2",
        "3.2 / Tables 2-4",
        "With the exact subgoal information given, the agent can reach the goal and find the "
        "optimal path faster than the case without considering any subgoal.",
        "in each of Tables 2, 3 and 4, the correct row's mean first arrival and mean first "
        "optimal episode are both below the none row's",
    ),
    ClaimText(
        "C3",
        "3.2, 3.3 / Tables 2-5",
        "However, the agent can find the optimal path anyway [...] However, the wrong subgoals "
        "do not cause critically harmful effect such as impractically long delay and inability "
        "of finding the goal at all thanks to the proposed mechanism of subgoal control.",
        "every run of the four rows with a wrong (Tables 2-4) or less-preferable (Table 5) "
        "subgoal reaches the goal and finds the optimal path, each within "
        f"{IMPRACTICAL_FACTOR:g} times the mean first optimal episode of its table's none row",
    ),
    ClaimText(
        "C4",
        "3.2 / Table 2",
        "When a wrong subgoal is provided in place of / in addition to the correct subgoal, the "
        "learning is delayed.",
        "each of Table 2's four rows with the wrong key has a larger mean first arrival and a "
        "larger mean first optimal episode than the correct row",
    ),
    ClaimText(
        "C5",
        "3.2 / Table 2",
        "Each ratio in the table is larger than 10^5.",
        f"in each of Table 2's three rows with both keys, the mean of the per-seed ratios "
        f"d_correct / d_wrong after the horizon exceeds {RATIO_BOUND:.0e}",
    ),
    ClaimText(
        "C6",
        "3.2, 3.3 / Tables 2, 4",
        "Thus the coefficients d_i surely reflect whether their associated subgoals are harmful "
        "or not. [...] Here the coefficients d_i for the wrong subgoals are smaller than those "
        "for the correct subgoals.",
        "in each row of Tables 2 and 4 with both keys, the mean d_wrong after the horizon is "
        "below the mean d_correct",
    ),
    ClaimText(
        "C7",
        "3.3 / Table 3",
        "Therefore the wrong subgoal information in this grid world is wrong but not harmful; it "
        "is even helpful in accelerating the learning as shown in Table 3. Also, since it is not "
        "harmful, coefficients d_i corresponding to the wrong subgoals remain large after the "
        "learning.",
        "on gw2x the wrong row's mean first arrival and mean first optimal episode are below the "
        "none row's, and its mean d_wrong after the horizon is more than ten times the same "
        "row's on gw2",
    ),
    ClaimText(
        "C8",
        "2 (after Fig. 3)",
        "All of coefficients c_i eventually tend to zero as the learning progresses",
        f"every c_i of every run of Tables 2-5 is below {C_ZERO:.0e} after the last episode run",
    ),
    ClaimText(
        "C9",
        "3.2 (ablation)",
        "However, in other four cases where a wrong subgoal is given, the optimal path has not "
        "been found within 200000 episodes except for just one run in the five runs.",
        "with c = d = 1, in each of the four rows with the wrong key the optimal path is not "
        f"found within 200000 episodes in at least {ABLATION_NOT_FOUND[0]} of every "
        f"{ABLATION_NOT_FOUND[1]} runs",
    ),
    ClaimText(
        "C10",
        "3.2 (ablation)",
        "When either c_i or d_i is fixed to 1.0 and the other is updated in the course of "
        "learning, similar results to those derived by updating both coefficients are obtained, "
        "but the learning is delayed when wrong subgoal information is provided.",
        "with only c or only d controlled: every run of the five rows that finds the optimal "
        "path with both controlled finds it too, and in each row with both keys the "
        "coefficient still controlled (d with d only, c with c only), after the last episode "
        "run, is smaller for the same key as with both controlled (by the row's means) in at "
        f"least {SIMILAR_SEEDS[0]} of every {SIMILAR_SEEDS[1]} seeds (similar: the same outcome "
        "and the same separation of the keys); and the mean first optimal episode of the four "
        "wrong-key rows is at least that with both controlled (delayed)",
    ),
    ClaimText(
        "C11",
        "2 (after Fig. 3)",
        "d_i remains large if its corresponding subgoal is not harmful while d_i associated with "
        "a harmful subgoal decreases to zero.",
        f"after the last episode run, the mean d_i is at least {D_LARGE:.0e} for every subgoal "
        "the paper calls not harmful (the correct keys of Tables 1-4, the wrong key of Table 3) "
        f"and at most {D_ZERO:.0e} for every harmful one (the wrong keys of Tables 2 and 4), "
        "row by row",
    ),
    ClaimText(
        "C12",
        "3.2 / Table 2",
        "In this grid world, the correct key 1 is located closer to the start cell than the "
        "wrong key 2 is, and therefore the correct subgoal decays faster and the wrong subgoal "
        "survives longer, which causes more delay in the learning.",
        f"in each row of Table 2 with both keys, the median over seeds of the first episode "
        f"after which c_i d_i <= {DECAY_LEVEL:g} is earlier for the correct key than for the "
        "wrong key",
    ),
    ClaimText(
        "C13",
        "3.2 / Table 2",
        "Finding the optimal path naturally takes more episodes than finding any path to the "
        "goal. The difference between them is large in the cases where wrong subgoal "
        "information is provided.",
        "in Table 2, the mean (first optimal - first arrival) of each of the four wrong-key rows "
        "is larger than those of the none and the correct rows",
    ),
    ClaimText(
        "C14",
        "3.3 / Table 3",
        "So, without subgoals, the learning takes more episodes, and introduction of subgoals "
        "is more significant than before as shown in Table 3.",
        "the none row's mean first arrival and mean first optimal episode are larger on gw2x "
        "than on gw2, and the speed-up none / correct (mean first optimal) is larger on gw2x",
    ),
    ClaimText(
        "C15",
        "3.3 / Table 4",
        "So, this wrong subgoal has worse effect on the learning speed as shown in Table 4.",
        "the slow-down wrong / none (means) is larger on gw3 than on gw2, both to the first "
        "arrival and to the first optimal path",
    ),
    ClaimText(
        "C16",
        "3.3 / Table 5",
        "Introduction of subgoal(s) makes the goal achievement faster, but in some subgoal "
        "settings, finding the optimal path is slow.",
        "each of Table 5's five subgoal rows has a smaller mean first arrival than the none row",
    ),
    ClaimText(
        "C17",
        "3.3 / Table 5",
        "The subgoal structure 'near and far subgoals in parallel' is the exact one, but this "
        "gives the worst performance in finding the optimal path in the table.",
        "the parallel row has the largest mean first optimal episode of Table 5's six rows",
    ),
)

TEXTS: dict[str, ClaimText] = {c.id: c for c in CLAIM_TEXTS}
"""The claim texts by id."""
