"""Kernels of the asynchronous exact engine (:mod:`consensus.distributed.engine`).

This file is loaded twice by :func:`consensus.distributed.engine.kernels`: once as
plain Python (the reference fallback) and, when numba is installed, once with
every function compiled by ``numba.njit``. The two variants run the same
source, so they take the same branches and do the same IEEE operations; the
tests check that they give identical event logs.

It is one file of about a thousand lines on purpose: numba compiles a function
together with the functions it calls from its own module's globals, and the
engine loads this module by path, twice, under two names. Split into several
modules, each would have to be loaded twice in step, and the two backends could
drift apart; the sections below (the rules' closed forms, the crossing search,
the heap, the event loop) are its chapters instead.

Conventions (see :mod:`consensus.distributed.rules`): agent ``i`` holds its
deviation state ``y_i`` at its last change time ``tau_i``, its last broadcast
value ``xh_i`` and its control ``u_i = sum_j a_ij (xh_j - xh_i)``; between
changes ``e_i(tau_i + s) = e0 - u_i s`` with ``e0 = xh_i - y_i(tau_i)``.
Only the *roots* of the triggering functions are computed; there is no time
grid. ``w`` is a small work vector describing one agent's current segment::

    w = [e0, u, t0, k, c0, c1, alpha, eta0, beta, theta, c1t, t_own]

with ``c1t = c1 exp(-alpha t0)`` (Seyboth rules: the threshold's exponential at the
segment's start, computed once per segment by :func:`set_c1t`) and ``t_own`` the
time of the agent's own last broadcast (``-inf``: none; read by the sampled
variant only, :func:`first_check`).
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

EPS = 2.220446049250313e-16
INF = math.inf

DFJ = 0
SEY = 1
DFJ_DYN = 2
SEY_DYN = 3

# status codes returned by run_chunk
RUNNING = 0
ST_T_END = 1
ST_MAX = 2
ST_CONVERGED = 3
ST_ZENO = 4
ST_CHUNK = 5
ST_QUIET = 6  # no agent will ever broadcast again
ST_DIVERGED = 7  # the disagreement ||y|| passed the divergence bound (see run_chunk)


# ------------------------------------------------------------------ slack and eta
@_jit
def slack(kind, w, s):
    """Static slack ``S(s)`` (>= 0 means no broadcast) at ``s`` after ``t0``."""
    e = w[0] - w[1] * s
    if kind == DFJ or kind == DFJ_DYN:
        ku = w[3] * w[1]
        return ku * ku - e * e
    if s == 0.0:
        return w[4] + w[10] - abs(e)
    return w[4] + w[10] * math.exp(-w[6] * s) - abs(e)


@_jit
def set_c1t(w):
    """``w[10] = c1 exp(-alpha t0)`` from ``w[2], w[5], w[6]``."""
    w[10] = w[5] * math.exp(-w[6] * w[2])


@_jit
def _phi012(x):
    """``phi_k(x) = int_0^1 exp(-x (1 - v)) v^k dv`` for ``k = 0, 1, 2`` (``x >= 0``).

    The closed forms (``phi_0 = (1 - e^-x) / x``, ``phi_1 = (1 - phi_0) / x``,
    ``phi_2 = (1 - 2 phi_1) / x``) cancel catastrophically for small ``x`` (``x = 1e-6``
    loses 18 digits in ``phi_2``) and divide by zero below ``x ~ 1e-103``: there the
    series ``phi_k = sum_n (-x)^n k! / (n + k + 1)!`` is used, 24 terms (below ``x = 1``
    the tail is under ``1 / 27!``)."""
    if x < 1.0:
        p0 = 0.0
        p1 = 0.0
        p2 = 0.0
        term = 1.0                       # (-x)^n / n!
        for n in range(24):
            # (-x)^n k! / (n+k+1)! = [(-x)^n / n!] * [n! k! / (n+k+1)!]
            p0 += term / (n + 1.0)
            p1 += term / ((n + 1.0) * (n + 2.0))
            p2 += term * 2.0 / ((n + 1.0) * (n + 2.0) * (n + 3.0))
            term *= -x / (n + 1.0)
        return p0, p1, p2
    p0 = -math.expm1(-x) / x
    p1 = (1.0 - p0) / x
    p2 = (1.0 - 2.0 * p1) / x
    return p0, p1, p2


@_jit
def _poly_conv(A, B, C, beta, s):
    """``int_0^s exp(-beta (s - r)) (A + B r + C r^2) dr``, exactly in closed form
    ``s (A phi_0 + B s phi_1 + C s^2 phi_2)`` at ``x = beta s`` (:func:`_phi012`: no
    cancellation for any ``beta > 0``; the form ``A / beta - ... - q0 exp(-beta s)``
    it replaces lost every digit of the ``C`` term at ``beta = 1e-6`` and divided by
    zero at ``beta = 1e-300``)."""
    if s <= 0.0:
        return 0.0
    p0, p1, p2 = _phi012(beta * s)
    return s * (A * p0 + s * (B * p1 + s * C * p2))


@_jit
def _exp_diff(alpha, beta, s):
    """``int_0^s exp(-beta (s - r)) exp(-alpha r) dr = (e^{-alpha s} - e^{-beta s}) / (beta - alpha)``
    without cancellation: ``s e^{-alpha s} phi_0((beta - alpha) s)`` when ``|beta - alpha| s < 1``
    (``s e^{-alpha s}`` at ``alpha = beta``), else the difference itself."""
    d = (beta - alpha) * s
    if abs(d) < 1.0:
        if d == 0.0:
            return s * math.exp(-alpha * s)
        return s * math.exp(-alpha * s) * (-math.expm1(-d) / d)
    return (math.exp(-alpha * s) - math.exp(-beta * s)) / (beta - alpha)


@_jit
def _sey_eta_piece(c0, c1t, alpha, beta, e0, u, sign, eta0, s):
    """eta after ``s`` on a piece where ``e = e0 - u r`` keeps the sign ``sign``.

    ``c1t`` is ``c1 exp(-alpha t0)``; slack ``c0 + c1t exp(-alpha r) - sign (e0 - u r)``.
    """
    out = eta0 * math.exp(-beta * s) + _poly_conv(c0 - sign * e0, sign * u, 0.0, beta, s)
    if c1t != 0.0:
        out += c1t * _exp_diff(alpha, beta, s)
    return out


@_jit
def eta_at(kind, w, s):
    """Closed-form ``eta(t0 + s)`` of the dynamic rules (eta' = -beta eta + S)."""
    e0 = w[0]
    u = w[1]
    beta = w[8]
    if kind == DFJ_DYN:
        ku = w[3] * u
        return w[7] * math.exp(-beta * s) + _poly_conv(ku * ku - e0 * e0, 2.0 * e0 * u,
                                                         -u * u, beta, s)
    # SEY_DYN: |e| has a kink at s_v = e0 / u
    c0 = w[4]
    alpha = w[6]
    c1t = w[10]
    sign = 1.0 if e0 > 0 else (-1.0 if e0 < 0 else (1.0 if u < 0 else -1.0))
    sv = e0 / u if u != 0.0 else INF
    if sv > 0.0 and s > sv:
        eta_v = _sey_eta_piece(c0, c1t, alpha, beta, e0, u, sign, w[7], sv)
        c1v = c1t * math.exp(-alpha * sv)
        return _sey_eta_piece(c0, c1v, alpha, beta, 0.0, u, -sign, eta_v, s - sv)
    return _sey_eta_piece(c0, c1t, alpha, beta, e0, u, sign, w[7], s)


@_jit
def trig(kind, w, s):
    """The triggering function ``F`` (broadcast when ``F <= 0``; ``F(0) < 0`` now)."""
    if kind == DFJ or kind == SEY:
        return slack(kind, w, s)
    return eta_at(kind, w, s) + w[9] * slack(kind, w, s)


# ------------------------------------------------------------------ Brent (scipy port)
@_jit
def brent(kind, w, use_slack, xa, xb, xtol, rtol, maxiter):
    """Root of ``S`` (``use_slack``) or ``F`` in ``[xa, xb]``: a line-by-line port of
    scipy's ``brentq`` (``scipy/optimize/Zeros/brentq.c``), so both backends and
    ``scipy.optimize.brentq`` agree to the last bit."""
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    if use_slack:
        fpre = slack(kind, w, xpre)
        fcur = slack(kind, w, xcur)
    else:
        fpre = trig(kind, w, xpre)
        fcur = trig(kind, w, xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            # a zero denominator is an infinite step, which scipy's C brentq (IEEE
            # division) rejects for bisection; here it is rejected before dividing, so
            # that numba (which raises ZeroDivisionError) and plain Python agree
            # (found with x(0) = (7e-230, 0, ..., 0): the numba backend raised)
            finite = False
            stry = 0.0
            if xpre == xblk:
                den = fcur - fpre
                if den != 0.0:
                    stry = -fcur * (xcur - xpre) / den
                    finite = True
            elif xpre != xcur and xblk != xcur:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                den = dblk * dpre * (fblk - fpre)
                if den != 0.0:
                    stry = -fcur * (fblk * dblk - fpre * dpre) / den
                    finite = True
            if finite and 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        if use_slack:
            fcur = slack(kind, w, xcur)
        else:
            fcur = trig(kind, w, xcur)
    return xcur


# ------------------------------------------------------------------ sampling helpers
@_jit
def first_sample(t, h):
    """Smallest sample instant ``n h >= t`` (``n`` integer)."""
    n = math.ceil(t / h)
    tn = n * h
    while tn < t:
        n += 1
        tn = n * h
    while n > 0 and (n - 1) * h >= t:
        n -= 1
        tn = n * h
    return tn


@_jit
def first_check(kind, w, h):
    """The first sample instant at which the agent of segment ``w`` may broadcast.

    The sampled rule checks each agent's condition once per sample instant:

    * an instant at or before the agent's own last broadcast ``t_own = w[11]`` has
      been checked already (it broadcast there), so the first candidate is the
      first instant after it. (Without this, a dynamic rule whose ``eta`` went
      negative over a period, ``F(0) = eta + theta s < 0`` with ``e = 0``, broadcast
      the same value again and again at one instant);
    * if the segment's start ``t0 = w[2]`` is a sample instant, the condition there
      is decided by evaluating ``F(0)`` itself: ``t0`` when ``F(0) <= 0``, else the
      next instant. Deciding it from the rounded sum ``t0 + s`` of a root ``s`` of the
      continuous violation set (as the searches do for later instants) is wrong
      when ``s`` is below half an ulp of ``t0``: with ``|u|`` of order ``1e11`` and
      ``e = 0`` the root is ``~1e-16``, ``t0 + s == t0``, and a listener or the agent
      itself was sent back to ``t0`` though ``F(0) > 0``.

    Every sampled search returns a sample ``>=`` this one, so an agent broadcasts at
    most once per sample instant and its inter-broadcast times are multiples of ``h``.
    """
    t0 = w[2]
    ts = first_sample(t0, h)
    if ts <= w[11]:
        ts = first_sample(w[11] + 0.5 * h, h)
    if ts == t0 and trig(kind, w, 0.0) > 0.0:
        ts = first_sample(t0 + 0.5 * h, h)
    return ts


# ------------------------------------------------------------------ pieces of S
@_jit
def pieces(kind, w, out_b, out_d):
    """Split ``[0, inf)`` into pieces on which ``S`` is monotone.

    Writes breakpoints into ``out_b`` (``out_b[0] = 0``, last ``inf``) and the
    direction of ``S`` on each piece into ``out_d`` (-1 non-increasing, +1
    increasing); returns the number of pieces.
    """
    e0 = w[0]
    u = w[1]
    out_b[0] = 0.0
    if u == 0.0:
        out_b[1] = INF
        out_d[0] = -1
        return 1
    sv = e0 / u
    n = 0
    if kind == DFJ or kind == DFJ_DYN:
        if sv > 0.0:
            out_d[n] = 1
            n += 1
            out_b[n] = sv
        out_d[n] = -1
        n += 1
        out_b[n] = INF
        return n
    # Seyboth: before the kink S' = -alpha c1t e^{-alpha s} + |u| changes sign once
    if sv > 0.0:
        alpha = w[6]
        c1t = w[10]
        sm = 0.0
        if c1t > 0.0 and alpha * c1t > abs(u):
            sm = math.log(alpha * c1t / abs(u)) / alpha
        if sm > 0.0:
            if sm >= sv:
                out_d[n] = -1
                n += 1
                out_b[n] = sv
            else:
                out_d[n] = -1
                n += 1
                out_b[n] = sm
                out_d[n] = 1
                n += 1
                out_b[n] = sv
        else:
            out_d[n] = 1
            n += 1
            out_b[n] = sv
    out_d[n] = -1
    n += 1
    out_b[n] = INF
    return n


@_jit
def _tail_hi(kind, w, p, extra):
    """A finite ``hi > p`` with ``S(hi) <= -extra`` on the decreasing tail (analytic)."""
    e0 = w[0]
    u = w[1]
    if u != 0.0:
        sv = e0 / u
        if kind == DFJ or kind == DFJ_DYN:
            k = w[3]
            hi = sv + math.sqrt(k * k + extra / (u * u))
        else:
            c1p = w[10] * math.exp(-w[6] * max(p, sv))
            hi = max(sv, 0.0) + (w[4] + c1p + extra) / abs(u)
        hi = max(hi, p)
        hi = hi + 4.0 * EPS * (abs(hi) + w[2])
        # round-off guard: widen until the sign is right
        for _ in range(200):
            if slack(kind, w, hi) <= -extra:
                break
            hi = hi + (hi - p) + 1e-300
        return hi
    # u == 0: S = c0 + c1t e^{-alpha s} - |e0| (DFJ: -e0^2), decreasing to its limit
    if kind == DFJ or kind == DFJ_DYN:
        return INF if e0 * e0 < extra or e0 == 0.0 else p + 1.0
    lim = w[4] - abs(e0)
    if lim > -extra or lim >= 0.0:
        return INF
    c1t = w[10]
    target = abs(e0) - w[4] - extra  # c1t e^{-alpha s} <= target
    if c1t <= target:
        return p + 1e-300 + 4.0 * EPS * (p + w[2])
    hi = math.log(c1t / target) / w[6]
    hi = max(hi, p) * (1.0 + 4.0 * EPS) + 1e-300
    for _ in range(200):
        if slack(kind, w, hi) <= -extra:
            break
        hi = hi * 2.0 + 1e-300
    return hi


@_jit
def _fdecr_hi(kind, w, p, eta_p):
    """Finite ``hi`` with ``F(hi) <= 0`` on a piece where ``S < 0`` decreases (F decreasing)."""
    if kind == DFJ or kind == SEY:
        return _tail_hi(kind, w, p, 0.0)
    if w[1] == 0.0:
        # S constant (DFJ) or decreasing to a limit: double until F <= 0
        hi = p + 1.0 / w[8]
        for _ in range(400):
            if trig(kind, w, hi) <= 0.0:
                return hi
            hi = p + 2.0 * (hi - p)
        return INF
    # eta decreases from eta_p, so F <= eta_p + theta S: S(hi) <= -eta_p / theta suffices
    hi = _tail_hi(kind, w, p, eta_p / w[9])
    for _ in range(200):
        if trig(kind, w, hi) <= 0.0:
            break
        hi = p + 2.0 * (hi - p)
    return hi


# ------------------------------------------------------------------ first violation
@_jit
def _root_in(kind, w, use_slack, a, b, t0):
    xtol = 4.0 * EPS * (abs(t0) + abs(b)) + 1e-300
    return brent(kind, w, use_slack, a, b, xtol, 4.0 * EPS, 200)


@_jit
def _sey_descent_root(w, a, b, t0):
    """First root of the Seyboth slack on ``[a, b]`` where it decreases (``S(a) > 0``).

    There ``S(s) = c0 + c1 e^{-alpha (t0 + s)} - sg (e0 - u s)`` with a fixed sign
    ``sg`` of ``e`` on the piece (taken from the piece's side of the kink), so ``S`` is convex: Newton's iterates from ``a`` stay left of the
    root (no crossing is skipped) and converge quadratically; one ``exp`` per step
    serves ``S`` and ``S'``. Falls back to Brent if round-off stalls the iteration.
    """
    e0 = w[0]
    u = w[1]
    c0 = w[4]
    alpha = w[6]
    c1t = w[10]
    # e's sign on the piece, from the piece, not from e(a): a piece that starts at the
    # kink s_v = e0 / u has e(a) = 0 up to round-off, and a wrong sign there (the branch
    # before the kink, a shallower slope) sent Newton's first step past the root, which
    # was then returned as the crossing: a broadcast late (agent 2 of Example 1 under
    # seyboth from x(0) moved by 4096 ulps broadcast at 0.838 instead of 0.727)
    if u != 0.0 and a >= e0 / u:
        sg = 1.0 if u < 0.0 else -1.0     # after the kink e = e0 - u s has the sign of -u
    else:
        sg = 1.0 if e0 > 0.0 else -1.0    # before it (or u = 0) e0's
    x = a
    for _ in range(60):
        g = c1t * math.exp(-alpha * x)
        e = e0 - u * x
        f = c0 + g - abs(e)
        if f <= 0.0:
            return x
        d = -alpha * g + sg * u
        if not d < 0.0:
            break
        step = -f / d
        xn = x + step
        if not xn > x:
            return x
        if xn >= b:
            break
        if step <= 4.0 * EPS * (abs(t0) + abs(xn)) + 1e-300:
            return xn
        x = xn
    if b == INF:
        b = _tail_hi(SEY, w, x, 0.0)
        if b == INF:
            return INF
    return _root_in(SEY, w, True, x, b, t0)


@_jit
def _first_sample_in(t0, a, b, h, tlo):
    """First sample instant in ``[t0 + a, t0 + b]`` and ``>= tlo`` (absolute), or ``inf``.

    ``tlo`` is :func:`first_check` (itself a sample instant)."""
    ts = max(first_sample(t0 + a, h), tlo)
    if ts <= t0 + b:
        return ts
    return INF


@_jit
def _increasing_piece(kind, w, a0, b0, t0, h, tlo, stack):
    """First violation of F on ``[a0, b0]`` where eta decreases and S < 0 increases.

    Interval subdivision with the bounds ``eta(b) + theta S(a) <= F <= ...`` on
    ``[a, b]``; leftmost interval first, so the first violation is found.
    Sampled (``h > 0``): only sample instants ``>= tlo`` (:func:`first_check`) count.
    Returns the absolute time or ``inf``.
    """
    theta = w[9]
    top = 0
    stack[0] = a0
    stack[1] = b0
    top = 1
    count = 0
    while top > 0 and count < 20000:
        count += 1
        top -= 1
        a = stack[2 * top]
        b = stack[2 * top + 1]
        lower = eta_at(kind, w, b) + theta * slack(kind, w, a)
        if lower > 0.0:
            continue
        if h > 0.0:
            ta = max(first_sample(t0 + a, h), tlo)
            if ta > t0 + b:
                continue
            tb = first_sample(t0 + b, h)
            if tb > t0 + b:
                tb -= h
            if ta >= tb:  # one sample in [a, b]
                if trig(kind, w, ta - t0) <= 0.0:
                    return ta
                continue
        else:
            fa = trig(kind, w, a)
            if fa <= 0.0:
                return t0 + a
            fb = trig(kind, w, b)
            if b - a <= 8.0 * EPS * (abs(t0) + abs(b)) + 1e-300:
                if fb <= 0.0:
                    return t0 + b
                continue
            if fb <= 0.0 and eta_at(kind, w, a) + theta * slack(kind, w, a) > 0.0 \
                    and b - a <= 1e-9 * (abs(t0) + abs(b) + 1.0):
                return t0 + _root_in(kind, w, False, a, b, t0)
        if top + 2 > stack.shape[0] // 2:
            break
        mid = 0.5 * (a + b)
        # push right first so the left half is processed first
        stack[2 * top] = mid
        stack[2 * top + 1] = b
        top += 1
        stack[2 * top] = a
        stack[2 * top + 1] = mid
        top += 1
    return INF


@_jit
def _neg_eta_horizon(kind, w, p):
    """Past this ``s`` no sample in ``[p, inf)`` is violated, where ``S >= 0`` (``u = 0``).

    There ``S`` decreases to ``S_inf = c0 - |e0|`` (Seyboth) or is ``0`` (DFJ, ``e0 = 0``),
    and ``eta(s) >= eta(p) e^{-beta (s - p)}`` (``eta' >= -beta eta``), so ``F > 0`` once
    ``-eta(p) e^{-beta (s - p)} < theta S_inf``. With ``S_inf = 0`` (only then can ``F``
    stay below 0 forever) the scan stops after ``64 / beta`` (``e^{-64}`` of ``eta(p)``).
    """
    beta = w[8]
    eta_p = eta_at(kind, w, p)
    sinf = w[4] - abs(w[0]) if (kind == SEY_DYN) else 0.0
    if sinf > 0.0:
        if -eta_p <= w[9] * sinf:
            return p
        return p + math.log(-eta_p / (w[9] * sinf)) / beta + 1e-9 * (1.0 + p)
    return p + 64.0 / beta


@_jit
def _neg_eta_scan(kind, w, a0, b0, t0, h, tlo, stack):
    """First sample instant ``>= tlo`` in ``[t0 + a0, t0 + b0]`` with ``F <= 0``, where ``S >= 0``.

    Sampled dynamic rules only. Between samples ``S`` can be negative for a whole
    period, so ``eta`` (``eta' = -beta eta + S``) can be negative, and then ``F = eta +
    theta S`` can be ``<= 0`` where ``S > 0`` (continuous checking keeps ``eta >= 0``:
    the searches of :func:`next_event` assume it). If ``eta(a0) >= 0``, ``eta`` stays
    ``>= 0`` where ``S >= 0`` and ``F >= 0``: nothing to do. Otherwise interval
    subdivision, leftmost first, with the lower bound ``F >= eta_lo + theta min(S(a),
    S(b))`` on ``[a, b]`` (one monotone piece of ``S``), ``eta_lo = eta(a) + min(0, S_min)
    (b - a)``; an interval holding one sample is decided by ``F`` there.
    """
    if eta_at(kind, w, a0) >= 0.0:
        return INF
    if b0 == INF:
        b0 = _neg_eta_horizon(kind, w, a0)
    theta = w[9]
    beta = w[8]
    stack[0] = a0
    stack[1] = b0
    top = 1
    count = 0
    while top > 0 and count < 20000:
        count += 1
        top -= 1
        a = stack[2 * top]
        b = stack[2 * top + 1]
        ta = max(first_sample(t0 + a, h), tlo)
        if ta > t0 + b:
            continue
        tb = first_sample(t0 + b, h)
        if tb > t0 + b:
            tb -= h
        if ta >= tb:  # one sample in [a, b]
            if trig(kind, w, ta - t0) <= 0.0:
                return ta
            continue
        ea = eta_at(kind, w, a)
        smin = min(slack(kind, w, a), slack(kind, w, b))
        lo = ea if ea < 0.0 else ea * math.exp(-beta * (b - a))
        lo += min(0.0, smin) * (b - a) + theta * smin
        if lo > 0.0:
            continue
        if top + 2 > stack.shape[0] // 2:
            break
        mid = 0.5 * (a + b)
        stack[2 * top] = mid
        stack[2 * top + 1] = b
        top += 1
        stack[2 * top] = a
        stack[2 * top + 1] = mid
        top += 1
    return INF


@_jit
def next_event(kind, w, h, stack, pb, pd):
    """Absolute time of agent's next broadcast (``inf``: none) from segment ``w``.

    ``h > 0`` selects the periodic variant: the first sample instant
    ``n h >= t0`` inside the violation set ``{F <= 0}``, where ``t0`` itself
    counts only if ``F(0) <= 0`` (:func:`first_check`).
    """
    t0 = w[2]
    e0 = w[0]
    u = w[1]
    dynamic = kind == DFJ_DYN or kind == SEY_DYN
    tlo = first_check(kind, w, h) if h > 0.0 else 0.0
    negscan = dynamic and h > 0.0  # eta may be < 0: search where S > 0 too
    # DFJ static: closed form, |e| >= k |u|  <=>  |s - s_v| >= k
    if kind == DFJ:
        if u == 0.0:
            if e0 != 0.0:
                return tlo if h > 0.0 else t0
            return INF
        sv = e0 / u
        k = w[3]
        sa = sv - k
        sb = sv + k
        if h > 0.0:
            ts = tlo
            if sa >= 0.0 and ts - t0 <= sa:
                return ts
            return max(first_sample(t0 + max(sb, 0.0), h), tlo)
        if sa > 0.0:
            return t0
        return t0 + max(sb, 0.0)
    # generic: scan the monotone pieces of S
    if h <= 0.0 and trig(kind, w, 0.0) < 0.0:
        return t0
    npc = pieces(kind, w, pb, pd)
    for j in range(npc):
        p = pb[j]
        q = pb[j + 1]
        sp_ = slack(kind, w, p)
        if pd[j] < 0:
            # S non-increasing on [p, q]
            if q < INF and slack(kind, w, q) > 0.0:
                if negscan:
                    ts = _neg_eta_scan(kind, w, p, q, t0, h, tlo, stack)
                    if ts < INF:
                        return ts
                continue
            if q == INF and w[1] == 0.0 and (kind == SEY or kind == SEY_DYN) \
                    and w[4] - abs(e0) >= 0.0:
                if negscan:
                    ts = _neg_eta_scan(kind, w, p, INF, t0, h, tlo, stack)
                    if ts < INF:
                        return ts
                continue  # S stays >= c0 - |e0| >= 0
            if q == INF and w[1] == 0.0 and (kind == DFJ_DYN) and e0 == 0.0:
                if negscan:
                    ts = _neg_eta_scan(kind, w, p, INF, t0, h, tlo, stack)
                    if ts < INF:
                        return ts
                continue
            # p' = first point of the piece with S <= 0
            if sp_ <= 0.0:
                pp = p
            else:
                sey = kind == SEY or kind == SEY_DYN
                if sey and q == INF and w[1] != 0.0:
                    qq = INF  # |e| grows linearly: a root exists, Newton needs no bracket
                else:
                    qq = q if q < INF else _tail_hi(kind, w, p, 0.0)
                    if qq == INF:
                        continue
                if sey:
                    pp = _sey_descent_root(w, p, qq, t0)
                    if pp == INF:
                        continue
                else:
                    pp = _root_in(kind, w, True, p, qq, t0)
                if negscan:  # S > 0 on [p, pp)
                    ts = _neg_eta_scan(kind, w, p, pp, t0, h, tlo, stack)
                    if ts < INF:
                        return ts
            if not dynamic:
                if h > 0.0:
                    ts = _first_sample_in(t0, pp, q, h, tlo)
                    if ts < INF:
                        return ts
                    continue
                return t0 + pp
            eta_p = eta_at(kind, w, pp)
            fp = eta_p + w[9] * slack(kind, w, pp)
            if fp <= 0.0:
                r = pp
            else:
                if q < INF:
                    if trig(kind, w, q) > 0.0:
                        continue
                    hi = q
                else:
                    hi = _fdecr_hi(kind, w, pp, eta_p)
                    if hi == INF:
                        continue
                r = _root_in(kind, w, False, pp, hi, t0)
            if h > 0.0:
                ts = _first_sample_in(t0, r, q, h, tlo)
                if ts < INF:
                    return ts
                continue
            return t0 + r
        else:
            # S increasing on [p, q]: violation can only be where S < 0, at the left
            # (or, sampled dynamic rules, where eta < 0)
            if sp_ >= 0.0:
                if negscan:
                    ts = _neg_eta_scan(kind, w, p, q, t0, h, tlo, stack)
                    if ts < INF:
                        return ts
                continue
            if slack(kind, w, q) < 0.0:
                rs = q
            else:
                rs = _root_in(kind, w, True, p, q, t0)
            if not dynamic:
                if h > 0.0:
                    ts = _first_sample_in(t0, p, rs, h, tlo)
                    if ts < INF:
                        return ts
                    continue
                return t0 + p
            ts = _increasing_piece(kind, w, p, rs, t0, h, tlo, stack)
            if ts < INF:
                return ts
            if negscan and rs < q:
                ts = _neg_eta_scan(kind, w, rs, q, t0, h, tlo, stack)
                if ts < INF:
                    return ts
    return INF


# ------------------------------------------------------------------ packed agent state
# One row of S (64 bytes, one cache line) per agent, so that rescheduling an
# agent touches one line for its state, its broadcast value and its heap slot:
CY = 0      # deviation state y_i at tau_i
CU = 1      # control u_i
CTAU = 2    # last change time tau_i
CETA = 3    # eta_i at tau_i (dynamic rules)
CNXT = 4    # next crossing time (inf: none), the true key of the agent's heap entry
CPOS = 5    # the agent's row in the heap H
CK = 6      # k_i (dfj rules)
CXH = 7     # last broadcast value xh_i (deviation coordinates)
NCOL = 8

# ------------------------------------------------------------------ heap (time, agent)
# A 4-ary min-heap of rows (key, agent) in one (m, 2) float array holding every
# agent once; S[agent, CPOS] is its row (an int32 array of rows measured 6%
# slower: the listeners' S rows are loaded anyway). Keys are *lower bounds* of the true
# keys S[agent, CNXT]: a crossing that moves earlier is sifted up at once, one
# that moves later only updates CNXT (no heap work), and the root is repaired
# (its key raised to the true one and sifted down) before it is used. The root
# then holds the least true key, ties broken by the agent index: the same
# total order as a heap kept exact at every change, so the same events.
HD = 4


@_jit
def _less(t1, a1, t2, a2):
    return t1 < t2 or (t1 == t2 and a1 < a2)


@_jit
def _sift_up(H, S, i):
    t = H[i, 0]
    a = H[i, 1]
    while i > 0:
        par = (i - 1) // HD
        if _less(t, a, H[par, 0], H[par, 1]):
            H[i, 0] = H[par, 0]
            H[i, 1] = H[par, 1]
            S[int(H[i, 1]), CPOS] = i
            i = par
        else:
            break
    H[i, 0] = t
    H[i, 1] = a
    S[int(a), CPOS] = i


@_jit
def _sift_down(H, S, i, n):
    t = H[i, 0]
    a = H[i, 1]
    while True:
        c = HD * i + 1
        if c >= n:
            break
        best = c
        end = min(c + HD, n)
        for j in range(c + 1, end):
            if _less(H[j, 0], H[j, 1], H[best, 0], H[best, 1]):
                best = j
        if _less(H[best, 0], H[best, 1], t, a):
            H[i, 0] = H[best, 0]
            H[i, 1] = H[best, 1]
            S[int(H[i, 1]), CPOS] = i
            i = best
        else:
            break
    H[i, 0] = t
    H[i, 1] = a
    S[int(a), CPOS] = i


@_jit
def heap_build(H, S):
    """Heap of every agent keyed by ``S[:, CNXT]`` (Floyd's bottom-up build)."""
    n = S.shape[0]
    for a in range(n):
        H[a, 0] = S[a, CNXT]
        H[a, 1] = a
        S[a, CPOS] = a
    for i in range((n - 2) // HD, -1, -1):
        _sift_down(H, S, i, n)


@_jit
def heap_key(H, S, agent, t):
    """Set ``agent``'s true key to ``t``; sift up only if it beats the stored bound."""
    S[agent, CNXT] = t
    i = int(S[agent, CPOS])
    if _less(t, agent, H[i, 0], agent):
        H[i, 0] = t
        _sift_up(H, S, i)


@_jit
def heap_repair_root(H, S):
    """Raise stale root keys to their true values until the root's key is exact."""
    n = S.shape[0]
    while True:
        a = int(H[0, 1])
        t = S[a, CNXT]
        if H[0, 0] == t:
            return
        H[0, 0] = t
        _sift_down(H, S, 0, n)


# ------------------------------------------------------------------ the event loop
@_jit
def _fill_w(kind, P, S, i, w):
    w[0] = S[i, CXH] - S[i, CY]
    w[1] = S[i, CU]
    w[2] = S[i, CTAU]
    w[3] = S[i, CK]
    w[7] = S[i, CETA]
    if kind != DFJ:
        pi = i if P.shape[0] > 1 else 0
        w[4] = P[pi, 1]
        w[5] = P[pi, 2]
        w[6] = P[pi, 3]
        w[8] = P[pi, 4]
        w[9] = P[pi, 5]
        set_c1t(w)


@_jit
def _advance(kind, P, S, i, t, w):
    """Move agent ``i``'s segment origin to ``t`` (exact piecewise-linear state)."""
    dt = t - S[i, CTAU]
    if dt != 0.0:
        if kind == DFJ_DYN or kind == SEY_DYN:
            _fill_w(kind, P, S, i, w)
            S[i, CETA] = eta_at(kind, w, dt)
        S[i, CY] = S[i, CY] + S[i, CU] * dt
        S[i, CTAU] = t


@_jit
def _control(i, indptr, indices, data, S):
    acc = 0.0
    xi = S[i, CXH]
    for p in range(indptr[i], indptr[i + 1]):
        acc += data[p] * (S[indices[p], CXH] - xi)
    return acc


@_jit
def _crossing(kind, P, h, S, i, w, stack, pb, pd, t_own):
    _fill_w(kind, P, S, i, w)
    w[11] = t_own
    return next_event(kind, w, h, stack, pb, pd)


@_jit
def init_schedule(kind, P, h, S, H, indptr, indices, data, agg):
    """Controls, aggregates, the first crossing of every agent at ``t = 0``, the heap.

    ``P`` holds one row per agent, or one row shared by all."""
    m = S.shape[0]
    w = np.zeros(12)
    stack = np.zeros(256)
    pb = np.zeros(6)
    pd = np.zeros(6, dtype=np.int64)
    q0 = 0.0
    q1 = 0.0
    q2 = 0.0
    for i in range(m):
        ui = _control(i, indptr, indices, data, S)
        S[i, CU] = ui
        yi = S[i, CY]
        q0 += yi * yi
        q1 += yi * ui
        q2 += ui * ui
    agg[0] = q0
    agg[1] = q1
    agg[2] = q2
    for i in range(m):
        S[i, CNXT] = _crossing(kind, P, h, S, i, w, stack, pb, pd, -INF)
    heap_build(H, S)


@_jit
def _norm_aggregates(S, t, agg):
    """Exact ``sum y(t)^2``, ``sum y(t) u``, ``sum u^2`` (re-sync of the running sums)."""
    q0 = 0.0
    q1 = 0.0
    q2 = 0.0
    for i in range(S.shape[0]):
        ui = S[i, CU]
        yi = S[i, CY] + ui * (t - S[i, CTAU])
        q0 += yi * yi
        q1 += yi * ui
        q2 += ui * ui
    agg[0] = q0
    agg[1] = q1
    agg[2] = q2


@_jit
def _t1_root(q0, q1, q2, tol2, dt):
    """First ``s in [0, dt]`` with ``q0 + 2 q1 s + q2 s^2 <= tol2``, or -1."""
    if q0 <= tol2:
        return 0.0
    if q2 <= 0.0:
        return -1.0
    disc = q1 * q1 - q2 * (q0 - tol2)
    if disc < 0.0:
        return -1.0
    sq = math.sqrt(disc)
    # smaller root of q2 s^2 + 2 q1 s + (q0 - tol2), stable form
    if q1 <= 0.0:
        s = (q0 - tol2) / (-q1 + sq)
    else:
        return -1.0  # increasing norm: no entry on this segment
    if 0.0 <= s <= dt:
        return s
    return -1.0


@_jit
def _retune(kind, P, S, r, t, w, indptr, indices, data, agg):
    """Advance agent ``r`` to ``t`` and recompute its control (exact sum over its row)."""
    _advance(kind, P, S, r, t, w)
    uo = S[r, CU]
    un = _control(r, indptr, indices, data, S)
    S[r, CU] = un
    agg[1] += S[r, CY] * (un - uo)
    agg[2] += un * un - uo * uo


@_jit
def _step_to(t, tnow, t_end, tol2, check_t1, agg, scal, div2):
    """The head of both event loops (:func:`_run_sequential`, :func:`_run_simultaneous`):
    from ``tnow`` to the next crossing ``t`` (the heap's root), the run's stop if one comes
    first, else :data:`RUNNING` with the running norm's aggregates ``agg`` advanced to ``t``.

    In order: consensus within ``tol`` on ``[tnow, min(t, t_end)]`` (``scal[1]`` = T1,
    :data:`ST_CONVERGED`); no crossing left (:data:`ST_QUIET`); ``t`` past ``t_end``
    (:data:`ST_T_END`); the norm past ``div2`` at ``t`` (:data:`ST_DIVERGED`).
    """
    if check_t1:
        tseg = min(t, t_end)
        s1 = _t1_root(agg[0], agg[1], agg[2], tol2, tseg - tnow)
        if s1 >= 0.0:
            scal[1] = tnow + s1
            return ST_CONVERGED
    if not t < INF:
        return ST_QUIET
    if t > t_end:
        return ST_T_END
    dt = t - tnow
    agg[0] += (2.0 * agg[1] + agg[2] * dt) * dt
    agg[1] += agg[2] * dt
    if agg[0] > div2:
        return ST_DIVERGED
    return RUNNING


@_jit
def _run_sequential(kind, P, h, S, H, indptr, indices, data, rptr, rind, rdata,
                    log_a, log_t, log_v, log_s, nlog, n_stop, t_end, tol2, check_t1,
                    Z, zeno_patience, zeno_ratio, agg, scal, out_i, div2):
    """``ties="sequential"``: one broadcast at a time, lowest index first (see :func:`run_chunk`).

    Each broadcast is its own step: agents due at the same instant are taken in
    index order, and each broadcast changes its listeners' controls (and so their
    decisions) before the next agent is examined.

    ``div2`` bounds ``sum_i y_i^2 = ||x - c 1||^2``: when the running sum passes it
    at a broadcast, the run stops with :data:`ST_DIVERGED` (the bound and why a
    stable run never reaches it: :func:`consensus.distributed.engine.divergence_bound`).

    ``Z[i] = [last broadcast time, last interval, shrink count]`` per agent;
    ``scal = [t_now, T1, zeno_time, since_resync]``; ``out_i = [nlog,
    zeno_agent]``. Every agent has one heap entry (see :func:`heap_key`).
    """
    m = S.shape[0]
    w = np.zeros(12)
    stack = np.zeros(256)
    pb = np.zeros(6)
    pd = np.zeros(6, dtype=np.int64)
    sink = np.zeros(1)
    tnow = scal[0]
    status = RUNNING
    while True:
        if nlog >= n_stop:
            status = ST_CHUNK
            break
        # the earliest crossing is the (repaired) heap root
        heap_repair_root(H, S)
        t = H[0, 0]
        i = int(H[0, 1])
        status = _step_to(t, tnow, t_end, tol2, check_t1, agg, scal, div2)
        if status == RUNNING or status == ST_DIVERGED:
            tnow = t                  # the aggregates are at t
        if status != RUNNING:
            break
        # broadcast of agent i at t
        _advance(kind, P, S, i, t, w)
        yi = S[i, CY]
        dxh = yi - S[i, CXH]
        S[i, CXH] = yi
        log_a[nlog] = i
        log_t[nlog] = t
        log_v[nlog] = yi
        if t == scal[5]:
            scal[4] += 1.0
        else:
            scal[4] = 0.0
            scal[5] = t
        log_s[nlog] = int(scal[4])
        nlog += 1
        # Zeno: geometric accumulation of one agent's broadcast times
        if Z[i, 0] > -INF:
            d = t - Z[i, 0]
            ld = Z[i, 1]
            if d <= zeno_ratio * ld or (d == 0.0 and ld == 0.0):
                Z[i, 2] += 1.0
            else:
                Z[i, 2] = 0.0
            Z[i, 1] = d
            if Z[i, 2] >= zeno_patience:
                r = d / ld if ld > 0.0 else 0.0
                scal[2] = t + d * r / (1.0 - r) if r < 1.0 else t
                out_i[1] = i
                Z[i, 0] = t
                status = ST_ZENO
                break
        Z[i, 0] = t
        # new controls: i's own is summed afresh over its row (so no error carries over
        # from one of its broadcasts to the next); a listener r's changes by a_ri * dxh;
        # then each gets its new crossing
        _retune(kind, P, S, i, t, w, indptr, indices, data, agg)
        # touch the listeners' heap slots first: independent loads whose cache misses
        # overlap, where the loop below would wait for them one at a time
        touch = H[int(S[i, CPOS]), 0]
        for p in range(rptr[i], rptr[i + 1]):
            touch += H[int(S[rind[p], CPOS]), 0]
        sink[0] += touch
        heap_key(H, S, i, _crossing(kind, P, h, S, i, w, stack, pb, pd, t))
        for p in range(rptr[i], rptr[i + 1]):
            r_ = rind[p]
            if r_ != i:
                _advance(kind, P, S, r_, t, w)
                du = rdata[p] * dxh
                uo = S[r_, CU]
                un = uo + du
                S[r_, CU] = un
                agg[1] += S[r_, CY] * du
                agg[2] += un * un - uo * uo
                # a listener's own last broadcast matters to the sampled dynamic rules
                # only (static ones: F(0) > 0 at e = 0 already); Z is not read otherwise
                # (a cache miss per listener on large networks)
                t_own = Z[r_, 0] if (h > 0.0 and (kind == DFJ_DYN or kind == SEY_DYN)) else -INF
                heap_key(H, S, r_, _crossing(kind, P, h, S, r_, w, stack, pb, pd, t_own))
        scal[3] += 1.0
        if scal[3] >= m:
            _norm_aggregates(S, tnow, agg)
            scal[3] = 0.0
    scal[0] = tnow
    out_i[0] = nlog
    return status


# ------------------------------------------------------------------ simultaneous decisions
@_jit
def _due_at(H, S, t, nodes, due):
    """Write into ``due`` every agent whose next crossing is exactly ``t`` (the repaired
    root's key); returns how many.

    The heap holds lower bounds, so after :func:`heap_repair_root` every stored key is
    ``>= t``, and an agent whose true key is ``t`` has a stored key ``<= t``, hence ``== t``.
    By the heap property the nodes of stored key ``t`` form a subtree at the root: a
    depth-first walk over it (``nodes`` is its stack) finds them all, and keeps those whose
    true key ``S[a, CNXT]`` is ``t`` (a stale bound ``t`` is walked through, not taken).
    Usually the root's four children (one cache line) have larger keys: four comparisons.
    """
    n = S.shape[0]
    nodes[0] = 0
    top = 1
    nd = 0
    while top > 0:
        top -= 1
        node = nodes[top]
        a = int(H[node, 1])
        if S[a, CNXT] == t:
            due[nd] = a
            nd += 1
        c = HD * node + 1
        end = min(c + HD, n)
        for j in range(c, end):
            if H[j, 0] == t:
                nodes[top] = j
                top += 1
    return nd


@_jit
def _run_simultaneous(kind, P, h, S, H, indptr, indices, data, rptr, rind, rdata,
                      log_a, log_t, log_v, log_s, nlog, n_stop, n_hard, t_end, tol2, check_t1,
                      Z, zeno_patience, zeno_ratio, agg, scal, out_i, div2, nodes, due, mark):
    """``ties="simultaneous"``: every agent due at an instant broadcasts in one step.

    A *step* at instant ``t`` is the set of agents whose next crossing is exactly ``t``
    (:func:`_due_at`), each decided from the broadcast values held just before the step
    (the crossings were computed from them). All of them broadcast ``x_i(t)`` (``x`` is
    continuous, so the values do not depend on the order), logged in index order with
    ``log_s`` = the step's number at ``t`` (0 for the first); only then do the broadcasters
    and their listeners get new crossings, all from the new values. If one of them is
    violated at ``t`` itself (continuous checking: ``F <= 0`` at the segment's start), the
    next step is at the same ``t``: a cascade, each agent at most once per step.

    Sampled rules (``h > 0``): every rescheduled agent is passed ``t`` as the last instant
    already checked (``w[11]``, :func:`first_check`), so nobody is examined at ``t`` again:
    each agent checks once per sample instant, from the state at that sample, and the
    agents due at a sample broadcast together in one step (no cascade).

    ``n_stop`` is where no new step starts (a chunk's end); ``n_hard`` (``max_events``, or
    the log's length) is never passed: a step that reaches it is cut there and the run
    stops with :data:`ST_MAX`. ``nodes``, ``due``, ``mark`` are ``m``-long work arrays
    (``mark`` persists across chunks); ``scal[4], scal[5]`` are the last step's number
    and instant. Otherwise as :func:`_run_sequential`.
    """
    m = S.shape[0]
    w = np.zeros(12)
    stack = np.zeros(256)
    pb = np.zeros(6)
    pd = np.zeros(6, dtype=np.int64)
    sink = np.zeros(1)
    tnow = scal[0]
    status = RUNNING
    while True:
        if nlog >= n_stop:
            status = ST_CHUNK
            break
        heap_repair_root(H, S)
        t = H[0, 0]
        status = _step_to(t, tnow, t_end, tol2, check_t1, agg, scal, div2)
        if status == RUNNING or status == ST_DIVERGED:
            tnow = t                  # the aggregates are at t
        if status != RUNNING:
            break
        # the step: who is due at t, decided before any of them broadcasts
        nb = _due_at(H, S, t, nodes, due)
        if nb > 1:
            due[:nb] = np.sort(due[:nb])
        if t == scal[5]:
            scal[4] += 1.0
        else:
            scal[4] = 0.0
            scal[5] = t
        step = int(scal[4])
        stamp = nlog
        nd = 0  # agents to reschedule (nodes is free again: the walk is done)
        stop = False
        # one agent in the step (the usual case): its listeners' crossings depend on their
        # own rows only, so they are rescheduled at once, as in the sequential loop
        single = nb == 1
        for b in range(nb):
            if nlog >= n_hard:
                status = ST_MAX
                stop = True
                break
            i = due[b]
            _advance(kind, P, S, i, t, w)
            yi = S[i, CY]
            dxh = yi - S[i, CXH]
            S[i, CXH] = yi
            log_a[nlog] = i
            log_t[nlog] = t
            log_v[nlog] = yi
            log_s[nlog] = step
            nlog += 1
            if Z[i, 0] > -INF:
                d = t - Z[i, 0]
                ld = Z[i, 1]
                if d <= zeno_ratio * ld or (d == 0.0 and ld == 0.0):
                    Z[i, 2] += 1.0
                else:
                    Z[i, 2] = 0.0
                Z[i, 1] = d
                if Z[i, 2] >= zeno_patience:
                    r = d / ld if ld > 0.0 else 0.0
                    scal[2] = t + d * r / (1.0 - r) if r < 1.0 else t
                    out_i[1] = i
                    Z[i, 0] = t
                    status = ST_ZENO
                    stop = True
                    break
            Z[i, 0] = t
            _retune(kind, P, S, i, t, w, indptr, indices, data, agg)
            if single:
                touch = H[int(S[i, CPOS]), 0]
                for p in range(rptr[i], rptr[i + 1]):
                    touch += H[int(S[rind[p], CPOS]), 0]
                sink[0] += touch
                heap_key(H, S, i, _crossing(kind, P, h, S, i, w, stack, pb, pd, t))
            elif mark[i] != stamp:
                mark[i] = stamp
                nodes[nd] = i
                nd += 1
            for p in range(rptr[i], rptr[i + 1]):
                r_ = rind[p]
                if r_ != i:
                    _advance(kind, P, S, r_, t, w)
                    du = rdata[p] * dxh
                    uo = S[r_, CU]
                    un = uo + du
                    S[r_, CU] = un
                    agg[1] += S[r_, CY] * du
                    agg[2] += un * un - uo * uo
                    if single:
                        heap_key(H, S, r_, _crossing(kind, P, h, S, r_, w, stack, pb, pd, t))
                    elif mark[r_] != stamp:
                        mark[r_] = stamp
                        nodes[nd] = r_
                        nd += 1
        if stop:
            break
        # new crossings, all from the values after the whole step
        for q in range(nd):
            r_ = nodes[q]
            heap_key(H, S, r_, _crossing(kind, P, h, S, r_, w, stack, pb, pd, t))
        scal[3] += nb
        if scal[3] >= m:
            _norm_aggregates(S, tnow, agg)
            scal[3] = 0.0
    scal[0] = tnow
    out_i[0] = nlog
    return status


@_jit
def run_chunk(kind, P, h, S, H, indptr, indices, data, rptr, rind, rdata,
              log_a, log_t, log_v, log_s, nlog, n_stop, n_hard, t_end, tol2, check_t1,
              Z, zeno_patience, zeno_ratio, agg, scal, out_i, div2, simultaneous,
              nodes, due, mark):
    """Process broadcasts until a stop; returns a status code.

    ``simultaneous`` selects the tie semantics: :func:`_run_simultaneous` (every agent
    due at an instant decides from the values held just before it, a cascade of steps
    at one instant; sampled: once per sample) or :func:`_run_sequential` (one at a time,
    lowest index first). ``log_s[k]`` is broadcast ``k``'s step at its instant.

    ``div2`` bounds ``sum_i y_i^2 = ||x - c 1||^2``: when the running sum passes it
    at a broadcast, the run stops with :data:`ST_DIVERGED` (the bound and why a
    stable run never reaches it: :func:`consensus.distributed.engine.divergence_bound`).

    ``Z[i] = [last broadcast time, last interval, shrink count]`` per agent;
    ``scal = [t_now, T1, zeno_time, since_resync, last step, its instant]``; ``out_i =
    [nlog, zeno_agent]``. Every agent has one heap entry (see :func:`heap_key`).
    """
    if simultaneous:
        return _run_simultaneous(kind, P, h, S, H, indptr, indices, data, rptr, rind, rdata,
                                 log_a, log_t, log_v, log_s, nlog, n_stop, n_hard, t_end, tol2,
                                 check_t1, Z, zeno_patience, zeno_ratio, agg, scal, out_i, div2,
                                 nodes, due, mark)
    return _run_sequential(kind, P, h, S, H, indptr, indices, data, rptr, rind, rdata,
                           log_a, log_t, log_v, log_s, nlog, n_stop, t_end, tol2, check_t1,
                           Z, zeno_patience, zeno_ratio, agg, scal, out_i, div2)


# ------------------------------------------------------------------ replay (figures)
@_jit
def _replay_advance(r, t, y, u, tau, last, wanted, out_a, out_t, out_y, nv):
    """Agent ``r``'s state advanced to ``t`` (linear since its last update), and a vertex
    written there when ``r`` is wanted and has none at ``t`` yet; the new vertex count."""
    dt = t - tau[r]
    if dt != 0.0:
        y[r] = y[r] + u[r] * dt
        tau[r] = t
    if wanted[r] and last[r] != t:
        out_a[nv] = r
        out_t[nv] = t
        out_y[nv] = y[r]
        last[r] = t
        nv += 1
    return nv


@_jit
def replay_vertices(m, ip, ix, dat, rp, rx, rdat, y, xh, u, ag, tm, wanted, out_a, out_t, out_y):
    """The vertices of the exact trajectories, replayed from a broadcast log
    (:func:`consensus.distributed.replay.trajectory_vertices`, which documents it), with
    the engine's arithmetic: each broadcaster's control summed afresh over its row in
    order, each listener's moved by ``a_ri * dxh``. ``y``, ``xh`` are the deviations from
    the reference at ``t = 0``; ``u`` the controls there; all three are advanced in place.
    Writes the vertices of ``wanted`` agents, in log order, to ``out_a``, ``out_t``,
    ``out_y`` (sized for the worst case by the caller) and returns their count, then
    ``tau`` (each agent's last update time) in ``out_t[-m:]``."""
    tau = np.zeros(m)
    last = np.zeros(m)                 # the agent's last vertex time (vertex at 0 given)
    nv = 0
    for k in range(ag.shape[0]):
        i = ag[k]
        t = tm[k]
        nv = _replay_advance(i, t, y, u, tau, last, wanted, out_a, out_t, out_y, nv)
        dxh = y[i] - xh[i]
        xh[i] = y[i]
        acc = 0.0
        for p in range(ip[i], ip[i + 1]):
            acc += dat[p] * (xh[ix[p]] - xh[i])
        u[i] = acc
        for p in range(rp[i], rp[i + 1]):
            r = rx[p]
            if r != i:
                nv = _replay_advance(r, t, y, u, tau, last, wanted, out_a, out_t, out_y, nv)
                u[r] = u[r] + rdat[p] * dxh
    out_t[out_t.shape[0] - m:] = tau
    return nv
