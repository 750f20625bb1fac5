"""Small linear-algebra helpers that work on dense arrays and sparse matrices.

Everything here delegates to numpy / scipy; the helpers only choose between a
dense and a sparse method by size. Dense problems (up to :data:`DENSE_LIMIT`)
take numpy's own LAPACK (``numpy.linalg.eigvalsh``: ``syevd``, which for
eigenvalues alone is the same ``sytrd`` + ``sterf`` as scipy's ``syevr``);
``scipy.sparse.linalg`` (and with it ``scipy.linalg``, 60-80 ms of start-up,
issue 20) is imported only by the sparse methods of large graphs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ["left_null_vector", "solve_left_null", "LeftNullVector", "sym_eigvals", "smallest_eigs",
           "spectral_norm", "is_symmetric", "DENSE_LIMIT", "FILL_BUDGET"]

#: Up to this size, eigen-problems and null vectors use dense LAPACK.
DENSE_LIMIT = 1500
#: A sparse factor (xi, shift-invert) may hold at most this many times nnz of its matrix.
FILL_BUDGET = 20.0
#: Power iteration's first try: at most this many mat-vecs, and it gives up at once
#: when its observed rate says it would need more.
_POWER_TRY = 5_000


@dataclass(frozen=True)
class LeftNullVector:
    """A normalised left null vector and how it was found.

    Attributes
    ----------
    xi : ndarray
        ``xi^T L = 0``, ``sum(xi) = 1`` (Lemma 1).
    method : str
        ``"dense"`` (LAPACK solve), ``"power"`` (power iteration), ``"lu"``
        (sparse LU of the deflated system), ``"gmres"`` (GMRES on it,
        preconditioned by the incomplete factor), ``"power (slow)"``
        (power iteration run to ``max_iter``) or ``"lu (no budget)"`` (the
        last resort: the full sparse LU, however much it fills in).
    residual : float
        The achieved ``||L^T xi||_2``.
    """

    xi: np.ndarray
    method: str
    residual: float


def left_null_vector(lap, *, tol: float = 1e-13, max_iter: int = 200_000) -> np.ndarray:
    """Normalised left null vector ``xi`` of an irreducible Laplacian (see :func:`solve_left_null`).

    >>> left_null_vector(np.array([[-1., 1.], [2., -2.]]))
    array([0.66666667, 0.33333333])
    """
    return solve_left_null(lap, tol=tol, max_iter=max_iter).xi


def solve_left_null(lap, *, tol: float = 1e-13, max_iter: int = 200_000,
                    fill_budget: float = FILL_BUDGET) -> LeftNullVector:
    """Solve ``xi^T L = 0``, ``sum(xi) = 1`` for an irreducible Laplacian (Lemma 1).

    The method follows the graph. Small matrices (up to :data:`DENSE_LIMIT`)
    take a dense solve with the normalisation replacing one equation. Large
    sparse ones first try power iteration on the stochastic matrix
    ``P = I + L / (1.05 max_i(-L_ii))``: graphs that mix fast (random
    digraphs, expanders) converge in a few hundred mat-vecs, where a sparse
    LU fills in catastrophically (measured: 268 s against 0.13 s at
    20,000 agents). The iteration gives up as soon as its observed rate
    predicts more than a few thousand mat-vecs; graphs that mix slowly
    (rings, chains, lattices) have small separators, so the system with the
    normalisation ``xi_n = 1`` put in, ``L^T`` without its last row and
    column (a non-singular M-matrix), is factored with a COLAMD ordering
    under a fill budget (the factor holds at most ``fill_budget`` times
    ``nnz(L)``; beyond it the factor is incomplete). The bordered system
    ``[[L^T, 1], [1^T, 0]]`` would do too, but its dense row and column cost
    6 s against 0.3 s at 10^5 agents (ring with chords). An incomplete
    factor preconditions GMRES on the same system; if that fails too, power
    iteration runs to ``max_iter``, and last the full LU answers, however slow.

    Parameters
    ----------
    lap : ndarray or sparse matrix, shape (n, n)
        An irreducible Laplacian (zero row sums, non-negative off-diagonal).
    tol : float
        Power iteration stops when ``||L^T v|| <= tol max_i(-L_ii) ||v||``;
        a solve is accepted when its residual is as small.
    max_iter : int
        Mat-vecs of the last-resort power iteration.
    fill_budget : float
        Largest ``nnz(factor) / nnz(L)`` of the sparse LU.

    Returns
    -------
    LeftNullVector
        ``xi``, the method that found it and the achieved ``||L^T xi||``.

    Examples
    --------
    >>> sol = solve_left_null(np.array([[-1., 1.], [2., -2.]]))
    >>> sol.method, bool(sol.residual < 1e-15)
    ('dense', True)
    """
    n = lap.shape[0]
    if n == 1:
        return LeftNullVector(np.ones(1), "dense", 0.0)
    if not sp.issparse(lap) or n <= DENSE_LIMIT:
        dense = lap.toarray() if sp.issparse(lap) else np.asarray(lap, dtype=float)
        mat = dense.T.copy()
        mat[-1, :] = 1.0
        rhs = np.zeros(n)
        rhs[-1] = 1.0
        return _finish(dense, np.linalg.solve(mat, rhs), "dense")
    lap = sp.csr_matrix(lap, dtype=float)
    scale = float(np.max(-lap.diagonal()))
    v = _power_left_null(lap, tol=tol, max_iter=min(max_iter, _POWER_TRY), give_up=True)
    if v is not None:
        return _finish(lap, v, "power")
    accept = 10.0 * tol * scale / np.sqrt(n)   # about tol * scale * ||xi||, xi ~ 1/n
    found = _deflated_solve(lap, fill_budget, accept)
    if found is not None:
        return _finish(lap, *found)
    v = _power_left_null(lap, tol=tol, max_iter=max_iter)
    if v is not None:
        return _finish(lap, v, "power (slow)")
    import scipy.sparse.linalg as spla

    mat, rhs = _deflated(lap)
    return _finish(lap, np.append(spla.splu(mat, permc_spec="COLAMD").solve(rhs), 1.0),
                   "lu (no budget)")


def _finish(lap, xi, method) -> LeftNullVector:
    xi = np.where(np.abs(xi) < 1e-300, 0.0, xi)
    xi = xi / xi.sum()
    return LeftNullVector(xi, method, float(np.linalg.norm(lap.T @ xi)))


def _deflated(lap):
    """``(A, b)``: ``xi^T L = 0`` with ``xi_n = 1`` is ``A xi[:-1] = b``.

    ``A`` is ``L^T`` without its last row and column, a proper principal
    submatrix of an irreducible Laplacian's transpose: ``-A`` is a
    non-singular M-matrix, diagonally dominant by columns, so its LU needs
    no pivoting for stability and keeps the graph's sparsity.
    """
    n = lap.shape[0]
    mt = lap.T.tocsc()
    return mt[:n - 1, :n - 1].tocsc(), -mt[:n - 1, n - 1].toarray().ravel()


def _deflated_solve(lap, fill_budget, accept):
    """``(xi, method)`` from the deflated system, or None (see :func:`solve_left_null`)."""
    import scipy.sparse.linalg as spla

    mat, rhs = _deflated(lap)

    def found(y):
        xi = np.append(y, 1.0)
        ok = np.all(np.isfinite(xi)) and xi.sum() != 0
        return ok and np.linalg.norm(lap.T @ (xi / xi.sum())) <= accept, xi

    # SuperLU's ILU with no drop tolerance is the exact LU until the fill bound
    # stops it; then it keeps the largest entries of each column (an incomplete factor).
    try:
        fac = spla.spilu(mat, drop_tol=0.0, fill_factor=fill_budget, permc_spec="COLAMD")
    except RuntimeError:   # an exactly singular pivot of the incomplete factor
        return None
    ok, xi = found(fac.solve(rhs))
    if ok:
        return xi, "lu"
    pre = spla.LinearOperator(mat.shape, matvec=fac.solve, dtype=float)
    y, _ = spla.gmres(mat, rhs, M=pre, rtol=1e-14, atol=0.0, restart=50, maxiter=20)
    ok, xi = found(y)
    return (xi, "gmres") if ok else None


def _power_left_null(lap, *, tol, max_iter, give_up=False):
    """Power iteration for ``xi`` (unnormalised), or None when it has not converged.

    With ``give_up``, it stops early once the rate observed so far predicts
    more than ``max_iter`` iterations.
    """
    dmax = float(np.max(-lap.diagonal()))
    if dmax <= 0:
        return None
    pt = (sp.identity(lap.shape[0], format="csr") + lap / (1.05 * dmax)).T.tocsr()
    lt = lap.T.tocsr()
    v = np.full(lap.shape[0], 1.0 / lap.shape[0])
    seen = {}                      # iteration -> residual (for the rate estimate)
    for it in range(max_iter):
        v = pt @ v
        if it % 25 == 0:
            v /= v.sum()
            res = np.linalg.norm(lt @ v) / (dmax * np.linalg.norm(v))
            if res <= tol:
                return v
            if give_up and it % 200 == 0 and it >= 200:
                half = seen.get(it // 2)
                if half is not None and res < half:
                    rate = (res / half) ** (1.0 / (it - it // 2))
                    if it + np.log(tol / res) / np.log(rate) > max_iter:
                        return None
                elif half is not None:
                    return None     # no progress over the last half
            seen[it] = res
    return None


def sym_eigvals(mat, which: str = "all", k: int = 1) -> np.ndarray:
    """Eigenvalues of a symmetric matrix, ascending.

    ``which="all"`` returns all of them (dense). For large sparse matrices
    ``which="LA"`` / ``"SA"`` returns the ``k`` largest / smallest through
    ``scipy.sparse.linalg.eigsh``.
    """
    if which == "all" or not sp.issparse(mat) or mat.shape[0] <= DENSE_LIMIT:
        if sp.issparse(mat) and mat.shape[0] > DENSE_LIMIT:
            from .memory import dense_bytes, require

            n = mat.shape[0]
            require(dense_bytes(n), f"all {n} eigenvalues (a dense {n} x {n} problem)")
        dense = mat.toarray() if sp.issparse(mat) else np.asarray(mat)
        vals = np.linalg.eigvalsh(dense)
        if which == "LA":
            return vals[-k:]
        if which == "SA":
            return vals[:k]
        return vals
    import scipy.sparse.linalg as spla

    vals = spla.eigsh(mat, k=k, which=which, return_eigenvectors=False, tol=1e-10)
    return np.sort(vals)


def is_symmetric(mat) -> bool:
    """Whether ``mat`` equals its transpose exactly (dense array or sparse matrix)."""
    if sp.issparse(mat):
        return mat.shape[0] == mat.shape[1] and (mat != mat.T).nnz == 0
    mat = np.asarray(mat)
    return mat.ndim == 2 and mat.shape[0] == mat.shape[1] and bool(np.array_equal(mat, mat.T))


def spectral_norm(mat) -> float:
    """The induced 2-norm ``||M||`` (largest singular value), by a symmetric solver.

    A symmetric ``M`` has ``||M|| = max |eig(M)|``: LAPACK's ``syevr`` (dense)
    or Lanczos (``eigsh``, large sparse). Otherwise ``||M||^2`` is the largest
    eigenvalue of the symmetric ``M M^T``: dense up to :data:`DENSE_LIMIT`
    (about 2.5x faster than an SVD at 1,000 agents, the same value to round-off),
    ``svds`` (Lanczos on ``M^T M``) above.

    >>> spectral_norm(np.array([[-1., 1.], [1., -1.]]))
    2.0
    >>> round(spectral_norm(np.array([[0., 2.], [0., 0.]])), 12)
    2.0
    """
    n = mat.shape[0]
    symmetric = is_symmetric(mat)
    if not sp.issparse(mat) or n <= DENSE_LIMIT:
        dense = mat.toarray() if sp.issparse(mat) else np.asarray(mat, dtype=float)
        if symmetric:
            vals = np.linalg.eigvalsh(dense)
            return float(max(abs(vals[0]), abs(vals[-1])))
        # all of the Gram matrix's eigenvalues, the top one kept (scipy's syevr could find
        # it alone, but fails on a top eigenvalue of high multiplicity, K_44's block)
        top = np.linalg.eigvalsh(dense @ dense.T)[-1]
        return float(np.sqrt(max(top, 0.0)))
    import scipy.sparse.linalg as spla

    if symmetric:
        val = spla.eigsh(mat, k=1, which="LM", return_eigenvectors=False, tol=1e-10)
        return float(abs(val[0]))
    val = spla.svds(mat, k=1, return_singular_vectors=False, tol=1e-10)
    return float(val[0])


def smallest_eigs(mat, k: int = 1, null=None, diag=None, *, slow_mixing: bool = False,
                  fill_budget: float = FILL_BUDGET) -> np.ndarray:
    """The ``k`` smallest eigenvalues of a symmetric positive semi-definite matrix.

    ``null`` (optional) is a known null vector, such as ``1`` for the
    symmetrised Laplacians of the paper; its eigenvalue 0 is left out, so
    ``smallest_eigs(-R, 1, null=ones)`` is ``lambda_2``. Small matrices use
    dense LAPACK. Large sparse ones (or a ``LinearOperator``, with ``diag``
    its diagonal) use LOBPCG constrained to the orthogonal complement of
    ``null``. It starts with a Jacobi preconditioner, which converges fast
    on graphs that mix fast (random digraphs), where a factorisation fills
    in for minutes (measured: shift-invert 519 s against 0.07 s at
    m = 10^4). When that has not converged after :data:`_LOBPCG_TRY`
    iterations (slow mixing: rings, chains, lattices, whose lambda_2 is
    small), a sparse matrix shifted by ``1e-6 max|diag|`` is factored with
    COLAMD under the fill budget, and shift-invert Lanczos (``eigsh``)
    finds the eigenvalues next to 0 (measured: 4.5 s -> 0.5 s on a
    10^4-agent ring with chords). A factor cut by the budget is no inverse:
    LOBPCG with the Jacobi preconditioner then goes on to 3,000 iterations.
    ``slow_mixing=True`` (known already, e.g. from ``xi``'s method) goes to
    the factorisation at once.
    """
    n = mat.shape[0]
    if isinstance(mat, np.ndarray) or n <= DENSE_LIMIT:   # an operator is neither
        dense = mat.toarray() if sp.issparse(mat) else np.asarray(mat)
        vals = np.linalg.eigvalsh(dense)
        return vals[1:k + 1] if null is not None else vals[:k]
    import scipy.sparse.linalg as spla

    if diag is None:
        diag = mat.diagonal()
    block = max(k + 2, 4)
    x = np.random.default_rng(0).standard_normal((n, block))
    y = None if null is None else (np.asarray(null, dtype=float) / np.linalg.norm(null))[:, None]
    jacobi = sp.diags(1.0 / np.maximum(np.abs(diag), 1e-300))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # LOBPCG warns when it stops at maxiter with a usable answer
        if not sp.issparse(mat):
            vals, _ = spla.lobpcg(mat, x, Y=y, M=jacobi, largest=False, tol=1e-10, maxiter=3000)
            return np.sort(vals)[:k]
        vecs = x
        if not slow_mixing:
            vals, vecs, res = spla.lobpcg(mat, x, Y=y, M=jacobi, largest=False, tol=1e-10,
                                          maxiter=_LOBPCG_TRY, retResidualNormsHistory=True)
            if _lobpcg_converged(res):
                return np.sort(vals)[:k]
        shift = 1e-6 * float(np.max(np.abs(diag)))
        inverse = _shifted_inverse(mat, shift, fill_budget)
        if inverse is not None:
            want = k + (null is not None)
            vals = spla.eigsh(mat, k=want, sigma=-shift, which="LM", OPinv=inverse,
                              return_eigenvectors=False, tol=1e-12)
            vals = np.sort(vals)
            return vals[1:k + 1] if null is not None else vals[:k]
        vals, _ = spla.lobpcg(mat, vecs, Y=y, M=jacobi, largest=False, tol=1e-10, maxiter=3000)
    return np.sort(vals)[:k]


#: LOBPCG iterations with the Jacobi preconditioner before a factorisation is tried.
_LOBPCG_TRY = 100


def _lobpcg_converged(history) -> bool:
    """Whether LOBPCG stopped before its iteration cap (it then met its tolerance)."""
    return len(history) < _LOBPCG_TRY


def _shifted_inverse(mat, shift, fill_budget):
    """``(mat + shift I)^-1`` as an operator, through a sparse LU (COLAMD) under the
    fill budget; None when the factor would hold more (it is then incomplete)."""
    import scipy.sparse.linalg as spla

    n = mat.shape[0]
    shifted = sp.csc_matrix(mat + shift * sp.identity(n))
    try:
        fac = spla.spilu(shifted, drop_tol=0.0, fill_factor=fill_budget, permc_spec="COLAMD")
    except RuntimeError:
        return None
    probe = np.random.default_rng(1).standard_normal(n)
    if not np.linalg.norm(shifted @ fac.solve(probe) - probe) <= 1e-8 * np.linalg.norm(probe):
        return None   # the fill budget cut entries: not an inverse
    return spla.LinearOperator((n, n), matvec=fac.solve, dtype=float)
