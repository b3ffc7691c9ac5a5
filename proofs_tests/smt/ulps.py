"""An exact model of Eq. (16) on normal values, in units of ulp(d), for linear arithmetic.

Definition (the model's units). A normal binary64 d is M 2^E with M an integer in
[2^52, 2^53) and E = e(d) - 52, e(d) = floor(log2 d). Every quantity here is measured in units
of ulp(d) = 2^E: d is the integer M, and the exponent E occurs nowhere, so one model covers
every exponent of d. delta and w = fl(1 - delta) are fixed binary64 constants, exact rationals,
so each product and the sum of

    raw = fl( fl(w * d) + fl(delta * d°) )

is linear in the unknowns with constant coefficients (z3: linear integer/real arithmetic).

Rounding (:func:`rounds_to`). Each rounding r = fl(x) of a positive x whose result is normal
(or +inf) satisfies one case of the relation, by the binade of its RESULT:

- r in the binade [2^(52+j), 2^(53+j)) for j in the window: r = P 2^j with P an integer in
  [2^52, 2^53) and |x - r| <= 2^(j-1) (half an ulp of r's binade; when x lies below that
  binade, r is its lower end and |x - r| is half the spacing below: 2^(j-2) for normal
  spacing, 2^(j-1) at the subnormal edge);
- r below the window: r < 2^(52+lo) and x < 2^(52+lo) (rounding is monotone and 2^(52+lo) is
  a binary64 number, or below every normal one);
- r above the window or +inf: r >= 2^(53+hi) and x >= 2^(53+hi) - 2^(hi-1) (below the midpoint
  under 2^(53+hi), x rounds to that number's predecessor or lower).

The results are normal: the products by the claims' domain, and the sum because it is at least
fl(w d) (rounding is monotone). Ties may round either way, so the relation is a superset of
round-to-nearest-even: a query that is unsat over the model is a proof for binary64. In the
window the relation is exact up to ties; the two outer cases are weaker and cover every other
result.

Where d° lies (:data:`PLACEMENTS`): in d's binade (d° = C, C an integer in [2^52, M)), one binade
below (d° = C / 2, C an integer in [2^52, 2^53)), or below 2^51, i.e. below 2^(e(d)-1) (d° any
real in (0, 2^51), its product related by the bound |x - r| <= 2^-53 r of a normal result).
Every binary64 d° in (0, d) is in one of the three.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeVar

import z3

PLACEMENTS = ("d_circ in d's binade", "d_circ one binade below", "d_circ < 2^51 ulp(d)")
LOW, HIGH = 2**52, 2**53
P1_WINDOW = (-1, 0)
"""fl(w d) lies in d's binade or the one below (w is in [1/2, 1))."""
SUM_WINDOW = (-1, 0)
"""The sum lies near d: in d's binade or the one below."""
Exact = TypeVar("Exact", Fraction, z3.ArithRef)


def weight(delta: float) -> Fraction:
    """w = fl(1 - delta), exactly (the binary64 value that (16) multiplies d by)."""
    return Fraction(1.0 - delta)


def exponent(x: float) -> int:
    """e(x) = floor(log2 x) of a positive finite binary64 value."""
    return math.frexp(x)[1] - 1


def ulp_of(d: float) -> Fraction:
    """The model's unit, ulp(d) = 2^(e(d) - 52), for a normal d."""
    return Fraction(2) ** (exponent(d) - 52)


def binade(x: Fraction) -> int:
    """j with x in [2^(52+j), 2^(53+j)): the binade of x, in units (x > 0)."""
    j = x.numerator.bit_length() - x.denominator.bit_length() - 52
    while x < Fraction(2) ** (52 + j):
        j -= 1
    while x >= Fraction(2) ** (53 + j):
        j += 1
    return j


def rne(x: Fraction) -> Fraction:
    """The model's rounding with exact round-to-nearest-even: fl(x) = round(x / u) u with
    u = 2^binade(x), the ulp of x's binade (no exponent range: the normal range's rule)."""
    u = Fraction(2) ** binade(x)
    return round(x / u) * u  # Fraction.__round__ rounds half to even


def pull(delta: Exact, d: Exact, d_circ: Exact) -> Exact:
    """The exact second product of (16), delta d° (on numbers or z3 terms; ``d`` is unused by
    (16), a planted wrong encoding uses it)."""
    return delta * d_circ


