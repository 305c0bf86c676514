"""Test helpers: random states that satisfy every constraint exactly, built from angles."""
from __future__ import annotations

import numpy as np


def random_consistent_state(rng, N: int, Lc: float, k: int | None = None, spread: float = 0.3,
                            speed: float = 0.05, with_crawler: bool = True):
    """Chain positions from random string angles and rates; crawler at a random sigma on string k.

    Returns (Y, k) with Y of shape (2(N+1), 2) in the Hill-frame layout of tetherlib.chain.
    The construction is analytic (no projection), so it is independent of the kernels under test.
    """
    M = N + 1
    th = np.pi + rng.normal(0.0, spread, N - 1)  # strings point roughly down (-X)
    om = rng.normal(0.0, speed / Lc, N - 1)
    d = Lc * np.stack([np.cos(th), np.sin(th)], axis=1)
    dd = om[:, None] * np.stack([-d[:, 1], d[:, 0]], axis=1)
    Y = np.zeros((2 * M, 2))
    Y[0] = [rng.uniform(300, 700), rng.uniform(-50, 50)]
    Y[M] = rng.normal(0.0, speed, 2)
    for j in range(1, N):
        Y[j] = Y[j - 1] + d[j - 1]
        Y[M + j] = Y[M + j - 1] + dd[j - 1]
    if not with_crawler:
        return Y, 0
    if k is None:
        k = int(rng.integers(1, N))
    sig = rng.uniform(0.0, Lc)
    sigdot = rng.normal(0.0, speed)
    e = d[k - 1] / Lc
    Y[N] = Y[k - 1] + sig * e
    Y[M + N] = Y[M + k - 1] + sigdot * e + (sig / Lc) * dd[k - 1]
    return Y, k
