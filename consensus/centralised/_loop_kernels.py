"""Kernels of the compiled event loop (:mod:`consensus.centralised.compiled`).

This file is loaded twice by :func:`consensus.centralised.compiled.kernels`: once as
plain Python (the reference twin) and, when numba is installed, once with every
function compiled by ``numba.njit``. Both variants run this one source, so they
take the same branches and do the same IEEE operations in the same order; the
tests check that they give identical event times, statuses and ``T1``
(``tests/centralised/test_compiled.py``). It is one file on purpose: numba compiles a
function together with the functions it calls from its own module's globals, and
the loader loads this module by path, twice, under two names.

What it computes is :func:`consensus.centralised.event_loop.run_events`, the paper's
event loop, one run at a time: between instants the control is held, so
``e(t_k + s) = e(t_k) + s L e(t_k)`` exactly (eq. xs); the rule's closed-form root
gives the next instant (Theorems 5, 7, 6, 8, 9, Corollaries 3-6, and the
event-triggered Theorems 1, 4, Corollaries 1, 2 through their monitored quadratic),
``T1`` is the first entry into the ball ``||e|| <= tol`` on the segment. The state
is kept in deviation coordinates ``e = x - nu 1`` with a power-of-two exponent per
SCC, exactly as the numpy loop keeps it (see that module's docstring); the
multiprecision oracle keeps its own path there.

State of run ``r`` between calls (so that a caller can run it in chunks and stop it
at a deadline): ``Y[r]`` (mantissas), ``P[r]`` (per-SCC exponents), ``F[r]`` (floats,
columns ``F_*`` below) and ``I[r]`` (integers, columns ``I_*``).
"""

import math

import numpy as np

USE_NUMBA = globals().get("USE_NUMBA", False)

if USE_NUMBA:  # pragma: no cover - exercised when numba is installed
    import numba

    def _jit(fn):
        return numba.njit(cache=True, nogil=True)(fn)
else:
    def _jit(fn):
        return fn

INF = math.inf
EPS = 2.220446049250313e-16
TANGENT = 16.0 * EPS
LO = 2.0 ** -64
HI = 2.0 ** 64
GEOMETRIC = 12

# rule kinds
K_ERR = 0        # Theorems 5, 7 (error norm, closed form)
K_ERR_MON = 1    # Theorems 1, 4 (error norm, monitored)
K_LYA = 2        # Corollaries 3, 6 (Lyapunov derivative, closed form)
K_LYA_MON = 3    # Corollaries 1, 2 (monitored)
K_SIMPLE = 4     # Theorems 6, 8
K_COR4 = 5       # Corollary 4
K_CONST = 6      # Theorem 9, Corollary 5: a fixed interval
K_DIM_MON = 7    # Dimarogonas et al., eq. (6) monitored
K_DIM_SELF = 8   # Dimarogonas et al., eq. (13)

# statuses (index into consensus.centralised.event_loop.STOPS, plus one)
RUNNING = 0
S_CONVERGED = 1
S_T_END = 2
S_SETTLED = 3
S_ZENO = 4
S_MAX_EVENTS = 5
S_BUDGET = 6
S_OVERFLOW = 7

# float state columns
F_T = 0
F_T1 = 1
F_STOP = 2
F_GMIN = 3
F_GMAX = 4
F_GSUM = 5
F_PREV = 6
F_ACC = 7
F_MRUN = 8
F_TFIN = 9
NF = 10

# integer state columns
I_NTOT = 0
I_NUP = 1
I_TINY = 2
I_SHRINK = 3
I_T1KNOWN = 4
I_SCALED = 5
I_PASSES = 6
I_STATUS = 7
I_INIT = 8
NI = 9


# ------------------------------------------------------------------ scalars
@_jit
def ldexp(x, n):
    """``x 2^n`` (C's ldexp: +-inf on overflow, never an exception)."""
    if n == 0:
        return x
    if n > 0 and x == x and x != 0.0 and not math.isinf(x):
        if math.frexp(x)[1] + n > 1024:
            return math.copysign(INF, x)
    return math.ldexp(x, int(n))


