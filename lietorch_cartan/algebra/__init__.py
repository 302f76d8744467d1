"""Lie algebras: brackets, structure constants, Killing forms, the Q_p pencil, dexp, BCH."""

from .brackets import (
    algebra_name,
    basis_matrices,
    bracket,
    bracket_se2,
    bracket_se3,
    bracket_so3,
    bracket_su2,
    group_of,
    killing_form,
    structure_constants,
)
from .dexp import bch, dexp, dexp_inv, dexp_inv_series, dexp_series
from .metric import bi_invariant_form, bi_invariant_metric, inner

__all__ = [
    "algebra_name", "basis_matrices", "bch", "bi_invariant_form", "bi_invariant_metric",
    "bracket", "bracket_se2", "bracket_se3", "bracket_so3", "bracket_su2", "dexp", "dexp_inv", "dexp_inv_series",
    "dexp_series", "group_of", "inner", "killing_form", "structure_constants",
]
