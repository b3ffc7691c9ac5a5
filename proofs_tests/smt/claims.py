"""The register of claims: every property that ``spec/`` states, with its id and status.

Statuses (``spec/README.md``, "Claims"):

- ``proven``: a solver (z3 or bitwuzla) shows it for ALL inputs of the stated domain, or an
  exhaustive enumeration covers every case of a finite domain;
- ``proven for k``: proven for every size up to a bound (``bound``: actions A, subgoals n, or
  every DAG up to n subgoals), the reason for the bound in ``domain``;
- ``by construction``: the statement is the form of the encoding itself (a tautology of it):
  the solver confirms it, but it holds for any implementation the encoding could describe,
  so it adds no evidence about the arithmetic (``domain`` says why);
- ``refuted``: the check finds a counterexample (``tests`` reproduces it); the spec restates
  the claim, and the restatement is a claim of its own;
- ``checked``: samples only (hypothesis, the tests in ``tests``), with the reason no proof is
  given in ``domain``.

The spec cites each claim as ``**P-n** (status)`` next to its text; ``docs/proofs.md`` is
generated from this register and the last recorded run (``results.json``), and
``proofs_tests/proofs/test_proofs.py`` keeps the three in step.
"""

from __future__ import annotations

from dataclasses import dataclass

from proofs_tests.smt import checks as ch
from proofs_tests.smt.checks import Check

STATUSES = ("proven", "proven for k", "by construction", "refuted", "checked")


@dataclass(frozen=True)
class Claim:
    """One property of the spec.

    Attributes:
        id: ``P-n``.
        spec: the spec file that states it.
        text: the claim.
        status: one of STATUSES.
        domain: the inputs it is claimed for (and, for ``checked``, why there is no proof).
        method: how it is decided: an SMT theory (``QF_FP`` binary64, ``QF_FPBV`` binary64 with
            64-bit integers, ``QF_BV``, ``NRA`` the reals, ``QF_LIRA`` linear integer/real
            arithmetic over the exact model of ``ulps.py``), ``enumeration`` or ``hypothesis``.
        check: the decision procedure (None for ``checked``).
        bound: for ``proven for k``, the bound (``A <= 5``, ``n <= 4``, ...).
        tests: the regression test of a refuted claim, or the sampling tests of a checked one
            (``file.py::test``).
        ci: CI runs the check: it decides in a small fraction of the CI timeout
            (``proofs_tests/proofs/test_proofs.py``, ``CI_FRACTION``), so that a loaded machine
            still decides it.
        solver: the solver of the binary64 theories (z3 decides the others).
        mutants: the planted wrong encodings (``mutants.py``) that the same query refutes;
            every ``proven`` and ``proven for k`` claim names one, or says in ``unplanted``
            why it has none.
        unplanted: why a proven claim has no planted wrong encoding.
    """

    id: str
    spec: str
    text: str
    status: str
    domain: str
    method: str
    check: Check | None = None
    bound: str = ""
    tests: tuple[str, ...] = ()
    ci: bool = True
    solver: str = "bitwuzla"
    mutants: tuple[str, ...] = ()
    unplanted: str = ""

    @property
    def label(self) -> str:
        """The status as the spec writes it: ``proven for A <= 5``, ``refuted``, ..."""
        return f"proven for {self.bound}" if self.status == "proven for k" else self.status

    @property
    def expected(self) -> str:
        """What ``check`` must return: ``proven`` or ``refuted``."""
        return "refuted" if self.status == "refuted" else "proven"


FINITE = "every finite binary64 value (zeros, subnormals, normals)"
ROWS = "every pair of finite binary64 rows"
ELEMENTWISE = "; the sum is elementwise, so this holds for every A"
REAL_BEYOND = ("; beyond the bound, argued: the argument is per action, each action compared "
               "with a~*_i alone (e < m bounds e (Q_i(a) - Q_i(a~*_i)) below "
               "Q~_i(a~*_i) - Q~_i(a) for a in A_i(s) by the definition of m, and the other "
               "actions gain at most what a~*_i gains), so the bound on A is the solver's, not "
               "the claim's")
D_CIRC_BEYOND = ("; not shown beyond A = 3: a reduction to one quotient at a time needs "
                 "Q~_i(a~*_i) >= Q~_i(a) for every a, a property of the argmax fold over the "
                 "whole row, and the minimum of (15) is a second fold; neither lemma is stated")
DAG_BEYOND = ("; not shown beyond n = 5: the rules run networkx's graph algorithms on the "
              "whole graph, and a statement for every n would be a proof about those "
              "algorithms, outside the solvers; n = 6 alone has 3 781 503 DAGs")