@_jit
def first_crossing(A, B, C):
    """Smallest ``s > 0`` where ``A s^2 + B s + C`` becomes positive
    (:func:`consensus.centralised.roots.first_crossing_scalar`, the same branches)."""
    if C < 0:
        if A > 0 or (A == 0 and B > 0) or (A < 0 and B > 0):
            disc = B * B - 4 * A * C
            if A < 0 and disc <= TANGENT * (B * B + 4 * abs(A * C)):
                return INF
            sq = math.sqrt(disc if disc > 0 else 0.0)
            if B >= 0:
                r = 2 * C / (-B - sq)
            else:
                r = (-B + sq) / (2 * A)
            if r < 0:
                return 0.0
            return r
        return INF
    if C == 0:
        if B > 0 or (B == 0 and A > 0):
            return 0.0
        if B < 0 and A > 0:
            return -B / A
        return INF
    return 0.0


@_jit
def _nanmin(best, v):
    """``min`` that propagates NaN (numpy's ``min``)."""
    if best != best or v != v:
        return math.nan
    return v if v < best else best


# ------------------------------------------------------------------ vectors
@_jit
def _block_products(indptr, indices, data, same, x, out_block, out_full, full):
    """``out_block = L_block x``; with ``full`` also ``out_full = L x`` (same pass)."""
    m = len(x)
    for i in range(m):
        a = 0.0
        b = 0.0
        for q in range(indptr[i], indptr[i + 1]):
            if same[q]:
                a += data[q] * x[indices[q]]
            else:
                b += data[q] * x[indices[q]]
        out_block[i] = a
        if full:
            out_full[i] = a + b


@_jit
def _control(indptr, indices, data, same, block_of, Y, P, sig, scaled, E, Le, U, K1):
    """The held control, per SCC in a scale of its own.

    ``E^k = y^k 2^{p_k - sigma_k}``, ``Le = L_block E`` and ``U = L_block E + sum_j
    L^{k,j} y^j 2^{p_j - sigma_k}`` (the cross-SCC input in SCC k's scale). Without
    exponents ``E = y`` and ``U = L y``.
    """
    m = len(Y)
    if K1:  # one SCC: u = L e, and L_block e is u itself (Le is U)
        _matvec(indptr, indices, data, E, U)
        return
    if scaled:
        for i in range(m):
            b = block_of[i]
            E[i] = ldexp(Y[i], P[b] - sig[b])
    for i in range(m):
        a = 0.0
        c = 0.0
        bi = block_of[i]
        for q in range(indptr[i], indptr[i + 1]):
            j = indices[q]
            if same[q]:
                a += data[q] * E[j]
            elif scaled:
                bj = block_of[j]
                c += ldexp(data[q] * Y[j], P[bj] - sig[bi])
            else:
                c += data[q] * Y[j]
        Le[i] = a
        U[i] = a + c


@_jit
def _matvec(indptr, indices, data, x, out):
    m = len(x)
    for i in range(m):
        a = 0.0
        for q in range(indptr[i], indptr[i + 1]):
            a += data[q] * x[indices[q]]
        out[i] = a


@_jit
def _dot(a, b):
    """``a . b`` in four interleaved partial sums (a fixed order: the same in both backends,
    and four independent additions per step instead of one chain)."""
    n = len(a)
    n4 = n - n % 4
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for i in range(0, n4, 4):
        s0 += a[i] * b[i]
        s1 += a[i + 1] * b[i + 1]
        s2 += a[i + 2] * b[i + 2]
        s3 += a[i + 3] * b[i + 3]
    for i in range(n4, n):
        s0 += a[i] * b[i]
    return (s0 + s1) + (s2 + s3)