def evaluate(d: float, d_circ: float, delta: float) -> tuple[Fraction, Fraction, Fraction]:
    """(fl(w d), fl(delta d°), raw) by the model's rounding :func:`rne`, in units of ulp(d)."""
    unit = ulp_of(d)
    m, dc = Fraction(d) / unit, Fraction(d_circ) / unit
    p1 = rne(weight(delta) * m)
    p2 = rne(pull(Fraction(delta), m, dc))
    return p1, p2, rne(p1 + p2)


def _value(x: Fraction) -> z3.RatNumRef:
    return z3.RealVal(x)


@dataclass(frozen=True)
class Case:
    """One case of a rounding relation: its name, constraints and significand (or None)."""

    name: str
    constraints: tuple[z3.BoolRef, ...]
    significand: z3.ArithRef | None = None


def rounds_to(
    x: z3.ArithRef, r: z3.ArithRef, name: str, window: tuple[int, int], offset: int = 0
) -> tuple[Case, ...]:
    """The cases relating r = fl(x) (module docstring), one per binade of the window and two
    outer ones.

    Args:
        x: the exact value, in units.
        r: its rounding, in units.
        name: the rounding's name (the significands are ``name.P<j>``).
        window: (lo, hi), the binades j given exactly.
        offset: r's distance from x's nearest point, in ulps of r's binade: 0 (the planted
            wrong encodings shift it).

    Returns:
        The cases; every binary64 rounding with a normal or infinite result satisfies one.
    """
    lo, hi = window
    cases = []
    for j in range(lo, hi + 1):
        p = z3.Int(f"{name}.P{j}")
        u = Fraction(2) ** j
        near = x + _value(offset * u)
        cases.append(
            Case(
                f"{name} in binade {j}",
                (
                    r == p * _value(u),
                    p >= LOW,
                    p < HIGH,
                    near - r <= _value(u / 2),
                    r - near <= _value(u / 2),
                ),
                p,
            )
        )
    bottom, top = Fraction(2) ** (52 + lo), Fraction(2) ** (53 + hi)
    cases.append(Case(f"{name} below binade {lo}", (r < _value(bottom), x < _value(bottom))))
    cases.append(
        Case(
            f"{name} above binade {hi}",
            (r >= _value(top), x >= _value(top - Fraction(2) ** (hi - 1))),
        )
    )
    return tuple(cases)


def round_sum(s: z3.ArithRef, raw: z3.ArithRef) -> tuple[Case, ...]:
    """The rounding of (16)'s sum, raw = fl(s), near d (:data:`SUM_WINDOW`)."""
    return rounds_to(s, raw, "raw", SUM_WINDOW)


def rounds_relative(x: z3.ArithRef, r: z3.ArithRef, name: str) -> tuple[Case, ...]:
    """A normal rounding of unknown binade: r > 0 and |x - r| <= 2^-53 r (half an ulp of r's
    binade is at most 2^-53 r)."""
    bound = r * _value(Fraction(1, 2**53))
    return (Case(f"{name} relative", (r > 0, x - r <= bound, r - x <= bound)),)


@dataclass(frozen=True)
class Model:
    """The model of (16)'s sum for one placement of d°, in units of ulp(d).

    Attributes:
        placement: one of :data:`PLACEMENTS`.
        m: d, the integer M.
        d_circ_var: d°'s unknown (the integer C, or a real far below d).
        d_circ: d° in units.
        p1, p2, raw: fl(w d), fl(delta d°) and the rounded sum, in units.
        domain: M's range and d°'s placement.
        roundings: the cases of each of the three roundings, in the order p1, p2, raw.
    """

    placement: str
    m: z3.ArithRef
    d_circ_var: z3.ArithRef
    d_circ: z3.ArithRef
    p1: z3.ArithRef
    p2: z3.ArithRef
    raw: z3.ArithRef
    domain: tuple[z3.BoolRef, ...]
    roundings: tuple[tuple[Case, ...], ...]

    def combinations(self) -> Iterator[tuple[str, list[z3.BoolRef]]]:
        """Every choice of one case per rounding: its name and constraints."""
        for chosen in itertools.product(*self.roundings):
            yield (", ".join(c.name for c in chosen), [x for c in chosen for x in c.constraints])