CLAIMS: tuple[Claim, ...] = (
    # learning.md: Eqs. (3)(4)
    Claim("P-1", "learning.md", "a terminal transition (q_next = None) gives a result that "
          "does not depend on gamma", "by construction", "every finite q, r and alpha, gamma "
          "in their domains (the checked API refuses non-finite values; the query covers every "
          "binary64 value); the terminal target is r, so gamma does not occur in the term",
          "QF_FP", ch.terminal_ignores_gamma),
    Claim("P-2", "learning.md", "alpha = 1 gives the target itself", "refuted",
          "finite q, r, max Q(s', .) and result, 0 <= gamma < 1", "QF_FP",
          ch.alpha_one_gives_target,
          tests=("test_refuted.py::test_p2_alpha_one_misses_the_target",)),
    Claim("P-3", "learning.md", "Q_i stays >= 0 (never NaN): r_i in {0, 1}, Q_i(s, a) >= 0, "
          "max Q_i(s', .) >= 0 (or terminal), 0 < alpha <= 1, 0 <= gamma < 1", "proven",
          FINITE + " for Q_i(s, a), max Q_i(s', .), alpha, gamma (in four chained solver "
          "steps)", "QF_FP", ch.subgoal_values_stay_non_negative, ci=False,
          mutants=("target-bootstrap-subtracted", "step-reversed")),
    Claim("P-4", "learning.md", "repeated synchronous sweeps of (3) converge to the Q* of "
          "value iteration", "checked", "random small MDPs; a convergence rate is a statement "
          "about reals over unboundedly many sweeps, outside the bounded solver queries",
          "hypothesis",
          tests=("test_equations.py::test_synchronous_sweeps_converge_to_value_iteration",)),
    Claim("P-5", "learning.md", "Q_i of a state k steps before the subgoal tends to "
          "gamma^(k-1)", "checked", "random chains; a limit of the learning loop",
          "hypothesis",
          tests=("test_equations.py::test_subgoal_values_learn_the_discounted_virtual_return",)),
    # composite.md: Eqs. (5)(6)
    Claim("P-6", "composite.md", "n = 0 (or R_i empty): Q_A = Q (Q~_i = Q) bit for bit",
          "by construction", "every binary64 Q(s, a); the empty sum is the starting value v = "
          "Q(s, a) itself" + ELEMENTWISE, "QF_FP", ch.empty_sum_is_q),
    Claim("P-7", "composite.md", "every c_i = 0: Q_A = Q bit for bit", "refuted",
          "finite rows, finite c, d >= 0", "QF_FP", ch.zero_coefficients_give_q_bitwise,
          tests=("test_refuted.py::test_p7_zero_coefficients_turn_minus_zero_into_zero",)),
    Claim("P-8", "composite.md", "every c_i = 0, or every d_i = 0: Q_A == Q (equal as numbers; "
          "-0.0 may become +0.0)", "proven for k", "finite rows, finite c, d >= 0" + ELEMENTWISE
          + "; beyond the bound: every n by induction over the fold v = fl(v + term) of "
          "fp.weighted_sum, whose step lemmas the check proves (a zeroed term is +-0.0, adding "
          "+-0.0 keeps the number); the induction itself is argued, as for P-13",
          "QF_FP", ch.zero_coefficients_give_q, bound="n <= 4",
          mutants=("weighted-sum-forgets-d",)),
    Claim("P-9", "composite.md", "Q_A and Q~_i are linear in each c_i and each d_i (exactly, "
          "on a binary grid where binary64 is exact)", "checked", "dyadic rows; in the reals "
          "linearity is the form of (5) itself, in binary64 it fails by rounding", "hypothesis",
          tests=("test_equations.py::test_composite_and_q_tilde_are_linear_in_each_coefficient",)),
    Claim("P-10", "composite.md", "finite rows and finite coefficients c, d >= 0 never give a "
          "NaN in Q_A", "refuted", "finite rows, finite c, d >= 0", "QF_FP",
          ch.composite_never_nan,
          tests=("test_refuted.py::test_p10_overflowing_coefficients_make_a_nan",)),
    Claim("P-11", "composite.md", "with every c_i, d_i in [0, 1], finite rows never give a NaN "
          "in Q_A or Q~_i (they may overflow to +-inf)", "proven for k",
          "finite rows, c, d in [0, 1]" + ELEMENTWISE + "; beyond the bound, argued: every n "
          "by induction over the fold v = fl(v + term) of fp.weighted_sum (a term of unit "
          "coefficients and a finite Q_j(s, a) is finite, and a non-NaN value plus a finite "
          "one is not NaN; these step lemmas are not in the check, which stays in the CI "
          "set)", "QF_FP",
          ch.composite_never_nan_for_unit_coefficients, bound="n <= 4", solver="bitwuzla",
          mutants=("weighted-sum-divides",)),
    Claim("P-12", "composite.md", "|Q|, |Q_i| <= 2^1020 / (n + 1) and c_i, d_i in [0, 1] give "
          "a finite Q_A", "proven for k", "binary64 rows within the bound" + ELEMENTWISE
          + "; not shown beyond n = 4: the bound 2^1020 / (n + 1) depends on n and the "
          "partial sums gain a rounding per term, so an induction needs the invariant "
          "|v_k| <= (k + 1) B (1 + 2^-53)^k, a mixed binary64/real statement that the solvers "
          "here did not decide for (16) either (P-65)",
          "QF_FP", ch.composite_finite_for_bounded_rows, bound="n <= 4",
          solver="bitwuzla", mutants=("weighted-sum-divides",)),
    Claim("P-13", "composite.md", "Q~_i equals (5) with c_j = 0 for every j outside R_i (as "
          "numbers, or both NaN), so it reads neither Q_i, c_i, d_i nor any subgoal outside "
          "R_i", "proven", "finite rows, finite c, d >= 0, every n and R_i (by induction over the "
          "terms from three solver lemmas)" + ELEMENTWISE,
          "QF_FP", ch.q_tilde_is_the_restricted_composite, mutants=("term-forgets-c",)),
    # judgement.md: Eqs. (7)-(10), (12)
    Claim("P-14", "judgement.md", "an all-zero row, or a row with no entry > 0, fails (9)",
          "proven for k", ROWS + "; beyond the bound, argued from the form of "
          "fp.preconditions_hold (a disjunction of one comparison x > 0 per entry, each false "
          "for x <= 0): every A",
          "QF_FP", ch.non_positive_rows_fail_the_preconditions,
          bound="A <= 5", mutants=("preconditions-geq",)),
    Claim("P-15", "judgement.md", "under (9) exactly one of redundant (10) and harmful (12) "
          "holds; without (9) neither", "by construction", ROWS + " and every A: redundant and "
          "harmful are (9) with A_i(s) empty and non-empty, whatever A_i(s) is", "QF_FP",
          ch.verdicts_are_exclusive_and_exhaustive),
    Claim("P-16", "judgement.md", "when argmax Q_i is unique, (10) is a*_i = a~*_i and (12) is "
          "a*_i != a~*_i (the paper's literal tests)", "proven for k", ROWS + "; not shown "
          "beyond A = 5: A_i(s) compares every action with Q_i at a~*_i, and the lowest-index "
          "argmax is a fold whose running maximum would need its own lemma (the running best "
          "is a maximum of the prefix, ties to the lowest index) for a reduction to two "
          "actions; that lemma is not stated", "QF_FP",
          ch.verdicts_equal_the_literal_tests, bound="A <= 5", mutants=("conflict-geq",)),
    Claim("P-17", "judgement.md", "a Q_i tied between a~*_i and a lower-index action is "
          "redundant although a*_i != a~*_i (such rows exist)", "proven", "a witness",
          "QF_FP", ch.tied_argmax_is_redundant, mutants=("redundant-literal",)),
    # coefficients.md: Eq. (11)
    Claim("P-18", "coefficients.md", "(11) never increases c, never makes it negative, keeps it "
          "finite; 0.0 stays 0.0", "proven", FINITE + " c >= 0, every binary64 beta in (0, 1)",
          "QF_FP", ch.reduce_c_never_increases, ci=False, mutants=("reduce-c-divides",)),
    Claim("P-19", "coefficients.md", "beta = 0.5 from c = 1: c = 2^-k exactly, 2^-1022 is the "
          "last non-zero value and the 1023rd reduction gives 0.0", "proven",
          "k = 0 .. 1024, enumerated", "enumeration", ch.halving_flushes_after_1023,
          mutants=("code-flush-threshold-doubled",)),
    Claim("P-20", "coefficients.md", "beta = 0.99 from c = 1: 0.0 comes at the 70 485th "
          "reduction; without the flush c stalls at the subnormal 0x0.0000000000031p-1022 "
          "(about 2.4e-322)", "proven", "the one sequence, enumerated to its end", "enumeration",
          ch.flush_count_for_beta_0_99, mutants=("code-flush-threshold-doubled",)),
    # coefficients.md: Eqs. (13)(14)(15)
    Claim("P-21", "coefficients.md", "(13), reals: for every d' in [0, d°) the lowest-index "
          "argmax of c_i d' Q_i + Q~_i is a~*_i; at d' = d° a~*_i is still a maximiser; with "
          "A_i(s) empty, for every d' >= 0", "proven for k",
          "real rows, c_i > 0" + REAL_BEYOND, "NRA", ch.argmax_condition_13_below_d_circ,
          bound="A <= 4", ci=False,
          unplanted="a statement in the reals about its own real encoding of (13); no code "
          "computes it, so there is no wrong reading of the code to plant"),
    Claim("P-22", "coefficients.md", "(14), reals: it holds for every action and every d' in "
          "[0, d°]; every d' > d° violates it strictly for some action, so d° is the supremum",
          "proven for k", "real rows, c_i > 0" + REAL_BEYOND, "NRA", ch.inequality_14_supremum,
          bound="A <= 4", unplanted="a statement in the reals about its own real encoding of "
          "(14); no code computes it, so there is no wrong reading of the code to plant"),
    Claim("P-23", "coefficients.md", "d° >= 0, never NaN", "proven for k",
          ROWS + ", every finite c_i >= 0" + D_CIRC_BEYOND, "QF_FP", ch.d_circ_is_non_negative,
          bound="A <= 3", ci=False, mutants=("d-circ-divides-by-zero",)),
    Claim("P-24", "coefficients.md", "d° = +inf exactly when A_i(s) is empty, c_i == 0, every "
          "quotient over A_i(s) is +inf, or m / c_i overflows", "by construction",
          ROWS + ", every finite c_i >= 0, every A: the encoded d° is +inf in exactly these "
          "cases by the form of (15), once no quotient is NaN (P-23, which carries that part)",
          "QF_FP", ch.d_circ_is_inf_exactly_in_the_listed_cases, solver="bitwuzla"),
    Claim("P-25", "coefficients.md", "d° = 0 when a conflicting action ties with a~*_i on Q~_i",
          "refuted", ROWS + ", every finite c_i >= 0", "QF_FP", ch.d_circ_is_zero_on_a_tie,
          tests=("test_refuted.py::test_p25_a_tie_with_c_zero_gives_infinity",)),
    Claim("P-26", "coefficients.md", "with c_i > 0, a conflicting action tied with a~*_i on "
          "Q~_i gives d° == 0 (-0.0 when a~*_i has Q~_i = -0.0 and the tied action +0.0)",
          "proven for k", ROWS + ", every finite c_i > 0" + D_CIRC_BEYOND,
          "QF_FP", ch.d_circ_is_zero_on_a_tie_with_positive_c, bound="A <= 3",
          solver="bitwuzla", ci=False, mutants=("ratio-inverted",)),
    Claim("P-27", "coefficients.md", "m / c_i and m * (1 / c_i) differ (m = 5, c_i = 3)",
          "proven", "a witness, evaluated", "enumeration",
          ch.m_over_c_differs_from_m_times_reciprocal,
          unplanted="two binary64 expressions evaluated once; there is no encoding to plant"),
    Claim("P-28", "coefficients.md", "the binary64 d° is the exact supremum up to its four "
          "roundings (relative 4.01 * 2^-53), plus underflow when the ratio is subnormal",
          "checked", "random rows, exact rationals; no proof was attempted: the bound relates "
          "binary64 to real division, a mixed FP/real query (bitwuzla has no reals)",
          "hypothesis",
          tests=("test_equations.py::test_d_circ_is_the_exact_supremum_within_rounding",)),
    Claim("P-29", "coefficients.md", "a difference of finite values that overflows is "
          "recomputed exactly from halved operands, and the halved difference is finite",
          "proven", "every pair of finite binary64 values", "QF_FP",
          ch.halving_is_exact_when_a_difference_overflows, mutants=("half-is-a-third",)),
    Claim("P-30", "coefficients.md", "setting d_i to the computed d° in the binary64 composite "
          "Q~_i + c_i d_i Q_i removes the conflict (the lowest argmax is a~*_i)", "refuted",
          "finite rows, c_i >= 0, A = 2", "QF_FP", ch.d_circ_resolves_the_conflict,
          tests=("test_refuted.py::test_p30_d_circ_itself_leaves_a_tie",)),
    Claim("P-31", "coefficients.md", "setting d_i to fl(d° / 2) in the binary64 composite "
          "removes the conflict", "refuted", "finite rows, c_i >= 0, d° > 0 finite, A = 2 (the "
          "search narrowed to c_i = 1, Q~_i = [1, 1 + 2^-52], Q_i in [1/32, 1/16])",
          "QF_FP", ch.half_d_circ_resolves_the_conflict,
          tests=("test_refuted.py::test_p31_half_d_circ_can_leave_the_conflict",)),
    # coefficients.md: Eq. (16)
    Claim("P-32", "coefficients.md", "delta_i = 1: d_i := flush(d°_i) whenever d_i > d°_i",
          "proven", FINITE + " d_i >= 0, every d°_i >= 0 (+inf included)", "QF_FP",
          ch.update_d_with_delta_one, mutants=("update-d-never-moves",)),
    Claim("P-33", "coefficients.md", "(16) never increases d: 0 <= d_new <= d_i, finite",
          "proven", FINITE + " d_i >= 0, every d°_i >= 0 (+inf included), every binary64 "
          "delta_i in (0, 1]", "QF_FP", ch.update_d_never_increases,
          solver="bitwuzla", mutants=("settle-unclamped",)),
    Claim("P-34", "coefficients.md", "for d_i > d°_i, d_new >= d°_i, or d_new = 0.0 by the "
          "flush when d°_i < 2^-1022; for d_i <= d°_i, d_new = d_i", "proven",
          FINITE + " d_i >= 0, every d°_i >= 0 (+inf included), every binary64 delta_i in "
          "(0, 1]", "QF_FP", ch.update_d_stays_above_d_circ, solver="bitwuzla",
          mutants=("flush-threshold-doubled",)),
    Claim("P-35", "coefficients.md", "spec 0.1.0's unclamped (16), fl(fl(1 - delta) d) + "
          "fl(delta d°), never increases d for the paper's delta = 0.01", "refuted",
          FINITE + " d > d° >= 0", "QF_FP", ch.raw_update_stays_between(0.01),
          tests=("test_refuted.py::test_p35_the_unclamped_update_can_raise_d",),
          solver="bitwuzla", ci=False),
    *(
        Claim(f"P-{36 + k}", "coefficients.md", "the unclamped (16) stays in [d°, d] when both "
              f"products are normal, for delta = {delta} (where fl(1 - delta) + delta <= 1)",
              "proven", "every binary64 d > d° > 0 with fl(fl(1 - delta) d) and fl(delta d°) "
              "normal, every gap d - d° from one ulp up; in the exact model of ulps.py (units "
              "of ulp(d), so one model covers every exponent of d; each rounding related to "
              "its result's binade by |x - r| <= ulp / 2, a superset of round-to-nearest-even, "
              "compared with equations.update_d in test_smt_encodings.py): three pieces by "
              "where d° lies (d's binade, the one below, lower), each every combination of "
              "the roundings' cases, a z3 query in linear integer/real arithmetic. P-"
              f"{66 + k} is a second proof, over fp.update_d, for d - d° >= "
              f"fl(2^-{ch.SPLIT_GAP_BITS} d)", "QF_LIRA", ch.update_d_in_units_of_ulp(delta),
              mutants=("model-weight-off", "model-sum-rounded-up"))
        for k, delta in enumerate(ch.PAPER_DELTAS)
    ),
    *(
        Claim(f"P-{38 + k}", "coefficients.md", "the unclamped (16) stays in [d°, d] when both "
              f"products are normal, for delta = {delta}", "refuted",
              "every binary64 d > d° > 0 with fl(fl(1 - delta) d) and fl(delta d°) normal",
              "QF_FP", ch.raw_update_stays_between_for_normal_products(delta),
              tests=(f"test_refuted.py::test_p{38 + k}_the_unclamped_update_rises_on_normal_"
                     "values",))
        for k, delta in enumerate(ch.I9_DELTAS[2:])
    ),
    Claim("P-40", "coefficients.md", "repeated (16) with a fixed d° stops at a fixed point d "
          "with d - d° <= 4 ulp(d) / delta", "checked", "random d, d°, delta; a statement "
          "about unboundedly many iterations", "hypothesis",
          tests=("test_equations.py::test_repeated_update_d_converges_monotonically_to_d_circ",)),
    # order.md
    Claim("P-41", "order.md", "R_i is every subgoal reachable from I_i by one or more edges; "
          "i is never in R_i", "proven for k", "every DAG on the subgoals, enumerated "
          "(1 + 1 + 3 + 25 + 543 + 29 281 graphs; n = 6 has 3 781 503)" + DAG_BEYOND,
          "enumeration",
          ch.graph_rules_for_every_dag(5, "downstream"), bound="n <= 5",
          mutants=("downstream-direct-only",)),
    Claim("P-42", "order.md", "the update order is a permutation in which every j in R_i comes "
          "before i, it is the lowest-index rule of I-6, and it is the same for the edges "
          "listed in reverse (two listings per DAG, not every listing)", "proven for k",
          "every DAG on the subgoals, enumerated" + DAG_BEYOND, "enumeration",
          ch.graph_rules_for_every_dag(5, "order"), bound="n <= 5",
          mutants=("order-upstream-first",)),
    Claim("P-43", "order.md", "to_text keeps the edges, and a graph parsed from text reads back "
          "from its to_text with the same indices", "proven for k",
          "every DAG on the subgoals, enumerated" + DAG_BEYOND, "enumeration",
          ch.graph_rules_for_every_dag(5, "text"), bound="n <= 5",
          mutants=("to-text-last-index-first",)),
    Claim("P-44", "order.md", "each decision of a control step equals the equations evaluated "
          "on Q~_i from the coefficients the step returns", "checked", "random rows, graphs "
          "and long step sequences; the order that makes it hold is P-42", "hypothesis",
          tests=("test_control.py::test_each_decision_is_the_equations_on_the_updated_coefficients",
                 "test_control_stateful.py::TestControl")),
    Claim("P-45", "order.md", "in key1 -> key2 -> F with Q = [1, 0], Q_key1 = [0.5, 0.2], "
          "Q_key2 = [0, 2], c = d = 1, delta = (1, 1), key2 is harmful with d° = 0.5 and then "
          "key1 redundant; with the stale d_key2 = 1, key1 would be harmful", "proven",
          "the one example, evaluated", "enumeration", ch.order_matters_example,
          mutants=("order-upstream-first",)),
    # randomness.md
    Claim("P-46", "randomness.md", "after k draws the state is seed + k * 0x9E3779B97F4A7C15 "
          "mod 2^64", "by construction", "every 64-bit seed and k (the induction step): a ring "
          "identity of 64-bit words; it never calls splitmix64_next", "QF_BV",
          ch.splitmix_state_after_k_draws),
    Claim("P-47", "randomness.md", "U = (z >> 11) 2^-53 is in [0, 1) and a multiple of 2^-53, "
          "so epsilon = 0 never explores", "proven", "every 64-bit output z", "QF_FPBV",
          ch.uniform_is_in_unit_interval, mutants=("uniform-shift-10",)),
    Claim("P-48", "randomness.md", "the softmax draw is non-decreasing in the threshold "
          "fl(U tot)", "proven for k", "every binary64 threshold and weights in [0, 1] (any "
          "exp with results in [0, 1]); beyond the bound, argued from the form of the search: "
          "action a is hit when t < w_0 + .. + w_a (the running sum), and t1 <= t2 < r gives "
          "t1 < r for every r, so the hits of t2 are hits of t1 and the lowest hit (or the "
          "fallback A - 1) does not decrease, for every A", "QF_FPBV",
          ch.softmax_draw_is_monotone_in_the_threshold, bound="A <= 4",
          mutants=("pick-comparison-reversed",)),
    Claim("P-49", "randomness.md", "an action of weight 0 is drawn only by the last-action "
          "fallback", "proven for k", "every binary64 U in [0, 1) and weights in [0, 1]; beyond "
          "the bound, argued: a weight-0 action a > 0 has the running sum of a - 1 (adding "
          "+0.0 keeps a non-NaN sum), so the search stops before it, and action 0 of weight 0 "
          "is never hit by a threshold >= 0 (t < 0 fails); this holds for every A",
          "QF_FP", ch.softmax_never_draws_a_zero_weight, bound="A <= 4",
          mutants=("pick-inclusive",)),
    Claim("P-50", "randomness.md", "over a grid of U values each action is drawn with "
          "frequency w_a / tot", "checked", "random values and temperatures; a frequency is a "
          "count over 2^53 uniforms", "hypothesis",
          tests=("test_rng.py::test_softmax_draw_frequencies_are_the_boltzmann_probabilities",)),
    Claim("P-51", "randomness.md", "with max subtraction every weight is in [0, 1], the "
          "maximal action has weight exactly 1, and no finite values overflow", "checked",
          "random values; it rests on the C library's exp (exp(0) = 1, exp(x) <= 1 for "
          "x <= 0), which no solver here models", "hypothesis",
          tests=("test_rng.py::test_softmax_draw_never_overflows",)),
    Claim("P-52", "randomness.md", "the cap min(A - 1, .) of epsilon-greedy never binds: "
          "for every U < epsilon, floor(U / epsilon * A) <= A - 1", "proven for k",
          "every U of the generator, every binary64 epsilon in (0, 1]; beyond the bound, argued "
          "(A enters the rounding, so each A is its own query): U < epsilon gives "
          "fl(U / epsilon) <= 1 - 2^-53, and for an integer A <= 2^53 the product "
          "(1 - 2^-53) A is exact when A is a power of two and otherwise lies A 2^-53, more "
          "than half an ulp of A, below A, so by monotone rounding fl(fl(U / epsilon) A) < A",
          "QF_FPBV",
          ch.epsilon_cap_never_binds, bound="A <= 8", ci=False, mutants=("explore-one-more",)),
    # numerics.md
    Claim("P-53", "numerics.md", "no function emits a floating-point warning on inputs in its "
          "domain", "checked", "every test runs with warnings as errors; warnings are a "
          "property of NumPy, not of the arithmetic", "hypothesis",
          tests=("test_equations.py::test_extreme_but_finite_values_give_finite_results",)),
    Claim("P-54", "numerics.md", "action values of a learning run stay within "
          "max |r| / (1 - gamma)", "checked", "learning runs; a property of the whole loop",
          "hypothesis",
          tests=("test_learner.py::test_action_values_stay_within_the_return_bound",)),
    # learner.md
    Claim("P-55", "learner.md", "the c and d histories of a learning trial never increase",
          "checked", "learning runs; each step is P-18 and P-33, the loop as a whole is "
          "sampled", "hypothesis",
          tests=("test_learner.py::test_coefficient_histories_never_increase",)),
    Claim("P-56", "randomness.md", "the softmax draw and epsilon-greedy's explore branch always "
          "return an action in 0 .. A-1", "proven for k", "every binary64 U in [0, 1) and "
          "weights in [0, 1] (softmax, A <= 4); every U of the generator and binary64 epsilon "
          "in (0, 1] with U < epsilon (epsilon-greedy, A <= 8); the greedy branch is an argmax; "
          "beyond the bounds: the softmax search returns one of its branch indices 0 .. A - 1 "
          "by its form (argued, every A); the explore index's upper end is P-52's (argued for "
          "every A <= 2^53 there)",
          "QF_FPBV", ch.draws_return_valid_actions, bound="softmax A <= 4, explore A <= 8",
          mutants=("pick-past-the-end",)),
    Claim("P-57", "randomness.md", "the softmax draw is non-decreasing in U", "checked",
          "random values and uniforms; it follows from P-48 once fl(U tot) is non-decreasing "
          "in U (correct rounding is monotone), but bitwuzla did not decide that lemma for "
          "symbolic U and tot in 5 minutes", "hypothesis",
          tests=("test_rng.py::test_softmax_draw_is_monotone_in_u",)),
    # extensions.md: E-1
    Claim("P-58", "extensions.md", "on every map of worlds.md (r <= r_F on every transition) "
          "Q <= Q_F elementwise throughout a trial with E-1", "checked",
          "learning runs on random worlds, graphs and parameters; the induction over the reals "
          "does not carry over: its step lemma, a non-decreasing binary64 update, is refuted "
          "(P-60), and bitwuzla did not decide in 300 s even that fl(q + y) is non-decreasing "
          "in y", "hypothesis",
          tests=("test_extensions.py::test_q_at_most_q_f_on_the_paper_worlds",)),
    Claim("P-59", "extensions.md", "with Q <= Q_F elementwise, (9) on Q~_i implies (9) on "
          "Q~^F_i", "checked", "random rows with Q_F = Q + a non-negative term; it follows "
          "from the monotonicity of each rounded sum of (6), fl(v + T) <= fl(w + T) for "
          "v <= w, which bitwuzla did not decide in 300 s", "hypothesis",
          tests=("test_extensions.py::test_paper_precondition_implies_e1s_below_q_f",)),
    Claim("P-60", "extensions.md", "the binary64 update of (3)(4) is non-decreasing: finite "
          "q <= q', r <= r', max Q(s', .) <= max' give upd(q, r, max) <= upd(q', r', max'), and "
          "so does the terminal update (target r), for 0 < alpha <= 1, 0 <= gamma < 1",
          "refuted", "refuted on a sub-domain: the paper's alpha = 0.05, the terminal step into "
          "the goal (target r = r' = 1) and q < q' in [0, 1]", "QF_FP", ch.update_is_monotone,
          tests=("test_refuted_extensions.py::test_p60_the_update_is_not_monotone_in_q",)),
    Claim("P-61", "extensions.md", "on every map of worlds.md Q(s, a) = Q_F(s, a) bit for bit "
          "at every (s, a) that is not a bump, after every trial with E-1", "checked",
          "learning runs on random worlds, graphs and parameters; an induction over the steps "
          "would need the rounded update's properties that P-60 refutes or leaves open",
          "hypothesis",
          tests=("test_extensions.py::test_q_equals_q_f_off_the_bumps_on_the_paper_worlds",)),
    # extensions.md: E-3
    Claim("P-62", "extensions.md", "a trial's verdict counts R_i and H_i are the control "
          "steps' redundant and harmful decisions of subgoal i, and R_i + H_i is at most the "
          "trial's learning steps", "checked", "learning runs on random worlds, graphs and "
          "parameters, recounted by a wrapped control step", "hypothesis",
          tests=("test_harm_share.py::test_the_counts_are_the_control_steps_decisions",)),
    Claim("P-63", "extensions.md", "the harm share lies in [0, 1], is 0 iff H_i = 0 and 1 iff "
          "R_i = 0", "checked", "random counts up to 2^40 each", "hypothesis",
          tests=("test_harm_share.py::test_harm_share_is_the_fraction_of_harmful_verdicts",)),
    # coefficients.md: Eq. (16) does its job
    Claim("P-64", "coefficients.md", "(16) makes strict progress: d_i > d°_i with both products "
          "fl(fl(1 - delta_i) d_i) and fl(delta_i d°_i) normal gives d_new < d_i, for the "
          "paper's delta_i = 0.01 and 0.005", "refuted", FINITE + " d_i > d°_i >= 0 with both "
          "products normal", "QF_FP", ch.update_d_makes_strict_progress,
          tests=("test_refuted.py::test_p64_update_d_can_leave_d_where_it_is",)),
    Claim("P-65", "coefficients.md", "(16) contracts towards d°: for d_i > d°_i with both "
          "products normal, d_new - d°_i <= (1 - delta_i) (d_i - d°_i) + 4 * 2^-53 d_i in the "
          "reals (delta_i its binary64 value); so d_new < d_i whenever d_i - d°_i > "
          "4 * 2^-53 d_i / delta_i", "checked", "random binary64 d_i from every binade, d°_i "
          "a few ulps below d_i or a fraction of it, and deltas, compared in exact rationals; "
          "proven for the I-9 defaults 0.01, 0.005, 0.0025 and 0.00125 (P-70 .. P-73); for a "
          "symbolic "
          "delta_i the exact model's products delta_i d°_i are not linear, and z3 5.5.0 did not "
          "decide the mixed binary64/real query (QF_FPLRA) for delta_i = 0.01 in 600 s",
          "hypothesis", tests=("test_equations.py::test_update_d_contracts_towards_d_circ",)),
    # coefficients.md: Eq. (16)'s interval on normal values, split by the gap d - d°
    *(
        Claim(f"P-{66 + k}", "coefficients.md", "the unclamped (16) stays in [d°, d], so the "
              "clamp and the flush change nothing, when both products are normal and "
              f"d - d° >= fl(2^-{ch.SPLIT_GAP_BITS} d), for delta = {delta}", "proven",
              "every binary64 d > d° > 0 with fl(fl(1 - delta) d) and fl(delta d°) normal and "
              f"d - d° >= fl(2^-{ch.SPLIT_GAP_BITS} d), stated over fp.update_d; in "
              f"{ch.SPLIT_GAP_BITS} pieces, each a solver proof: d° < fl(d / 2), and for "
              "d° >= fl(d / 2) (where d - d° is exact, Sterbenz) d - d° >= fl(d / 4) and "
              f"d - d° in [fl(2^-k d), fl(2^-(k-1) d)) for k = 3 .. {ch.SPLIT_GAP_BITS}; they "
              "cover the domain because they compare the gap with the same computed "
              f"thresholds. P-{36 + k} proves every gap, in the exact model of ulps.py",
              "QF_FP", ch.update_d_stays_between_split(delta), ci=False,
              mutants=("update-d-moves-away",))
        for k, delta in enumerate(ch.PAPER_DELTAS)
    ),
    *(
        Claim(f"P-{68 + k}", "coefficients.md", "(16) makes strict progress, d_new < d, when "
              f"both products are normal and d - d° >= fl(2^-{ch.SPLIT_GAP_BITS} d), for "
              f"delta = {delta}", "proven",
              "every binary64 d > d° > 0 with fl(fl(1 - delta) d) and fl(delta d°) normal and "
              f"d - d° >= fl(2^-{ch.SPLIT_GAP_BITS} d), stated over fp.update_d; in the "
              f"pieces of P-{66 + k}, each a solver proof. Without the bound on the gap it is "
              "refuted (P-64: a gap of a few ulps)", "QF_FP",
              ch.update_d_stays_between_split(delta, progress=True), ci=False,
              mutants=("update-d-never-moves", "update-d-moves-away"))
        for k, delta in enumerate(ch.PAPER_DELTAS)
    ),
    *(
        Claim(f"P-{70 + k}", "coefficients.md", "(16) contracts towards d° (P-65) for "
              f"delta = {delta}: d_new - d° <= (1 - delta)(d - d°) + 4 * 2^-53 d in the reals, "
              "so d_new < d whenever d - d° > 4 * 2^-53 d / delta", "proven",
              "every binary64 d > d° > 0 with fl(fl(1 - delta) d) and fl(delta d°) normal, "
              "delta its binary64 value; in the exact model of ulps.py (z3), in the pieces "
              + (f"of P-{36 + k}, which also prove the sum in [d°, d]" if k < 2 else
                 "by the placements of P-36, with the clamp of N-9 in the model's goal (for "
                 f"this delta the sum can leave [d°, d]: P-{36 + k})")
              + ", and a binary64 piece (bitwuzla): fp.settle_d is the model's clamp there",
              "QF_LIRA", ch.update_d_in_units_of_ulp(
                  delta, ("interval", "contraction") if k < 2 else ("contraction",)),
              mutants=("model-weight-off",
                       "model-sum-rounded-up" if k < 2 else "model-pulls-towards-d"))
        for k, delta in enumerate(ch.I9_DELTAS)
    ),
)

BY_ID = {claim.id: claim for claim in CLAIMS}
