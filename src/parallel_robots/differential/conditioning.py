"""The conditioning check shared by every mapping through J (Taghirad §4.5, errata 4.10).

`check_conditioning` warns or raises when the scaled Jacobian of a mapping is near-singular;
`DEFAULT_SINGULARITY_THRESHOLD` is its threshold on 1/κ.  Both are re-exported by
`differential.singularity`; they live here, below `jacobian` and `singularity`, so that neither of
those imports the other at module level (issue 14: no import cycles).
"""

from __future__ import annotations

import warnings

import numpy as np

from .._validation import as_positive_scalar
from ..exceptions import InvalidInputError, SingularityError, SingularityWarning

__all__ = ["DEFAULT_SINGULARITY_THRESHOLD", "check_conditioning"]

#: Mappings through J warn (or raise) when 1/κ(J_s) falls below this.  At 1e-8 a solve
#: with J loses about 8 of the 16 digits of float64: results are no longer trustworthy
#: to the 1e-8 level that the tests and users rely on.
DEFAULT_SINGULARITY_THRESHOLD = 1e-8


_ON_SINGULAR = ("warn", "raise", "ignore")


def check_conditioning(J, length_scale, on_singular, threshold, what: str) -> None:
    """Warn/raise when the scaled J of a mapping is near-singular (shared by the maps)."""
    if on_singular not in _ON_SINGULAR:
        raise InvalidInputError(f"on_singular must be one of {_ON_SINGULAR}; got {on_singular!r}")
    if on_singular == "ignore":
        return
    threshold = as_positive_scalar(threshold, "singular_threshold")
    Js = np.array(J, dtype=float)
    Js[..., 3:] /= length_scale
    sv = np.linalg.svd(Js, compute_uv=False)
    dex = sv[..., -1] / np.maximum(sv[..., 0], np.finfo(float).tiny)
    if np.any(dex < threshold):
        worst = float(np.min(dex))
        msg = (f"{what}: the Jacobian is near-singular (1/κ of the scaled J = {worst:.3g} < {threshold:g}); "
               "the result amplifies errors by up to κ")
        if on_singular == "raise":
            raise SingularityError(msg)
        warnings.warn(msg, SingularityWarning, stacklevel=3)