def model(delta: float, placement: str) -> Model:
    """The model of raw = fl(fl(w d) + fl(delta d°)) for d° in ``placement``.

    Raises:
        ValueError: an unknown placement.
    """
    m = z3.Int("M")
    domain = [m >= LOW, m < HIGH]
    if placement == PLACEMENTS[2]:
        var = z3.Real("d_circ")
        d_circ: z3.ArithRef = var
        domain += [var > 0, var < LOW // 2]
    elif placement in PLACEMENTS[:2]:
        var = z3.Int("C")
        below = placement == PLACEMENTS[1]
        d_circ = z3.ToReal(var) / 2 if below else z3.ToReal(var)
        domain += [var >= LOW, var < HIGH] if below else [var >= LOW, var < m]
    else:
        raise ValueError(f"no placement {placement!r}")
    p1, p2, raw = z3.Real("p1"), z3.Real("p2"), z3.Real("raw")
    x2 = pull(_value(Fraction(delta)), z3.ToReal(m), d_circ)
    if placement == PLACEMENTS[2]:
        products = rounds_relative(x2, p2, "p2")
    else:
        j = exponent(delta) - (placement == PLACEMENTS[1])
        products = rounds_to(x2, p2, "p2", (j, j + 1))
    roundings = (
        rounds_to(_value(weight(delta)) * z3.ToReal(m), p1, "p1", P1_WINDOW),
        products,
        round_sum(p1 + p2, raw),
    )
    return Model(placement, m, var, d_circ, p1, p2, raw, tuple(domain), roundings)


def clamped(mod: Model) -> z3.ArithRef:
    """d_new of (16) in the model: the clamp of N-9, d if raw > d, d° if raw < d°, else raw (the
    flush of N-4 never applies: d° is normal when fl(delta d°) is)."""
    m = z3.ToReal(mod.m)
    return z3.If(mod.raw > m, m, z3.If(mod.raw < mod.d_circ, mod.d_circ, mod.raw))


def placement_of(d: float, d_circ: float) -> str:
    """The placement of a binary64 d° in (0, d) (:data:`PLACEMENTS`)."""
    dc = Fraction(d_circ) / ulp_of(d)
    return PLACEMENTS[0] if dc >= LOW else PLACEMENTS[1] if dc >= LOW // 2 else PLACEMENTS[2]


def assignment(
    mod: Model, d: float, d_circ: float, rounded: Sequence[Fraction]
) -> list[tuple[z3.ArithRef, z3.ArithRef]]:
    """The model's unknowns for concrete d, d° and roundings (p1, p2, raw in units), as z3
    substitution pairs: d° and M, each rounding's value, and the significand of the case of the
    binade it lies in (the others' significands are 0)."""
    unit = ulp_of(d)
    dc = Fraction(d_circ) / unit
    pairs: list[tuple[z3.ArithRef, z3.ArithRef]] = [(mod.m, z3.IntVal(int(Fraction(d) / unit)))]
    if mod.placement == PLACEMENTS[2]:
        pairs.append((mod.d_circ_var, _value(dc)))
    else:
        pairs.append(
            (mod.d_circ_var, z3.IntVal(int(dc * (2 if mod.placement == PLACEMENTS[1] else 1))))
        )
    for term, value, cases in zip((mod.p1, mod.p2, mod.raw), rounded, mod.roundings, strict=True):
        pairs.append((term, _value(value)))
        j = binade(value)
        for case in cases:
            if case.significand is not None:
                own = case.name.endswith(f"binade {j}")
                significand = int(value / Fraction(2) ** j) if own else 0
                pairs.append((case.significand, z3.IntVal(significand)))
    return pairs


def holds(mod: Model, pairs: list[tuple[z3.ArithRef, z3.ArithRef]]) -> list[str]:
    """The cases that hold for concrete unknowns (``pairs``), one list entry per rounding that
    has a case holding; the domain must hold too (else the list is empty)."""

    def true(formula: z3.BoolRef) -> bool:
        return z3.is_true(z3.simplify(z3.substitute(formula, *pairs)))

    if not all(true(c) for c in mod.domain):
        return []
    return [
        case.name
        for cases in mod.roundings
        for case in cases
        if all(true(c) for c in case.constraints)
    ]