@_jit
def _advance_dot(y, e, u, tau, w):
    """``y = e + tau u`` and then ``y . w`` as :func:`_dot` sums it (one pass)."""
    n = len(y)
    n4 = n - n % 4
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for i in range(0, n4, 4):
        a0 = e[i] + tau * u[i]
        a1 = e[i + 1] + tau * u[i + 1]
        a2 = e[i + 2] + tau * u[i + 2]
        a3 = e[i + 3] + tau * u[i + 3]
        y[i] = a0
        y[i + 1] = a1
        y[i + 2] = a2
        y[i + 3] = a3
        s0 += a0 * w[i]
        s1 += a1 * w[i + 1]
        s2 += a2 * w[i + 2]
        s3 += a3 * w[i + 3]
    for i in range(n4, n):
        a0 = e[i] + tau * u[i]
        y[i] = a0
        s0 += a0 * w[i]
    return (s0 + s1) + (s2 + s3)


@_jit
def _advance_jitter_dot(y, e, u, tau, f, w):
    """``y = (e + tau u) f`` entrywise (the noise twin's step with its jitter factors ``f``)
    and then ``y . w`` as :func:`_dot` sums it (one pass)."""
    n = len(y)
    n4 = n - n % 4
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for i in range(0, n4, 4):
        a0 = (e[i] + tau * u[i]) * f[i]
        a1 = (e[i + 1] + tau * u[i + 1]) * f[i + 1]
        a2 = (e[i + 2] + tau * u[i + 2]) * f[i + 2]
        a3 = (e[i + 3] + tau * u[i + 3]) * f[i + 3]
        y[i] = a0
        y[i + 1] = a1
        y[i + 2] = a2
        y[i + 3] = a3
        s0 += a0 * w[i]
        s1 += a1 * w[i + 1]
        s2 += a2 * w[i + 2]
        s3 += a3 * w[i + 3]
    for i in range(n4, n):
        a0 = (e[i] + tau * u[i]) * f[i]
        y[i] = a0
        s0 += a0 * w[i]
    return (s0 + s1) + (s2 + s3)


@_jit
def _dot3(a, w, b):
    """``sum_i a_i w_i b_i`` (``(a_i w_i) b_i``), four interleaved partial sums as :func:`_dot`."""
    n = len(a)
    n4 = n - n % 4
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for i in range(0, n4, 4):
        s0 += a[i] * w[i] * b[i]
        s1 += a[i + 1] * w[i + 1] * b[i + 1]
        s2 += a[i + 2] * w[i + 2] * b[i + 2]
        s3 += a[i + 3] * w[i + 3] * b[i + 3]
    for i in range(n4, n):
        s0 += a[i] * w[i] * b[i]
    return (s0 + s1) + (s2 + s3)


@_jit
def _max_abs(a):
    mx = 0.0
    for i in range(len(a)):
        v = abs(a[i])
        if v > mx or v != v:
            mx = v
    return mx


# ------------------------------------------------------------------ the rules
@_jit
def _monitored_violation(kind, K, block_of, xi, indptr, indices, data, same, E, U, s, T, LT,
                         D, psi, g, sg2, nl2, out0, out1):
    """Residuals of the monitored condition at ``e + s u`` per SCC (two polynomials for the
    absolute value of Corollaries 1/2), into ``out0`` (and ``out1``)."""
    m = len(E)
    for i in range(m):
        T[i] = E[i] + s * U[i]
    for k in range(K):
        out0[k] = 0.0
        out1[k] = 0.0
    if kind == K_ERR_MON:
        _block_products(indptr, indices, data, same, T, LT, LT, False)
        # ||e_k - e_t||^2 per SCC into out0, q3 = e_t^T Q e_t into D[:K]
        for k in range(K):
            D[k] = 0.0
        for i in range(m):
            b = block_of[i]
            d = E[i] - T[i]
            out0[b] += d * d
            D[b] += T[i] * xi[i] * LT[i]
        for k in range(K):
            out0[k] = out0[k] + psi[k] * D[k]
    elif kind == K_LYA_MON:
        _block_products(indptr, indices, data, same, T, LT, LT, False)
        q3 = out1  # q3 per SCC in out1, lhs in out0, then the two branches of |lhs|
        for i in range(m):
            D[i] = E[i] - T[i]
        for i in range(m):
            b = block_of[i]
            q3[b] += T[i] * xi[i] * LT[i]
        _block_products(indptr, indices, data, same, D, LT, LT, False)
        for i in range(m):
            b = block_of[i]
            out0[b] += T[i] * xi[i] * LT[i]
        for k in range(K):
            lhs = out0[k]
            q = q3[k]
            out0[k] = lhs + g * q
            out1[k] = -lhs + g * q
    else:  # K_DIM_MON: one SCC, the whole graph
        _matvec(indptr, indices, data, T, LT)
        ee = 0.0
        ll = 0.0
        for i in range(m):
            d = E[i] - T[i]
            ee += d * d
            ll += LT[i] * LT[i]
        out0[0] = ee - sg2 * ll / nl2


