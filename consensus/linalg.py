"""Small linear-algebra helpers that work on dense arrays and sparse matrices.

Everything here delegates to numpy / scipy; the helpers only choose between a
dense and a sparse method by size.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["left_null_vector", "sym_eigvals", "smallest_eigs", "spectral_norm", "DENSE_LIMIT"]

#: Up to this size, eigen-problems and null vectors use dense LAPACK.
DENSE_LIMIT = 1500


def left_null_vector(lap, *, tol: float = 1e-13, max_iter: int = 200_000) -> np.ndarray:
    """Normalised left null vector ``xi`` of an irreducible Laplacian.

    Solves ``xi^T L = 0`` with ``sum(xi) = 1`` (Lemma 1 of the paper). Small
    matrices use a direct dense solve with the normalisation replacing one
    equation. Large sparse ones use power iteration on the stochastic matrix
    ``P = I + L / (1.05 max_i(-L_ii))``, which needs no factorisation (sparse
    LU of ``L^T`` suffers catastrophic fill-in on random digraphs), and fall
    back to a sparse direct solve if the iteration has not converged.

    >>> left_null_vector(np.array([[-1., 1.], [2., -2.]]))
    array([0.66666667, 0.33333333])
    """
    n = lap.shape[0]
    if n == 1:
        return np.ones(1)
    if not sp.issparse(lap) or n <= DENSE_LIMIT:
        dense = lap.toarray() if sp.issparse(lap) else np.asarray(lap, dtype=float)
        mat = dense.T.copy()
        mat[-1, :] = 1.0
        rhs = np.zeros(n)
        rhs[-1] = 1.0
        xi = np.linalg.solve(mat, rhs)
    else:
        xi = _power_left_null(lap, tol=tol, max_iter=max_iter)
        if xi is None:
            mat = sp.lil_matrix(lap.T)
            mat[-1, :] = np.ones(n)
            rhs = np.zeros(n)
            rhs[-1] = 1.0
            xi = spla.spsolve(mat.tocsc(), rhs)
    xi = np.where(np.abs(xi) < 1e-300, 0.0, xi)
    return xi / xi.sum()


def _power_left_null(lap, *, tol, max_iter):
    dmax = float(np.max(-lap.diagonal()))
    if dmax <= 0:
        return None
    pt = (sp.identity(lap.shape[0], format="csr") + lap / (1.05 * dmax)).T.tocsr()
    lt = lap.T.tocsr()
    v = np.full(lap.shape[0], 1.0 / lap.shape[0])
    for it in range(max_iter):
        v = pt @ v
        if it % 25 == 0:
            v /= v.sum()
            if np.linalg.norm(lt @ v) <= tol * dmax * np.linalg.norm(v):
                return v
    return None


def sym_eigvals(mat, which: str = "all", k: int = 1) -> np.ndarray:
    """Eigenvalues of a symmetric matrix, ascending.

    ``which="all"`` returns all of them (dense). For large sparse matrices
    ``which="LA"`` / ``"SA"`` returns the ``k`` largest / smallest through
    ``scipy.sparse.linalg.eigsh``.
    """
    if which == "all" or not sp.issparse(mat) or mat.shape[0] <= DENSE_LIMIT:
        dense = mat.toarray() if sp.issparse(mat) else np.asarray(mat)
        vals = sla.eigvalsh(dense)
        if which == "LA":
            return vals[-k:]
        if which == "SA":
            return vals[:k]
        return vals
    vals = spla.eigsh(mat, k=k, which=which, return_eigenvectors=False, tol=1e-10)
    return np.sort(vals)


def spectral_norm(mat) -> float:
    """The induced 2-norm ``||M||`` (largest singular value)."""
    if not sp.issparse(mat) or mat.shape[0] <= DENSE_LIMIT:
        dense = mat.toarray() if sp.issparse(mat) else np.asarray(mat)
        return float(np.linalg.norm(dense, 2))
    val = spla.svds(mat, k=1, return_singular_vectors=False, tol=1e-10)
    return float(val[0])


def smallest_eigs(mat, k: int = 1, null=None, diag=None) -> np.ndarray:
    """The ``k`` smallest eigenvalues of a symmetric positive semi-definite matrix.

    ``null`` (optional) is a known null vector, such as ``1`` for the
    symmetrised Laplacians of the paper; its eigenvalue 0 is left out, so
    ``smallest_eigs(-R, 1, null=ones)`` is ``lambda_2``. Small matrices use
    dense LAPACK. Large sparse ones (or a ``LinearOperator``, with ``diag``
    its diagonal) use LOBPCG constrained to the orthogonal complement of
    ``null`` with a Jacobi preconditioner: shift-invert Lanczos needs a
    factorisation whose fill-in on random digraphs costs minutes (measured:
    519 s against 0.07 s at m = 10^4).
    """
    n = mat.shape[0]
    if (not sp.issparse(mat) and not isinstance(mat, spla.LinearOperator)) or n <= DENSE_LIMIT:
        dense = mat.toarray() if sp.issparse(mat) else np.asarray(mat)
        vals = sla.eigvalsh(dense)
        return vals[1:k + 1] if null is not None else vals[:k]
    if diag is None:
        diag = mat.diagonal()
    block = max(k + 2, 4)
    x = np.random.default_rng(0).standard_normal((n, block))
    y = None if null is None else (np.asarray(null, dtype=float) / np.linalg.norm(null))[:, None]
    precond = sp.diags(1.0 / np.maximum(np.abs(diag), 1e-300))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # LOBPCG warns when it stops at maxiter with a usable answer
        vals, _ = spla.lobpcg(mat, x, Y=y, M=precond, largest=False, tol=1e-10, maxiter=3000)
    return np.sort(vals)[:k]
