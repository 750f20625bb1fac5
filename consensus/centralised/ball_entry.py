"""``T1`` of continuous control: where ``||x(t) - nu 1||`` enters the tolerance ball.

Under continuous control (eq. mg4) ``x(t) = expm(L t) x(0)``, and since ``L 1 = 0`` the
deviation ``z(t) = x(t) - nu 1`` obeys ``z(t0 + s) = expm(L s) z(t0)``. The sampled
search (:func:`consensus.centralised.simulate.continuous_T1`) brackets the entry of every
run between two samples; this module pins it down, for all the runs of a window at once:

* :func:`deviation_propagator` -- ``s -> expm(L s) Z`` for many runs, each at its own
  ``s``: from the eigen decomposition ``L = V diag(w) V^-1`` when ``V`` is well
  conditioned (one decomposition per search; each evaluation is then ``exp(w s)``, a
  product and a norm, with no LAPACK call; ``apply.samples`` gives a window's every
  sample so, and the search then needs no ``scipy.linalg``), else one ``expm`` (dense) or
  ``expm_multiply`` (sparse) per run and evaluation;
* :func:`bracketed_roots` -- a vectorised regula falsi with the Illinois modification
  and a bisection safeguard, which keeps every bracket and shrinks it to
  ``xtol + rtol |t|``.

The root of ``||z(s)|| - tol`` is the exact entry of the exponential-polynomial
``||V e^{w s} c||``; no time grid is involved beyond the bracketing samples.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["deviation_propagator", "bracketed_roots", "EIG_CONDITION"]

#: The eigen decomposition evaluates ``expm(L s) z`` when the eigenvector matrix's
#: condition (Frobenius norms of ``V`` and ``V^-1``) is at most this: its error is then
#: about ``eps * EIG_CONDITION * ||z||`` near the ball, where ``||z|| ~ tol``, below the
#: error of the samples that bracket the root (``eps * ||x||`` with ``||x|| ~ 1 / tol``
#: times larger than ``||z||``). A defective or nearly defective ``L`` (a directed path)
#: takes the matrix exponential instead.
EIG_CONDITION = 1e4


def deviation_propagator(lap):
    """``apply(S, Z) -> expm(L S[r]) Z[:, r]`` for each column ``r`` (``Z``: ``(m, R)``).

    Parameters
    ----------
    lap : ndarray or scipy.sparse matrix
        The Laplacian ``L`` (``x' = L x``).

    Returns
    -------
    callable
        ``apply(S, Z)``, ``S`` of shape ``(R,)``, returning a real ``(m, R)`` array.
    """
    if not sp.issparse(lap):
        L = np.asarray(lap, dtype=float)
        try:
            w, V = np.linalg.eig(L)
            Vi = np.linalg.inv(V)
        except np.linalg.LinAlgError:
            V = None
        if V is not None and np.all(np.isfinite(Vi)) \
                and np.linalg.norm(V) * np.linalg.norm(Vi) <= EIG_CONDITION:
            real = bool(np.all(w.imag == 0))
            if real:
                w, V, Vi = w.real, V.real, Vi.real

            def apply(S, Z):
                C = Vi @ Z                                   # (m, R) modal coordinates
                out = V @ (np.exp(np.multiply.outer(w, S)) * C)
                return out if real else out.real

            def samples(S, Z):
                """``expm(L S[j]) Z`` for every instant ``S[j]``: shape ``(len(S), m, R)``.

                Summed mode by mode in numpy's elementwise operations, not one BLAS
                product of ``m x (len(S) R)``: a product that large is split over
                OpenBLAS's threads (and a run's bits then depend on how many runs share
                the batch and on the thread count: a dask worker has one)."""
                C = Vi[:, 0, None] * Z[0]
                for k in range(1, len(w)):
                    C = C + Vi[:, k, None] * Z[k]                 # (m, R) modal coordinates
                E = np.exp(np.multiply.outer(w, S))                 # (m, n)
                out = np.zeros((len(S), len(w), Z.shape[1]), dtype=E.dtype)
                for k in range(len(w)):
                    out += np.multiply.outer(E[k], C[k])[:, None, :] * V[None, :, k, None]
                return out if real else out.real

            apply.samples = samples      # the modal form: the sampled search uses it too
            return apply

    from scipy.linalg import expm
    from scipy.sparse.linalg import expm_multiply

    def apply(S, Z):
        out = np.empty(Z.shape)
        for r, s in enumerate(S):
            out[:, r] = expm_multiply(lap * s, Z[:, r]) if sp.issparse(lap) \
                else expm(lap * s) @ Z[:, r]
        return out

    return apply


def bracketed_roots(f, a, b, fa, fb, xtol=1e-14, rtol=4 * np.finfo(float).eps,
                    maxiter=200):
    """Roots of ``f`` in the brackets ``[a_r, b_r]``, all runs at once.

    ``f(T, idx)`` returns the values at ``T`` of the runs ``idx`` (so only the runs still
    searching are evaluated); ``fa > 0 >= fb`` (or the reverse) brackets each root. Each
    step takes the regula-falsi point of the bracket, the retained end's value halved
    when the same end is kept twice (Illinois), and a bisection when two steps have not
    halved the bracket. A run stops when its bracket is at most ``xtol + rtol |t|``
    wide, or ``f`` is exactly 0.

    Returns
    -------
    ndarray
        Per run, the end of its final bracket on ``fb``'s side (where ``f`` has ``fb``'s
        sign: inside the ball for :func:`~consensus.centralised.simulate.continuous_T1`),
        or the exact zero.
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    fa, fb = np.array(fa, dtype=float), np.array(fb, dtype=float)
    R = len(a)
    side = np.zeros(R, dtype=np.int8)          # which end the last step moved: -1 a, +1 b
    width1 = np.abs(b - a)                     # the bracket's width one and two steps ago
    width2 = 2 * width1
    bisect = np.zeros(R, dtype=bool)
    todo = np.flatnonzero(np.abs(b - a) > xtol + rtol * np.abs(b))
    for _ in range(maxiter):
        if not len(todo):
            break
        A, B, FA, FB = a[todo], b[todo], fa[todo], fb[todo]
        with np.errstate(divide="ignore", invalid="ignore"):
            X = B - FB * (B - A) / (FB - FA)
        mid = A + (B - A) / 2
        bad = bisect[todo] | ~((X > np.minimum(A, B)) & (X < np.maximum(A, B)))
        X = np.where(bad, mid, X)
        FX = np.asarray(f(X, todo), dtype=float)
        zero = FX == 0
        same_b = (FX > 0) == (FB > 0)            # X is on b's side: it becomes b
        a_new = np.where(same_b, A, X)
        b_new = np.where(same_b, X, B)
        fa_new = np.where(same_b, np.where(side[todo] == 1, FA / 2, FA), FX)
        fb_new = np.where(same_b, FX, np.where(side[todo] == -1, FB / 2, FB))
        side[todo] = np.where(same_b, 1, -1)
        a[todo], b[todo], fa[todo], fb[todo] = a_new, b_new, fa_new, fb_new
        b[todo[zero]] = X[zero]
        w = np.abs(b_new - a_new)
        bisect[todo] = w > width2[todo] / 2
        width2[todo], width1[todo] = width1[todo], w
        done = zero | (w <= xtol + rtol * np.abs(b_new))
        todo = todo[~done]
    return b