@_jit
def _interval(kind, K, block_of, xi, active, indptr, indices, data, same, E, Le, U, W, BW,
              gamma, psi, const, h):
    """The exact time to the next instant from ``(e, u = L e)`` (the rules' ``intervals``)."""
    m = len(E)
    if kind == K_CONST:
        return const
    if kind == K_COR4:
        den = _dot(U, U)
        num = -_dot(E, U)
        if den > 0:
            return gamma * (num / den)
        return gamma * INF
    if kind == K_SIMPLE and K == 1:
        # -e^T Xi L e / (L e)^T Xi L e  (Theorem 6; Theorem 8 with one SCC)
        if not active[0]:
            return INF
        num = _dot3(Le, xi, E)
        den = _dot3(Le, xi, Le)
        return gamma * _nanmin(INF, -num / den if den > 0 else INF)
    if kind == K_SIMPLE:
        num = BW[0]
        den = BW[1]
        for k in range(K):
            num[k] = 0.0
            den[k] = 0.0
        for i in range(m):
            b = block_of[i]
            xl = xi[i] * Le[i]
            num[b] += E[i] * xl
            den[b] += Le[i] * xl
        best = INF
        for k in range(K):
            if not active[k]:
                continue
            tk = -num[k] / den[k] if den[k] > 0 else INF
            best = _nanmin(best, tk)
        return gamma * best
    if kind == K_DIM_SELF:
        Lu = W[3]
        _matvec(indptr, indices, data, U, Lu)
        uu = _dot(U, U)
        uLu = _dot(U, Lu)
        LuLu = _dot(Lu, Lu)
        s2 = gamma * gamma
        A = uu * (const * const) - s2 * LuLu
        B = -2 * s2 * uLu
        C = -s2 * uu
        if not active[0]:
            return INF
        return _nanmin(INF, first_crossing(A, B, C))
    if kind == K_ERR or kind == K_LYA:
        Lu = W[3]
        _block_products(indptr, indices, data, same, U, Lu, Lu, False)
        uu = BW[0]
        uQu = BW[1]
        eGu = BW[2]
        uGe = BW[3]
        eQe = BW[4]
        if K == 1:
            uQu[0] = _dot3(U, xi, Lu)
            eQe[0] = _dot3(E, xi, Le)
            eGu[0] = _dot3(E, xi, Lu)
            uGe[0] = _dot3(U, xi, Le)
            uu[0] = _dot(U, U)
        for k in range(K if K > 1 else 0):
            uu[k] = 0.0
            uQu[k] = 0.0
            eGu[k] = 0.0
            uGe[k] = 0.0
            eQe[k] = 0.0
        for i in range(m if K > 1 else 0):
            b = block_of[i]
            xU = xi[i] * U[i]
            xE = xi[i] * E[i]
            uQu[b] += xU * Lu[i]
            eQe[b] += xE * Le[i]
            eGu[b] += xE * Lu[i]
            uGe[b] += xU * Le[i]
            uu[b] += U[i] * U[i]
        best = INF
        for k in range(K):
            if not active[k]:
                continue
            uQe = 0.5 * (eGu[k] + uGe[k])
            if kind == K_ERR:
                p = psi[k]
                best = _nanmin(best, first_crossing(uu[k] + p * uQu[k], 2.0 * p * uQe, p * eQe[k]))
            else:
                g = gamma
                C = g * eQe[k]
                best = _nanmin(best, first_crossing((g - 1.0) * uQu[k], -eGu[k] + 2 * g * uQe, C))
                best = _nanmin(best, first_crossing((g + 1.0) * uQu[k], eGu[k] + 2 * g * uQe, C))
        return best
    # monitored: the condition itself at s = 0, h, 2h, interpolated (a quadratic in s)
    npoly = 2 if kind == K_LYA_MON else 1
    sg2 = gamma * gamma
    nl2 = const * const
    for j in range(3):
        _monitored_violation(kind, K, block_of, xi, indptr, indices, data, same, E, U, j * h,
                             W[4], W[5], W[6], psi, gamma, sg2, nl2, BW[2 * j], BW[2 * j + 1])
    best = INF
    for k in range(K):
        if not active[k]:
            continue
        for q in range(npoly):
            p0 = BW[q][k]
            p1 = BW[2 + q][k]
            p2 = BW[4 + q][k]
            A = (p2 - 2.0 * p1 + p0) / (2.0 * h * h)
            B = (4.0 * p1 - 3.0 * p0 - p2) / (2.0 * h)
            best = _nanmin(best, first_crossing(A, B, p0))
    return best


