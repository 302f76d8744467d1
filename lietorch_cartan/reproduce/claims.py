"""Claims of the papers as checkable records, and the errata, for the reproduction report.

A :class:`Claim` is one statement of a paper (or of the toolkit) with the function that
implements it, the independent route that checks it (closed form, peer, finite differences,
invariant), the measured error and a tolerance fixed in advance from the mathematics and the
dtype (never from the measured value). ``bound="upper"`` passes when error ≤ tolerance;
``bound="lower"`` when error ≥ tolerance (a counter-example that must *fail* a test).

An :class:`Erratum` is a printed formula next to its correction, both evaluated on the same
data: it holds when the corrected form satisfies the paper's claim (error ≤ tolerance) and the
printed one does not (error > tolerance), so the test separates them.

``check`` and ``erratum`` build the record and append it to every active :class:`Ledger`
(``with collecting() as ledger:``), which is how ``reproduce`` gathers the claims of the
sections for the index at the top of ``report.md``.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass, field

PAPERS = ("Colón", "Selig", "Lasenby", "toolkit")
METHODS = ("closed form", "peer", "finite differences", "invariant", "statistics")
#: float64 / float32 machine epsilon, the unit the tolerances are written in
EPS64 = 2.0**-52
EPS32 = 2.0**-23


@dataclass(frozen=True)
class Claim:
    """One checked statement; ``passed`` compares ``error`` with ``tolerance`` by ``bound``."""

    paper: str
    label: str
    statement: str
    implemented: str
    method: str
    error: float
    tolerance: float
    bound: str = "upper"

    def __post_init__(self):
        if self.paper not in PAPERS:
            raise ValueError(f"Claim.paper {self.paper!r}: choose from {PAPERS}")
        if self.method not in METHODS:
            raise ValueError(f"Claim.method {self.method!r}: choose from {METHODS}")
        if self.bound not in ("upper", "lower"):
            raise ValueError(f"Claim.bound {self.bound!r}: 'upper' or 'lower'")
        if not self.tolerance > 0:
            raise ValueError(f"Claim.tolerance must be > 0, got {self.tolerance}")

    @property
    def passed(self) -> bool:
        if not math.isfinite(self.error):
            return False
        if self.bound == "upper":
            return self.error <= self.tolerance
        return self.error >= self.tolerance

    @property
    def verdict(self) -> str:
        return "PASS" if self.passed else "**FAIL**"


@dataclass(frozen=True)
class Erratum:
    """A printed formula and its correction, both measured against the paper's own claim."""

    paper: str
    label: str
    printed: str
    corrected: str
    test: str
    implemented: str
    printed_error: float
    corrected_error: float
    tolerance: float

    @property
    def passed(self) -> bool:
        """The correction satisfies the claim and the printed form does not."""
        return (math.isfinite(self.corrected_error) and self.corrected_error <= self.tolerance
                and not self.printed_error <= self.tolerance)


@dataclass
class Ledger:
    claims: list[Claim] = field(default_factory=list)
    errata: list[Erratum] = field(default_factory=list)

    @property
    def failed(self) -> list[Claim]:
        return [c for c in self.claims if not c.passed]


_ACTIVE: list[Ledger] = []


@contextlib.contextmanager
def collecting() -> Iterator[Ledger]:
    """Collect every claim and erratum recorded inside the block."""
    ledger = Ledger()
    _ACTIVE.append(ledger)
    try:
        yield ledger
    finally:
        _ACTIVE.remove(ledger)


def check(paper: str, label: str, statement: str, implemented: str, method: str, error,
          tolerance: float, bound: str = "upper") -> Claim:
    """Record and return a :class:`Claim` (``error`` is converted to float)."""
    claim = Claim(paper, label, statement, implemented, method, float(error), float(tolerance),
                  bound)
    for ledger in _ACTIVE:
        ledger.claims.append(claim)
    return claim


def erratum(paper: str, label: str, printed: str, corrected: str, test: str, implemented: str,
            printed_error, corrected_error, tolerance: float) -> Erratum:
    """Record an :class:`Erratum` and the claim that the correction holds and separates."""
    e = Erratum(paper, label, printed, corrected, test, implemented, float(printed_error),
                float(corrected_error), float(tolerance))
    for ledger in _ACTIVE:
        ledger.errata.append(e)
    separated = not e.printed_error <= e.tolerance  # the printed form must fail (NaN fails)
    check(paper, f"{label} (erratum)", f"corrected: {corrected}; the printed form fails the "
          f"same test (error {e.printed_error:.1e})", implemented, "invariant",
          e.corrected_error if separated else math.inf, tolerance)
    return e


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def index_markdown(ledger: Ledger) -> str:
    """Counts of PASS / FAIL per paper, then one row per claim."""
    lines = ["## Claim index", "", "| paper | claims | PASS | FAIL |", "|---|---|---|---|"]
    for paper in PAPERS:
        cs = [c for c in ledger.claims if c.paper == paper]
        if cs:
            n_pass = sum(c.passed for c in cs)
            lines.append(f"| {paper} | {len(cs)} | {n_pass} | {len(cs) - n_pass} |")
    n_pass = sum(c.passed for c in ledger.claims)
    lines += [f"| **all** | {len(ledger.claims)} | {n_pass} | {len(ledger.claims) - n_pass} |",
              "", "Tolerances are fixed from the mathematics and the dtype (ε₆₄ = 2.2e-16, "
              "ε₃₂ = 1.2e-7), not from the measured values; ≥ marks a lower bound (a "
              "counter-example or a printed form that must fail the test).", "",
              "| paper | claim | statement | implemented in | checked by | error | tolerance "
              "| verdict |", "|---|---|---|---|---|---|---|---|"]
    for c in ledger.claims:
        tol = ("≥ " if c.bound == "lower" else "≤ ") + f"{c.tolerance:.1e}"
        lines.append(f"| {c.paper} | {_cell(c.label)} | {_cell(c.statement)} | "
                     f"`{_cell(c.implemented)}` | {c.method} | {c.error:.1e} | {tol} | "
                     f"{c.verdict} |")
    return "\n".join(lines)


def errata_markdown(ledger: Ledger) -> str:
    """Every erratum: printed form, corrected form, the separating test, both errors."""
    lines = ["## Errata", "",
             "Each printed formula is evaluated beside its correction on the same data; the "
             "erratum stands when the correction meets the tolerance and the printed form "
             "does not.", "",
             "| paper | eq. | printed | corrected | test | printed error | corrected error "
             "| tolerance | separates |", "|---|---|---|---|---|---|---|---|---|"]
    for e in ledger.errata:
        lines.append(f"| {e.paper} | {_cell(e.label)} | {_cell(e.printed)} | "
                     f"{_cell(e.corrected)} | {_cell(e.test)} | {e.printed_error:.1e} | "
                     f"{e.corrected_error:.1e} | {e.tolerance:.1e} | "
                     f"{'yes' if e.passed else '**no**'} |")
    return "\n".join(lines)
