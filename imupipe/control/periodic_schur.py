"""Periodic eigenvalue problems of a product ``F_{N-1} ... F_1 F_0`` without forming the product.

For long periods the monodromy of the Hamiltonian system has multipliers like ``1e-30`` and ``1e+30``:
forming it loses every small one and its stable subspace. Instead we use the block-cyclic (lifted) matrix

    C = [[0, ..., 0, F_{N-1}], [F_0, 0, ..., 0], [0, F_1, 0, ...], ..., [0, ..., F_{N-2}, 0]]

(Bojanczyk, Golub & Van Dooren 1992; Varga's multiple shooting, Johansson, Kagstrom, Shiriaev & Varga 2007).
``C^N`` is block diagonal with the cyclic products, so the eigenvalues of ``C`` are the N-th roots of the
characteristic multipliers, which are well separated from the unit circle even when the multipliers are
extreme, and the stable invariant subspace of ``C`` is the direct sum of the stable subspaces ``W_k`` of
the products at every grid point. An ordered real Schur form of ``C`` (``|lambda| < 1`` first) gives an
orthonormal basis of that sum; its block rows span each ``W_k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import schur, svd


def cyclic_matrix(blocks: np.ndarray) -> np.ndarray:
    """The lifted matrix ``C`` (block ``(k+1 mod N, k)`` = ``F_k``) of blocks ``(N, d, d)``."""
    n_blocks, d, _ = blocks.shape
    c = np.zeros((n_blocks * d, n_blocks * d))
    for k in range(n_blocks):
        r = (k + 1) % n_blocks
        c[r * d : (r + 1) * d, k * d : (k + 1) * d] = blocks[k]
    return c


def roots_to_multipliers(roots: np.ndarray, n_blocks: int, count: int) -> np.ndarray:
    """Characteristic multipliers from eigenvalues of ``C`` (each multiplier ``mu`` gives N roots).

    Exactly one N-th root of every ``mu`` has its argument in ``(-pi/N, pi/N]``: keep that one, raise it
    to the N-th power (in log form, so ``|mu|`` may be far outside the floating-point range of a product).
    """
    if n_blocks == 1:
        return np.sort_complex(roots)
    arg = np.angle(roots)
    half = np.pi / n_blocks
    eps = 1e-7 * half
    keep = (arg > -half + eps) & (arg <= half + eps)
    if keep.sum() != count:  # boundary ties from rounding: fall back on the ``count`` roots closest to 0 arg
        keep = np.argsort(np.abs(arg))[:count]
    sel = roots[keep]
    mu = np.exp(n_blocks * np.log(sel.astype(complex)))
    mu = np.where(np.abs(mu.imag) <= 1e-12 * np.abs(mu), mu.real, mu)
    return np.sort_complex(mu)


@dataclass(frozen=True)
class StableSubspaces:
    """The stable invariant subspaces of the cyclic products at the grid points.

    Attributes:
        bases: Orthonormal bases ``(N, d, k)`` of ``W_k``, ``k`` = number of stable multipliers.
        stable_multipliers: The multipliers inside the unit circle, ``(k,)`` complex, sorted.
        unstable_multipliers: The multipliers outside or on the circle, ``(d - k,)``.
        rank_gap: Largest ratio ``sigma_{k+1} / sigma_k`` of the block rows' singular values (should be
            at rounding level: a block row spans exactly a ``k``-dimensional subspace).
    """

    bases: np.ndarray
    stable_multipliers: np.ndarray
    unstable_multipliers: np.ndarray
    rank_gap: float


def stable_subspaces(blocks: np.ndarray) -> StableSubspaces:
    """Stable invariant subspaces of ``F_{k-1} ... F_0 F_{N-1} ... F_k`` for every ``k`` (no product formed).

    Args:
        blocks: The transition matrices ``F_k`` over consecutive sub-intervals of one period, ``(N, d, d)``.
    """
    n_blocks, d, _ = blocks.shape
    c = cyclic_matrix(blocks)
    t, z, sdim = schur(c, output="real", sort="iuc")
    roots = _eigvals_quasi_triangular(t)
    k = sdim // n_blocks if sdim % n_blocks == 0 else int(round(sdim / n_blocks))
    mu_in = roots_to_multipliers(roots[:sdim], n_blocks, k)
    mu_out = roots_to_multipliers(roots[sdim:], n_blocks, d - k)
    basis = z[:, :sdim]
    bases = np.empty((n_blocks, d, k))
    gap = 0.0
    for j in range(n_blocks):
        u, s, _ = svd(basis[j * d : (j + 1) * d], full_matrices=False)
        bases[j] = u[:, :k]
        if k < s.size:
            gap = max(gap, float(s[k] / s[k - 1])) if k > 0 else gap
    return StableSubspaces(bases, mu_in, mu_out, gap)


def _eigvals_quasi_triangular(t: np.ndarray) -> np.ndarray:
    """Eigenvalues of a real quasi-triangular Schur form, in diagonal order."""
    n = t.shape[0]
    out = np.empty(n, dtype=complex)
    i = 0
    while i < n:
        if i + 1 < n and t[i + 1, i] != 0.0:
            out[i : i + 2] = np.linalg.eigvals(t[i : i + 2, i : i + 2])
            i += 2
        else:
            out[i] = t[i, i]
            i += 1
    return out


def periodic_eigvals(blocks: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``F_{N-1} ... F_0`` (characteristic multipliers) through the lifted matrix."""
    n_blocks, d, _ = blocks.shape
    roots = np.linalg.eigvals(cyclic_matrix(blocks))
    return roots_to_multipliers(roots, n_blocks, d)