# ------------------------------------------------------------------ T1
@_jit
def _ball_entry(K, block_of, E, U, sig, scaled, tol, horizon, Z, Z2):
    """First ``s >= 0`` with ``||e + s u|| <= tol`` (``inf`` if none), as
    :func:`consensus.centralised.event_loop._ball_entries` computes it for one run."""
    m = len(E)
    G = sig[0]
    for k in range(K):
        if sig[k] > G:
            G = sig[k]
    anysig = False
    for k in range(K):
        if sig[k] != 0:
            anysig = True
    if anysig:
        for i in range(m):
            b = block_of[i]
            Z[i] = ldexp(E[i], sig[b] - G)
            Z2[i] = ldexp(U[i], sig[b] - G)
        e = Z
        u = Z2
    else:
        e = E
        u = U
    tolG = ldexp(tol, -G)
    emax = _max_abs(e)
    umax = _max_abs(u)
    if emax - horizon * umax > tolG:
        return INF
    if math.isinf(tolG):
        return 0.0
    tol2 = tolG * tolG
    ee = _dot(e, e)
    if ee <= tol2:
        return 0.0
    uu = _dot(u, u)
    if uu == 0:
        return INF
    s_star = -_dot(e, u) / uu
    if not s_star > 0:
        return INF
    r2 = 0.0
    for i in range(m):
        w = e[i] + s_star * u[i]
        r2 += w * w
    if r2 > tol2:
        return INF
    r = s_star - math.sqrt((tol2 - r2) / uu)
    return r if r > 0.0 else 0.0


# ------------------------------------------------------------------ sizes and scaling
@_jit
def _magnitudes(K, block_of, y, M):
    """``||y||_2`` for ``K = 1``, else ``max |y^k|`` per SCC, into ``M``; returns the max."""
    if K == 1:
        M[0] = math.sqrt(_dot(y, y))
        return M[0]
    for k in range(K):
        M[k] = 0.0
    for i in range(len(y)):
        b = block_of[i]
        v = abs(y[i])
        if v > M[b] or v != v:
            M[b] = v
    mx = M[0]
    for k in range(1, K):
        mx = _nanmax(mx, M[k])
    return mx


@_jit
def _nanmax(a, b):
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


@_jit
def _renormalize(K, block_of, y, p, M):
    """Shift each SCC whose size ``M_k`` left ``[2^-64, 2^64]`` back to about 1 (exact)."""
    shifted = False
    for k in range(K):
        Mk = M[k]
        if Mk > 0 and (Mk < LO or Mk > HI):
            shifted = True
    if not shifted:
        return False
    for k in range(K):
        Mk = M[k]
        if Mk > 0 and (Mk < LO or Mk > HI):
            s = math.frexp(Mk)[1]
            p[k] += s
            M[k] = ldexp(Mk, -s)
            for i in range(len(y)):
                if block_of[i] == k:
                    y[i] = ldexp(y[i], -s)
    return True


