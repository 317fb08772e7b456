"""Inertia of sparse symmetric (banded, bordered) matrices against NumPy eigenvalues."""

from __future__ import annotations

import numpy as np
import pytest

from wrinkle_casadi.results import stability
from wrinkle_casadi.results.stability import DENSE_LIMIT, count_negative_eigenvalues

HALF = 3  # the half-bandwidth of the node-interleaved Jacobians


def random_band(n: int, rng: np.random.Generator, half: int = HALF, margin: float = 0.5) -> np.ndarray:
    """Symmetric band matrix, strictly diagonally dominant with a positive diagonal (SPD)."""
    a = np.zeros((n, n))
    for k in range(1, half + 1):
        v = rng.uniform(-1.0, 1.0, n - k)
        a += np.diag(v, k) + np.diag(v, -k)
    off = np.sum(np.abs(a), axis=1)
    return a + np.diag(off + rng.uniform(margin, 1.0 + margin, n))


def plant_by_shift(a: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Subtract a multiple of I between the k-th and (k+1)-th eigenvalue: exactly k negatives.

    Returns the shifted matrix and its NumPy eigenvalues (those of ``a``, shifted).
    """
    ev = np.linalg.eigvalsh(a)
    shift = 0.0 if k == 0 else 0.5 * (ev[k - 1] + ev[k])
    shifted = ev - shift
    # the shift is far from every eigenvalue compared with rounding
    assert np.min(np.abs(shifted)) > 1e-8 * np.max(np.abs(shifted))
    return a - shift * np.eye(a.shape[0]), shifted


def plant_by_sign(a: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Flip the sign of k rows' diagonals; strict diagonal dominance keeps k negatives."""
    a = a.copy()
    for i in rng.choice(a.shape[0], size=k, replace=False):
        a[i, i] = -a[i, i]
    return a


def triplets(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows, cols = np.nonzero(a)
    return rows, cols, a[rows, cols]


def numpy_negatives(a: np.ndarray) -> int:
    return int(np.sum(np.linalg.eigvalsh(a) < 0))


@pytest.fixture
def dense_calls(monkeypatch):
    """Sizes of the matrices handed to the dense eigenvalue fallback."""
    sizes: list[int] = []
    original = stability.negative_eigenvalues_dense

    def spy(matrix):
        sizes.append(matrix.shape[0])
        return original(matrix)

    monkeypatch.setattr(stability, "negative_eigenvalues_dense", spy)
    return sizes


@pytest.mark.parametrize("n, k, seed", [(400, 0, 0), (400, 1, 1), (400, 3, 2), (800, 3, 4), (1200, 1, 6)])
def test_banded_shifted_matrix(n, k, seed, dense_calls):
    assert n > DENSE_LIMIT
    a, eigenvalues = plant_by_shift(random_band(n, np.random.default_rng(seed)), k)
    expected = int(np.sum(eigenvalues < 0))
    assert expected == k
    assert count_negative_eigenvalues(n, *triplets(a)) == expected
    assert dense_calls == []  # the banded LDL^T path, no dense fallback


@pytest.mark.parametrize("n, k, seed", [(450, 0, 10), (450, 1, 11), (1000, 3, 12), (1000, 7, 13)])
def test_banded_matrix_with_negative_diagonals(n, k, seed, dense_calls):
    rng = np.random.default_rng(seed)
    a = plant_by_sign(random_band(n, rng), k, rng)
    assert numpy_negatives(a) == k
    assert count_negative_eigenvalues(n, *triplets(a)) == k
    assert dense_calls == []


@pytest.mark.parametrize("n, k, corner, seed", [(401, 0, 0.0, 20), (401, 1, 0.0, 21), (801, 3, 0.0, 22),
                                                (601, 0, 5.0, 23), (601, 3, -5.0, 24), (1001, 1, 2.0, 25)])
def test_banded_matrix_with_dense_border(n, k, corner, seed, dense_calls):
    rng = np.random.default_rng(seed)
    nb = n - 1
    a = np.zeros((n, n))
    a[:nb, :nb] = plant_by_shift(random_band(nb, rng), k)[0]
    border = rng.uniform(-1.0, 1.0, nb)
    a[:nb, nb] = border
    a[nb, :nb] = border
    a[nb, nb] = corner
    expected = numpy_negatives(a)
    if corner == 0.0:
        # a saddle-point (volume control) matrix: the border adds exactly one negative
        assert expected == k + 1
    assert count_negative_eigenvalues(n, *triplets(a)) == expected
    assert dense_calls == [1]  # only the 1 x 1 Schur complement goes dense


@pytest.mark.parametrize("borders, seed", [(2, 30), (3, 31)])
def test_banded_matrix_with_several_dense_borders(borders, seed, dense_calls):
    rng = np.random.default_rng(seed)
    n = 600
    nb = n - borders
    a = np.zeros((n, n))
    a[:nb, :nb] = plant_by_shift(random_band(nb, rng), 2)[0]
    block = rng.uniform(-1.0, 1.0, (nb, borders))
    a[:nb, nb:] = block
    a[nb:, :nb] = block.T
    corner = rng.uniform(-1.0, 1.0, (borders, borders))
    a[nb:, nb:] = corner + corner.T
    assert count_negative_eigenvalues(n, *triplets(a)) == numpy_negatives(a)
    assert n not in dense_calls


def test_duplicate_triplets_are_summed():
    rng = np.random.default_rng(40)
    n = 500
    a = plant_by_shift(random_band(n, rng), 3)[0]
    rows, cols, values = triplets(a)
    split = rng.uniform(0.2, 0.8, values.size)
    count = count_negative_eigenvalues(n, np.concatenate([rows, rows]), np.concatenate([cols, cols]),
                                       np.concatenate([split * values, (1 - split) * values]))
    assert count == 3


def test_zero_leading_pivot_falls_back_to_dense(dense_calls):
    """LDL^T without pivoting cannot take a zero pivot; the answer must still be right."""
    rng = np.random.default_rng(41)
    n = 420
    a = random_band(n, rng)
    a[0, 0] = 0.0  # now indefinite with a zero first pivot
    a[0, 1] = a[1, 0] = 2.0
    expected = numpy_negatives(a)
    assert expected >= 1
    assert count_negative_eigenvalues(n, *triplets(a)) == expected
    assert n in dense_calls


@pytest.mark.parametrize("k, seed", [(0, 50), (1, 51), (4, 52)])
def test_small_dense_matrix(k, seed, dense_calls):
    rng = np.random.default_rng(seed)
    n = 40
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    eigenvalues = rng.uniform(0.5, 3.0, n)
    eigenvalues[:k] *= -1
    a = q @ np.diag(eigenvalues) @ q.T
    a = 0.5 * (a + a.T)
    assert count_negative_eigenvalues(n, *triplets(a)) == k
    assert dense_calls == [n]
    assert stability.negative_eigenvalues_dense(a) == k


def test_small_banded_matrix_below_dense_limit():
    rng = np.random.default_rng(60)
    n = 30
    a = plant_by_shift(random_band(n, rng), 3)[0]
    assert count_negative_eigenvalues(n, *triplets(a)) == 3


# ---------------------------------------------------------------- CasADi's sparse LDL^T route
import casadi as ca  # noqa: E402

from wrinkle_casadi.solvers import inertia  # noqa: E402


def as_dm(a: np.ndarray) -> ca.DM:
    """The sparse DM of a dense array (its nonzero pattern)."""
    return ca.sparsify(ca.DM(a))


@pytest.fixture
def fallbacks(monkeypatch):
    """Matrices handed from the LDL^T route to the NumPy count."""
    seen: list[int] = []
    original = inertia._fallback

    def spy(matrix):
        seen.append(matrix.size1())
        return original(matrix)

    monkeypatch.setattr(inertia, "_fallback", spy)
    return seen


@pytest.mark.parametrize("n, k, seed", [(50, 0, 0), (400, 1, 1), (400, 3, 2), (801, 5, 3)])
def test_ldl_count_matches_numpy_on_shifted_bands(n, k, seed, fallbacks):
    a, ev = plant_by_shift(random_band(n, np.random.default_rng(seed)), k)
    assert int(np.sum(ev < 0)) == k
    assert inertia.negative_eigenvalues(as_dm(a)) == k
    assert fallbacks == []  # the LDL^T route itself answered


@pytest.mark.parametrize("corner, seed", [(0.0, 5), (-2.0, 6), (3.0, 7)])
def test_ldl_count_matches_numpy_with_a_dense_border(corner, seed, fallbacks):
    rng = np.random.default_rng(seed)
    n = 301
    a = plant_by_sign(random_band(n, rng), 2, rng)
    border = rng.uniform(-1.0, 1.0, n - 1)
    a[-1, :-1] = a[:-1, -1] = border[:]
    a[-1, -1] = corner
    assert inertia.negative_eigenvalues(as_dm(a)) == numpy_negatives(a)
    assert fallbacks == []


def test_ldl_zero_pivot_falls_back(fallbacks):
    """A structurally present but zero leading pivot: the count still matches NumPy."""
    rng = np.random.default_rng(8)
    a = random_band(40, rng)
    a[0, 0] = 0.0
    a[0, 1] = a[1, 0] = 1.0
    dm = ca.DM(ca.Sparsity.banded(40, HALF), 0)
    for i, j in zip(*np.nonzero(np.abs(np.subtract.outer(np.arange(40), np.arange(40))) <= HALF)):
        dm[int(i), int(j)] = a[i, j]
    count = inertia.negative_eigenvalues(dm)
    assert count == numpy_negatives(a)
    assert fallbacks == [40]


def test_ldl_growth_is_caught_by_the_backward_error(fallbacks):
    """A tiny leading pivot makes unpivoted LDL^T unstable; the check hands it on."""
    rng = np.random.default_rng(9)
    a = random_band(40, rng)
    a[0, 0] = 1e-17
    a[0, 1] = a[1, 0] = 1.0
    count = inertia.negative_eigenvalues(as_dm(a))
    assert count == numpy_negatives(a)
    assert fallbacks == [40]


def test_ldl_nan_entries_fall_back(fallbacks):
    a = random_band(20, np.random.default_rng(10))
    a[3, 3] = np.nan
    with pytest.raises(np.linalg.LinAlgError):
        inertia.negative_eigenvalues(as_dm(a))
    assert fallbacks == [20]
