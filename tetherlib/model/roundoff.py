"""A round-off-level perturbation of every run, for checking that printed numbers are stable.

Another CPU (other BLAS/LAPACK kernels, other vector instructions) changes the last bits of a
computation; an ill-conditioned or chaotic one turns them into visible digits. To see which
printed digits survive that without a second machine, a run can be perturbed on purpose: with
the environment variable ``TETHERLIB_ROUNDOFF`` set to a relative size eps (e.g. ``1e-12``),
``simulate`` starts the crawler at S0 (1 + eps) (unless it starts on an end body) and integrates
with rtol (1 + eps), which moves the step sequence as round-off would. ``make test`` runs the
notebooks under nbval this way (``notebooks/conftest.py``) and compares their printed text with
the outputs stored from unperturbed runs: a digit that changes is not stable. Unset (the
default) it is 0 and changes nothing; a perturbed result says so in ``stats["roundoff"]``.
"""
from __future__ import annotations

import math
import os

#: the environment variable that sets the relative perturbation
ENV = "TETHERLIB_ROUNDOFF"
#: largest perturbation accepted: beyond it the "round-off" would change the physics
MAX = 1e-6


def perturbation() -> float:
    """The relative perturbation of every run (0.0 when ``TETHERLIB_ROUNDOFF`` is unset)."""
    text = os.environ.get(ENV, "").strip()
    if not text:
        return 0.0
    try:
        eps = float(text)
    except ValueError:
        raise ValueError(f"{ENV}={text!r} is not a number; set it to a relative size such as 1e-12, "
                         "or unset it") from None
    if not (math.isfinite(eps) and abs(eps) <= MAX):
        raise ValueError(f"{ENV}={text!r} must be a finite relative size |eps| <= {MAX:g}")
    return eps