@_jit
def _any(p):
    for k in range(len(p)):
        if p[k] != 0:
            return True
    return False


@_jit
def _finish(r, status, tfin, y, p, block_of, nu, F, I, xfin, efin, keep):
    """Record run ``r``'s stop: status, final time and (``keep``) ``e``, ``x = nu 1 + e``."""
    I[r][I_STATUS] = status
    F[r][F_TFIN] = tfin
    if keep:
        for i in range(len(y)):
            e = ldexp(y[i], p[block_of[i]])
            efin[r][i] = e
            xfin[r][i] = nu + e


@_jit
def init_run(r, K, block_of, has_nu, tol, margin, t_end, Y, P, F, I, M):
    """Set up run ``r`` from ``Y[r] = x(0) - nu 1``: ``T1 = 0`` when already inside the
    ball, each SCC's mantissa brought into ``[2^-64, 2^64]``."""
    y = Y[r]
    Fr = F[r]
    Ir = I[r]
    m = len(y)
    Fr[F_T] = 0.0
    Fr[F_T1] = math.nan
    Fr[F_STOP] = t_end
    Fr[F_GMIN] = INF
    Fr[F_GMAX] = -INF
    Fr[F_GSUM] = 0.0
    Fr[F_PREV] = INF
    Fr[F_ACC] = 0.0
    for c in range(NI):
        Ir[c] = 0
    Ir[I_NTOT] = 1
    Ir[I_NUP] = 1
    for k in range(K):
        P[r][k] = 0
    if has_nu:
        # the norm without underflow: scaled by the largest entry
        Mx = 0.0
        mn = 0.0
        mxv = 0.0
        if m:
            mxv = y[0]
            mn = y[0]
            for i in range(m):
                if y[i] > mxv:
                    mxv = y[i]
                if y[i] < mn:
                    mn = y[i]
            Mx = mxv if mxv > -mn else -mn
        safe = Mx if Mx > 0 else 1.0
        s = 0.0
        for i in range(m):
            z = y[i] / safe
            s += z * z
        if Mx * math.sqrt(s) <= tol:
            Fr[F_T1] = 0.0
            Ir[I_T1KNOWN] = 1
            Fr[F_STOP] = t_end if t_end < margin else margin
    # start inside [2^-64, 2^64] per SCC, whatever the scale of x(0): sizes by max |y^k|
    for k in range(K):
        M[k] = 0.0
    for i in range(m):
        b = block_of[i]
        v = abs(y[i])
        if v > M[b]:
            M[b] = v
    pr = P[r]
    if _renormalize(K, block_of, y, pr, M):
        Ir[I_SCALED] = 1 if _any(pr) else 0
    Fr[F_MRUN] = _magnitudes(K, block_of, y, M) if m else 0.0
    Ir[I_INIT] = 1


