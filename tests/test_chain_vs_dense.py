"""The O(N) production accelerations against the dense KKT oracle (the paper's Eqs. 9-13)."""
import numpy as np
import pytest

from tetherlib import MAST, build_system
from tetherlib.core.dynamics import residual, rhs
from tetherlib.reference.dense import accelerations as dense_accelerations
from helpers import random_consistent_state

GRAVITY = {0: "exact", 1: "linear"}


def _both(params, Y, k, grav, method="kkt"):
    sys = build_system(params.with_(gravity=GRAVITY[grav]), with_crawler=k > 0)
    M = sys.minv.size
    F = np.zeros((2 * M, 2))
    rhs(0.0, Y, F, k, sys)
    ad, ld = dense_accelerations(Y[:M], Y[M:], k, sys, method=method)
    return F[M:], sys.lam.copy(), ad, ld


@pytest.mark.parametrize("N", [3, 4, 5, 6, 8, 11, 16, 21])
@pytest.mark.parametrize("grav", [0, 1])
def test_production_matches_dense_oracle(N, grav):
    rng = np.random.default_rng(1000 * N + grav)
    p = MAST.with_(n_particles=N)
    for trial in range(4):
        k = [1, N - 1, None, None][trial]
        Y, k = random_consistent_state(rng, N, p.string_length, k=k)
        assert residual(Y, k, build_system(p)) < 1e-9
        acc, lam, ad, ld = _both(p, Y, k, grav)
        assert np.linalg.norm(acc - ad) <= 1e-9 * np.linalg.norm(ad)
        assert np.linalg.norm(lam - ld) <= 1e-9 * np.linalg.norm(ld)


@pytest.mark.parametrize("N", [3, 7, 21])
def test_eq12_corrected_equals_kkt(N):
    rng = np.random.default_rng(N)
    p = MAST.with_(n_particles=N)
    Y, k = random_consistent_state(rng, N, p.string_length)
    _, _, a1, l1 = _both(p, Y, k, 0, "kkt")
    _, _, a2, l2 = _both(p, Y, k, 0, "eq12")
    assert np.linalg.norm(a1 - a2) <= 1e-10 * np.linalg.norm(a1)


def test_no_crawler_matches_dense():
    rng = np.random.default_rng(7)
    p = MAST.with_(n_particles=9)
    Y, _ = random_consistent_state(rng, 9, p.string_length, with_crawler=False)
    acc, lam, ad, ld = _both(p, Y, 0, 0)
    assert np.linalg.norm(acc - ad) <= 1e-9 * np.linalg.norm(ad)
    assert np.all(acc[-1] == 0.0)


def test_crawler_at_string_ends_matches_dense():
    # sigma = 0 and sigma = Lc are the degenerate geometries of the crawler row (w = 0 or w = d)
    rng = np.random.default_rng(3)
    N = 6
    p = MAST.with_(n_particles=N)
    for end in (0.0, 1.0):
        Y, k = random_consistent_state(rng, N, p.string_length, k=3)
        Y[N] = Y[k - 1] + end * (Y[k] - Y[k - 1])
        Y[2 * N + 1] = Y[N + 1 + k - 1] + end * (Y[N + 1 + k] - Y[N + 1 + k - 1])
        acc, lam, ad, ld = _both(p, Y, k, 0)
        assert np.linalg.norm(acc - ad) <= 1e-9 * np.linalg.norm(ad)