# ------------------------------------------------------------------ the loop
@_jit
def run_runs(kind, r0, r1, budget, indptr, indices, data, same, block_of, xi, active, pk, pj,
             root_idx, root_xi, K, has_nu, h, gam, psi_all, const_all, t_end, tol, margin,
             max_events, zeno_floor, zeno_patience, Y, P, F, I, nu_all, xfin, efin, keep,
             W, BW, sig, M, log_on, log_t, log_base, rec_idx, rec_every, rec_e, rec_base,
             jit_h, J):
    """Advance runs ``r0 .. r1-1`` in turn, each to its stop, at most ``budget`` events in all.

    Returns the first run not finished (``r1`` when all are): that run stopped at an
    instant, its state in ``Y, P, F, I``; call again to resume it. With ``log_on`` (one
    run) instant ``n`` is written to ``log_t[n - log_base]`` and, every ``rec_every``
    instants, the deviations of the agents ``rec_idx`` to ``rec_e[n // rec_every - rec_base]``.
    With ``jit_h > 0`` every entry of the state is multiplied by ``J[j, i]`` (the
    caller's ``1 + jit_h w``, ``w ~ U[-1, 1]``) after the ``j``-th step of this call (the
    noise twin), in the same pass as the step.
    """
    m = len(Y[r0]) if r0 < r1 else 0
    E = W[0]
    U = W[1]
    K1 = len(pk) == 0 and K == 1  # no cross-SCC entries, one SCC
    Le = U if K1 else W[2]
    done = 0
    nroot = len(root_idx)
    for r in range(r0, r1):
        Fr = F[r]
        Ir = I[r]
        if Ir[I_STATUS] != RUNNING:
            continue
        y = Y[r]
        p = P[r]
        if Ir[I_INIT] == 0:
            init_run(r, K, block_of, has_nu, tol, margin, t_end, Y, P, F, I, M)
        nu = nu_all[r]
        gamma = gam[r]
        const = const_all[r]
        psi = psi_all[r]
        while True:
            if done >= budget:
                return r
            Ir[I_PASSES] += 1
            scaled = Ir[I_SCALED] != 0 and K > 1
            t = Fr[F_T]
            # the held control u = L e, per SCC in a scale of its own
            if scaled:
                for k in range(K):
                    sig[k] = p[k]
                for q in range(len(pk)):
                    if p[pj[q]] > sig[pk[q]]:
                        sig[pk[q]] = p[pj[q]]
                Ev = E
            else:
                for k in range(K):
                    sig[k] = p[k]
                Ev = y
            _control(indptr, indices, data, same, block_of, y, p, sig, scaled, Ev, Le, U, K1)
            tau = _interval(kind, K, block_of, xi, active, indptr, indices, data, same, Ev, Le,
                            U, W, BW, gamma, psi, const, h)
            if tau != tau:  # a quadratic form overflowed: not a time at all
                _finish(r, S_OVERFLOW, t, y, p, block_of, nu, F, I, xfin, efin, keep)
                break
            if not tau >= 0:
                tau = 0.0
            # T1: first entry into the ball ||e(t)|| <= tol on this segment
            stop_at = Fr[F_STOP]
            if has_nu and Ir[I_T1KNOWN] == 0:
                horizon = tau if tau < stop_at - t else stop_at - t
                look = True
                if K == 1 or not scaled:
                    unorm = math.sqrt(_dot(U, U))
                    tol_p = ldexp(tol, -p[0]) if K == 1 else tol
                    if Fr[F_MRUN] - horizon * unorm > tol_p:
                        look = False
                if look:
                    s1 = _ball_entry(K, block_of, Ev, U, sig, scaled, tol, horizon, W[7], W[8])
                    if s1 <= horizon:
                        T1 = t + s1
                        Fr[F_T1] = T1
                        Ir[I_T1KNOWN] = 1
                        if T1 + margin < stop_at:
                            stop_at = T1 + margin
                        Fr[F_STOP] = stop_at
            if stop_at <= t + tau:
                dt = stop_at - t
                for i in range(m):
                    W[6][i] = Ev[i] + dt * U[i]
                if Ir[I_T1KNOWN] != 0:
                    st = S_CONVERGED
                elif not (tau < INF) and has_nu:
                    st = S_SETTLED
                else:
                    st = S_T_END
                _finish(r, st, stop_at, W[6], sig, block_of, nu, F, I, xfin, efin, keep)
                break
            # advance to the next instant (the noise twin: times its factors J[done])
            d = 0.0
            if nroot == m:  # with the root's weighted mean (the same sums as _dot)
                if jit_h > 0:
                    d = _advance_jitter_dot(y, Ev, U, tau, J[done], root_xi)
                else:
                    d = _advance_dot(y, Ev, U, tau, root_xi)
            elif jit_h > 0:
                f = J[done]
                for i in range(m):
                    y[i] = (Ev[i] + tau * U[i]) * f[i]
            else:
                for i in range(m):
                    y[i] = Ev[i] + tau * U[i]
            for k in range(K):
                p[k] = sig[k]
            if nroot == m:  # strongly connected: xi is root_xi in agent order
                for i in range(m):
                    y[i] -= d
            elif nroot:  # the root SCC's xi-weighted mean stays 0
                d = 0.0
                for q in range(nroot):
                    d += y[root_idx[q]] * root_xi[q]
                for q in range(nroot):
                    y[root_idx[q]] -= d
            t = t + tau
            Fr[F_T] = t
            gap = tau
            Ir[I_NTOT] += 1
            n_tot = Ir[I_NTOT]
            done += 1
            if Ir[I_T1KNOWN] == 0 or t <= Fr[F_T1]:
                Ir[I_NUP] += 1
                if gap < Fr[F_GMIN]:
                    Fr[F_GMIN] = gap
                if gap > Fr[F_GMAX]:
                    Fr[F_GMAX] = gap
                Fr[F_GSUM] += gap
            prev = Fr[F_PREV]
            Ir[I_TINY] = Ir[I_TINY] + 1 if gap <= zeno_floor else 0
            Ir[I_SHRINK] = Ir[I_SHRINK] + 1 if gap <= 0.9 * prev else 0
            if Ir[I_SHRINK] >= GEOMETRIC:
                # Zeno: intervals shrinking geometrically down to below 1e-9 of the time;
                # the accumulation point t + gap q / (1 - q) lies ahead
                ratio = gap / prev
                if gap <= 1e-9 * (t if t > 1.0 else 1.0):
                    den = 1 - ratio
                    Fr[F_ACC] = t + gap * ratio / (den if den > 1e-300 else 1e-300)
                    Ir[I_TINY] = zeno_patience
                else:
                    Fr[F_ACC] = t
            Fr[F_PREV] = gap
            Mr = _magnitudes(K, block_of, y, M)
            if not (Mr == Mr and not math.isinf(Mr)):
                Ir[I_STATUS] = S_OVERFLOW
                Fr[F_TFIN] = t
                if keep:
                    for i in range(m):
                        efin[r][i] = math.nan
                        xfin[r][i] = math.nan
                break
            if _renormalize(K, block_of, y, p, M):
                Ir[I_SCALED] = 1 if _any(p) else 0
                Mr = M[0]
                for k in range(1, K):
                    Mr = _nanmax(Mr, M[k])
            Fr[F_MRUN] = Mr
            if log_on:
                log_t[n_tot - 1 - log_base] = t
                if n_tot % rec_every == 0:
                    rec_row = rec_e[n_tot // rec_every - rec_base]
                    for q in range(len(rec_idx)):
                        a = rec_idx[q]
                        rec_row[q] = ldexp(y[a], p[block_of[a]])
            if Ir[I_TINY] >= zeno_patience:
                _finish(r, S_ZENO, t, y, p, block_of, nu, F, I, xfin, efin, keep)
                break
            if n_tot >= max_events:
                _finish(r, S_MAX_EVENTS, t, y, p, block_of, nu, F, I, xfin, efin, keep)
                break
    return r1


@_jit
def stop_runs(r0, r1, status, K, block_of, has_nu, tol, margin, t_end, Y, P, F, I, nu_all,
              xfin, efin, keep, M):
    """Stop every unfinished run of ``r0 .. r1-1`` where it is (the wall-time budget)."""
    for r in range(r0, r1):
        if I[r][I_STATUS] != RUNNING:
            continue
        if I[r][I_INIT] == 0:
            init_run(r, K, block_of, has_nu, tol, margin, t_end, Y, P, F, I, M)
        _finish(r, status, F[r][F_T], Y[r], P[r], block_of, nu_all[r], F, I, xfin, efin, keep)


@_jit
def deviations(X0, xi, has_nu, Y, nu):
    """``nu_r = xi . x_r(0)`` (the mean without a spanning tree) and ``Y[r] = x_r(0) - nu_r``,
    in a fixed order of summation: a run's start does not depend on its batch."""
    R, m = X0.shape
    for r in range(R):
        x = X0[r]
        if has_nu:
            v = _dot(x, xi)
        else:
            s = 0.0
            for i in range(m):
                s += x[i]
            v = s / m if m else 0.0
        nu[r] = v
        for i in range(m):
            Y[r, i] = x[i] - v
