"""numba kernels of the explicit embedded Runge-Kutta integrator with event location.

The integrator is generic over the right-hand side: ``integrate_fourier`` (and ``integrate``,
the same kernel without quadrature) calls three functions with fixed signatures through
pointers, so one cached compilation serves every model (``function_addresses`` gives the
pointers; the call through one costs a few ns against ~50-150 ns for an evaluation),

    rhs(t, u, fp, ip, modes, out)       out = du/dt                       (RHS_SIG)
    events(t, u, fp, ip, modes, g)      g[k], switching functions         (RHS_SIG)
    apply_event(t, u, fp, ip, modes, k) switch after event k; may edit u  (APPLY_SIG)

``fp`` (float64) and ``ip`` (int64) carry every parameter, so a new force level or frequency
reuses the compiled code; ``modes`` (int64) is the discrete state, constant inside a step, so
the vector field is smooth on every step. Event ``k`` fires when ``g[k]`` goes from ``> 0`` at
the start of an accepted step to ``<= 0`` at its end; its time is located on the step's dense
output (Illinois regula falsi) and the step is *retaken* from its start to exactly that time, so
the solution keeps the method's order across the switch (Hairer, Norsett, Wanner, Sec. II.6).
``events`` may read only ``u[:n_event_state]`` (the interpolant fills just those entries).

A switching function can also dip below zero and come back inside one step (a contact closing
briefly at a peak, a slip interval nucleating inside a stick phase), with ``g > 0`` at both
ends. The slope ``dg/dt`` is therefore taken at both ends of every step, as the difference of
``g`` along the vector field over ``DELTA`` of the step (exact for the switching functions
linear in ``u`` of ``shooting.plant._structure``; only its sign is used). When it goes from ``< 0``
to ``> 0`` the minimum is located on the dense output (regula falsi on the slope of ``g``
along the interpolant's derivative); if ``g <= 0`` there, the event fires at the first root,
between the step's start and the minimum.

``integrate_fourier`` also accumulates, for the components ``u[q_index]``, the integrals

    I_0 = int u dt,   I_k = int u cos(k t) dt,   I_{N+k} = int u sin(k t) dt   (k = 1..N)

over ``[t0, t1]``, step by step on the dense output with Gauss-Legendre panels (``n_gauss``
nodes on ``ceil(N |h| / max_phase)`` panels per step, so each panel spans at most
``max_phase`` radians of the highest harmonic). Unlike quadrature states integrated alongside
``u``, they do not enter the step-size control (which they would shrink to resolve
``cos(N t)``), and they keep the interpolant's accuracy across events, where every retaken
step ends exactly at the switch.

Importing this module compiles (or loads from the cache) the kernels; the orchestration code
imports it lazily so that ``import shooting`` compiles nothing.
"""
import numpy as np
from numba import njit, types

from ._intrinsics import function_at

F1 = types.float64[::1]
F2 = types.float64[:, ::1]
I1 = types.int64[::1]
RHS_SIG = types.void(types.float64, F1, F1, I1, I1, F1)
APPLY_SIG = types.void(types.float64, F1, F1, I1, I1, types.int64)
RHS_TYPE = types.FunctionType(RHS_SIG)
APPLY_TYPE = types.FunctionType(APPLY_SIG)

# stats entries written by integrate()
ST_STEPS, ST_REJECTED, ST_EVENTS, ST_FEV, ST_STATUS = 0, 1, 2, 3, 4
STATUS_OK, STATUS_MAX_STEPS, STATUS_STEP_TOO_SMALL = 0, 1, 2

_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_EPS = 2.220446049250313e-16
# The integrator's loop and its helpers run without numba's reference counting (NRT): every
# array they touch is allocated by the entry point (integrate_fourier) and outlives the call.
# With NRT every array handed to a call is counted up and down, an atomic operation behind a
# function call each; numba's pruning pass does not reach into these branchy loops, and the
# counting cost as much as the arithmetic (~15 right-hand side calls per step, six arrays each).
hot = njit(cache=True, _nrt=False)

# slopes of the switching functions: difference over this fraction of the step (a fraction
# well above rounding, small against the curvature of g over a step)
DELTA = 1e-6


@hot
def _stages(rhs, t, u, h, fp, ip, modes, a, c, K, first, last, tmp):
    """Fill ``K[first:last]`` (``K[:first]`` known): ``K_i = f(t + c_i h, u + h sum a_ij K_j)``."""
    n = u.shape[0]
    for i in range(first, last):
        for m in range(n):
            tmp[m] = u[m]
        for j in range(i):
            aij = a[i, j]
            if aij != 0.0:
                for m in range(n):
                    tmp[m] += h * aij * K[j, m]
        rhs(t + c[i] * h, tmp, fp, ip, modes, K[i])


@hot
def _combine(u, h, w, K, s, out):
    """``out = u + h sum_{i<s} w_i K_i``."""
    n = u.shape[0]
    for m in range(n):
        acc = 0.0
        for i in range(s):
            acc += w[i] * K[i, m]
        out[m] = u[m] + h * acc


@hot
def _error_norm(u, unew, h, K, e, e_aux, has_aux, rtol, atol, n):
    """Scaled RMS error of the embedded estimate over ``u[:n]``; DOP853's combined
    5th/3rd-order form when ``has_aux`` (``dop853.f``: ``err5^2 / sqrt(err5^2 + 0.01 err3^2)``)."""
    s1 = e.shape[0]
    sq5 = 0.0
    sq3 = 0.0
    for m in range(n):
        sc = atol + rtol * max(abs(u[m]), abs(unew[m]))
        e5 = 0.0
        e3 = 0.0
        for i in range(s1):
            e5 += e[i] * K[i, m]
            e3 += e_aux[i] * K[i, m]
        sq5 += (e5 / sc) ** 2
        sq3 += (e3 / sc) ** 2
    if has_aux:
        den = sq5 + 0.01 * sq3
        if den == 0.0:
            return 0.0
        return abs(h) * sq5 / np.sqrt(den * n)
    return abs(h) * np.sqrt(sq5 / n)


@hot
def _dense_eval(u, h, K, dense, theta, n_lead, out):
    """``out[:n_lead] = u(t + theta h)`` from the interpolation weights ``dense``."""
    n_st, q = dense.shape
    for m in range(n_lead):
        acc = 0.0
        for i in range(n_st):
            wi = 0.0
            p = theta
            for k in range(q):
                wi += dense[i, k] * p
                p *= theta
            acc += wi * K[i, m]
        out[m] = u[m] + h * acc


@hot
def _locate(events, k, t, u, h, K, dense, n_lead, th_lo, th_hi, g_lo, g_hi, fp, ip, modes,
            buf, gbuf):
    """Smallest ``theta`` in (th_lo, th_hi] with ``g_k <= 0`` on the dense output, by the
    Illinois variant of regula falsi, to rounding. ``g_lo = g_k(th_lo) > 0 >= g_hi =
    g_k(th_hi)``."""
    lo, hi = th_lo, th_hi
    flo, fhi = g_lo, g_hi
    side = 0
    for _ in range(200):
        if hi - lo <= 4.0 * _EPS:
            break
        th = (lo * fhi - hi * flo) / (fhi - flo)
        if not (lo < th < hi):
            th = 0.5 * (lo + hi)
        _dense_eval(u, h, K, dense, th, n_lead, buf)
        events(t + th * h, buf, fp, ip, modes, gbuf)
        g = gbuf[k]
        if g > 0.0:
            lo, flo = th, g
            if side == 1:
                fhi *= 0.5
            side = 1
        else:
            hi, fhi = th, g
            if side == -1:
                flo *= 0.5
            side = -1
            if g == 0.0:
                break
    return hi


@hot
def _slopes(events, t, u, f, dt, n_lead, g, fp, ip, modes, buf, gbuf, dg):
    """``dg = (g(t + dt, u + dt f) - g) / dt``: the slopes of the switching functions ``g``
    (at ``t, u``) along the vector field ``f``."""
    for m in range(n_lead):
        buf[m] = u[m] + dt * f[m]
    events(t + dt, buf, fp, ip, modes, gbuf)
    for k in range(dg.shape[0]):
        dg[k] = (gbuf[k] - g[k]) / dt


@hot
def _dense_slope(events, k, t, u, h, K, dense, n_lead, th, fp, ip, modes, buf, dbuf, gbuf):
    """``(g_k, dg_k/dtheta)`` on the dense output at ``theta = th``, the slope along the
    interpolant's derivative ``du/dtheta`` (left in ``dbuf``)."""
    n_st, q = dense.shape
    _dense_eval(u, h, K, dense, th, n_lead, buf)
    for m in range(n_lead):
        acc = 0.0
        for i in range(n_st):
            wi = 0.0
            p = 1.0
            for j in range(q):
                wi += (j + 1) * dense[i, j] * p
                p *= th
            acc += wi * K[i, m]
        dbuf[m] = h * acc
    events(t + th * h, buf, fp, ip, modes, gbuf)
    g = gbuf[k]
    for m in range(n_lead):
        buf[m] += DELTA * dbuf[m]
    events(t + (th + DELTA) * h, buf, fp, ip, modes, gbuf)
    return g, (gbuf[k] - g) / DELTA


@hot
def _extremum(events, k, t, u, h, K, dense, n_lead, sgn, fp, ip, modes, buf, dbuf, gbuf):
    """An iterate ``theta`` in (0, 1) with ``sgn g_k(theta) > 0`` (``g_k <= 0`` past a minimum
    for ``sgn = -1``, ``g_k > 0`` before a maximum for ``sgn = +1``), searched on the dense
    output towards the extremum of ``g_k`` where the slope changes sign (the Illinois variant
    of regula falsi on the slope); ``(theta, g_k(theta))``, or ``(-1, 0)`` if ``g_k`` stays on
    the other side of zero."""
    lo, hi = 0.0, 1.0
    _, slo = _dense_slope(events, k, t, u, h, K, dense, n_lead, 0.0, fp, ip, modes, buf, dbuf,
                          gbuf)
    _, shi = _dense_slope(events, k, t, u, h, K, dense, n_lead, 1.0, fp, ip, modes, buf, dbuf,
                          gbuf)
    # search the minimum of -sgn g: its slope goes from < 0 to > 0
    slo, shi = -sgn * slo, -sgn * shi
    if not (slo < 0.0 < shi):
        return -1.0, 0.0  # the interpolant's slopes disagree with the step ends'
    side = 0
    for _ in range(100):
        if hi - lo <= 1e-12:
            break
        th = (lo * shi - hi * slo) / (shi - slo)
        if not (lo < th < hi):
            th = 0.5 * (lo + hi)
        g, sl = _dense_slope(events, k, t, u, h, K, dense, n_lead, th, fp, ip, modes, buf,
                             dbuf, gbuf)
        if (g > 0.0) == (sgn > 0):
            return th, g
        sl *= -sgn
        if sl < 0.0:
            lo, slo = th, sl
            if side == 1:
                shi *= 0.5
            side = 1
        else:
            hi, shi = th, sl
            if side == -1:
                slo *= 0.5
            side = -1
            if sl == 0.0:
                break
    return -1.0, 0.0


@hot
def _write_outputs(t_out, u_out, io, t, h, u, K, dense, upto):
    """Interpolate every output time in ``(t, upto]`` (inside the step ``[t, t + h]``)."""
    n_out = t_out.shape[0]
    nd = u_out.shape[1]
    while io < n_out and t_out[io] <= upto:
        _dense_eval(u, h, K, dense, (t_out[io] - t) / h, nd, u_out[io])
        io += 1
    return io


@hot
def _dense_weights(dense, th, w):
    """``w[i] = sum_k dense[i, k] th^(k+1)``: the interpolation weights at ``theta = th``."""
    n_st, nd = dense.shape
    for i in range(n_st):
        wi = 0.0
        p = th
        for k in range(nd):
            wi += dense[i, k] * p
            p *= th
        w[i] = wi


@njit(cache=True, _nrt=False, fastmath={"reassoc", "contract"})
def _fourier_step(t, h, u, K, dense, q_index, n_harm, gx, gw, max_phase, coef, W1, Wp, vals,
                  rot):
    """Add the step's share ``int_t^{t+h} u_q [1, cos k s, sin k s] ds`` to ``coef``
    (2 n_harm + 1, len(q_index)); ``K`` holds every dense-output stage of the step. ``W1``
    (n_ext, n_gauss): the interpolation weights at the nodes of a one-panel step, node index
    last; work arrays ``Wp`` (same shape), ``vals`` (len(q_index), n_gauss), ``rot`` (4,
    n_gauss).

    Every inner loop runs over the nodes, contiguous, and the sums over the nodes stay in
    registers with one update of ``coef`` per harmonic and component (reassociated: the
    reductions vectorize)."""
    n_st = dense.shape[0]
    nq = q_index.shape[0]
    ng = gx.shape[0]
    panels = max(1, int(np.ceil(n_harm * abs(h) / max_phase)))
    hp = h / panels
    c1, s1, ck, sk = rot[0], rot[1], rot[2], rot[3]
    for j in range(panels):
        W = W1
        if panels > 1:
            for g in range(ng):
                _dense_weights(dense, (j + gx[g]) / panels, rot[2])
                for i in range(n_st):
                    Wp[i, g] = rot[2, i]
            W = Wp
        # vals[q, g]: u_q at node g times the node's weight
        for q in range(nq):
            uq = u[q_index[q]]
            for g in range(ng):
                vals[q, g] = 0.0
            for i in range(n_st):
                hk = h * K[i, q_index[q]]
                if hk != 0.0:
                    for g in range(ng):
                        vals[q, g] += W[i, g] * hk
            for g in range(ng):
                vals[q, g] = (uq + vals[q, g]) * (gw[g] * hp)
        for g in range(ng):
            ts = t + (j + gx[g]) / panels * h
            c1[g], s1[g] = np.cos(ts), np.sin(ts)
            ck[g], sk[g] = 1.0, 0.0
        for q in range(nq):
            acc = 0.0
            for g in range(ng):
                acc += vals[q, g]
            coef[0, q] += acc
        for k in range(1, n_harm + 1):
            for g in range(ng):
                ck[g], sk[g] = ck[g] * c1[g] - sk[g] * s1[g], sk[g] * c1[g] + ck[g] * s1[g]
            for q in range(nq):
                ac = 0.0
                asn = 0.0
                for g in range(ng):
                    ac += vals[q, g] * ck[g]
                    asn += vals[q, g] * sk[g]
                coef[k, q] += ac
                coef[n_harm + k, q] += asn


@hot
def run(rhs, events, apply_event, n_events, n_event_state, t0, t1, u, fp, ip, modes,
        tableau, control, t_out, u_out, quadrature, stats, work):
    """The integrator: arguments of :func:`integrate` with ``tableau = (a, c, b, e, e_aux,
    dense, error_order)`` and ``control = (rtol, atol, h0, h_fixed, max_steps, n_err)`` as
    tuples (an inlined call takes fewer than 30 arguments; ``n_err``: the leading components
    whose error controls the step), plus ``quadrature = (q_index, n_harm, gx, gw,
    max_phase, coef)``: the Fourier integrals of ``u[q_index]`` are added to ``coef``
    (2 n_harm + 1, len(q_index)); gx, gw : Gauss-Legendre nodes and weights on ``[0, 1]``;
    max_phase : radians of ``cos(n_harm t)`` per panel. ``u`` (the state at ``t0``) is advanced
    in place to ``t1``; ``work``: zeros of :func:`work_size`."""
    a, c, b, e, e_aux, dense, error_order = tableau
    rtol, atol, h0, h_fixed, max_steps, n_err = control
    q_index, n_harm, gx, gw, max_phase, coef = quadrature
    n = u.shape[0]
    s = b.shape[0]
    n_ext = a.shape[0]
    has_aux = False
    for i in range(e_aux.shape[0]):
        if e_aux[i] != 0.0:
            has_aux = True
    expo = -1.0 / (error_order + 1.0)
    fixed = h_fixed > 0.0
    ng = max(n_events, 1)
    nq = q_index.shape[0]
    n_st, n_gx = dense.shape[0], gx.shape[0]
    K = work[:n_ext * n].reshape((n_ext, n))
    o = n_ext * n
    tmp, unew, buf, dbuf = (work[o:o + n], work[o + n:o + 2 * n], work[o + 2 * n:o + 3 * n],
                            work[o + 3 * n:o + 4 * n])
    o += 4 * n
    g0, g1, gbuf, dg0, dg1 = (work[o:o + ng], work[o + ng:o + 2 * ng],
                              work[o + 2 * ng:o + 3 * ng], work[o + 3 * ng:o + 4 * ng],
                              work[o + 4 * ng:o + 5 * ng])
    for k in range(ng):
        g0[k] = 1.0
        g1[k] = 1.0
        gbuf[k] = 1.0
    o += 5 * ng
    W1 = work[o:o + n_st * n_gx].reshape((n_st, n_gx))
    o += n_st * n_gx
    Wp = work[o:o + n_st * n_gx].reshape((n_st, n_gx))
    o += n_st * n_gx
    vals = work[o:o + nq * n_gx].reshape((nq, n_gx))
    o += nq * n_gx
    rot = work[o:o + 4 * max(n_gx, n_st)].reshape((4, max(n_gx, n_st)))
    quad = nq > 0
    for g in range(n_gx):
        _dense_weights(dense, gx[g], rot[0])
        for i in range(n_st):
            W1[i, g] = rot[0, i]
    for k in range(stats.shape[0]):
        stats[k] = 0
    t = t0
    rhs(t, u, fp, ip, modes, K[0])
    nfev = 1
    h = h_fixed if fixed else min(h0, t1 - t0)
    if n_events > 0:
        events(t, u, fp, ip, modes, g0)
        _slopes(events, t, u, K[0], DELTA * h, n_event_state, g0, fp, ip, modes, buf, gbuf, dg0)
    io = 0
    while io < t_out.shape[0] and t_out[io] <= t0:
        for m in range(u_out.shape[1]):
            u_out[io, m] = u[m]
        io += 1
    grid = 0
    k_new = -1
    t_target = t1
    attempts = 0
    while t < t1:
        if attempts >= max_steps:
            stats[ST_STATUS] = STATUS_MAX_STEPS
            break
        attempts += 1
        if fixed:
            t_target = min(t0 + (grid + 1) * h_fixed, t1)
            h = t_target - t
        elif t + h >= t1 or t1 - (t + h) < 1e-12 * h:
            h = t1 - t
        _stages(rhs, t, u, h, fp, ip, modes, a, c, K, 1, s, tmp)
        _combine(u, h, b, K, s, unew)
        rhs(t + h, unew, fp, ip, modes, K[s])
        nfev += s
        err = 0.0
        if not fixed:
            err = _error_norm(u, unew, h, K, e, e_aux, has_aux, rtol, atol, n_err)
            if not (err <= 1.0):
                if np.isfinite(err):
                    h *= max(_MIN_FACTOR, _SAFETY * err ** expo)
                else:
                    h *= _MIN_FACTOR
                stats[ST_REJECTED] += 1
                if h < 1e-14 * max(1.0, abs(t)):
                    stats[ST_STATUS] = STATUS_STEP_TOO_SMALL
                    break
                continue
        have_dense = False
        k_ev = -1
        theta = 2.0
        if n_events > 0:
            events(t + h, unew, fp, ip, modes, g1)
            _slopes(events, t + h, unew, K[s], DELTA * h, n_event_state, g1, fp, ip, modes, buf,
                    gbuf, dg1)
            for k in range(n_events):
                crossing = g0[k] > 0.0 and g1[k] <= 0.0
                # a function that has just switched starts at zero (either side, by rounding)
                # and rises: its crossing is the one after its maximum
                rebound = (k == k_new and not g0[k] > 0.0 and g1[k] <= 0.0
                           and dg0[k] > 0.0 and dg1[k] < 0.0)
                dip = g0[k] > 0.0 and g1[k] > 0.0 and dg0[k] < 0.0 and dg1[k] > 0.0
                if not (crossing or rebound or dip):
                    continue
                if not have_dense:
                    _stages(rhs, t, u, h, fp, ip, modes, a, c, K, s + 1, n_ext, tmp)
                    nfev += n_ext - s - 1
                    have_dense = True
                th = 2.0
                if crossing:
                    th = _locate(events, k, t, u, h, K, dense, n_event_state, 0.0, 1.0, g0[k],
                                 g1[k], fp, ip, modes, buf, gbuf)
                elif rebound:
                    tm, gm = _extremum(events, k, t, u, h, K, dense, n_event_state, 1.0, fp,
                                       ip, modes, buf, dbuf, gbuf)
                    if tm > 0.0:
                        th = _locate(events, k, t, u, h, K, dense, n_event_state, tm, 1.0, gm,
                                     g1[k], fp, ip, modes, buf, gbuf)
                else:
                    tm, gm = _extremum(events, k, t, u, h, K, dense, n_event_state, -1.0, fp,
                                       ip, modes, buf, dbuf, gbuf)
                    if tm > 0.0:
                        th = _locate(events, k, t, u, h, K, dense, n_event_state, 0.0, tm,
                                     g0[k], gm, fp, ip, modes, buf, gbuf)
                if th < theta:
                    theta, k_ev = th, k
        if k_ev >= 0:
            h_e = theta * h
            io = _write_outputs(t_out, u_out, io, t, h, u, K, dense, t + h_e)
            if theta >= 1.0:
                if quad:
                    _fourier_step(t, h, u, K, dense, q_index, n_harm, gx, gw, max_phase, coef,
                                  W1, Wp, vals, rot)
                for m in range(n):
                    u[m] = unew[m]
                if fixed:
                    grid += 1
                    t = t_target
                else:
                    t = t + h
            elif h_e > 4.0 * _EPS * max(1.0, abs(t)):
                # retake the step to land on the event with the method's full order
                _stages(rhs, t, u, h_e, fp, ip, modes, a, c, K, 1, s, tmp)
                _combine(u, h_e, b, K, s, unew)
                nfev += s - 1
                if quad:
                    rhs(t + h_e, unew, fp, ip, modes, K[s])
                    _stages(rhs, t, u, h_e, fp, ip, modes, a, c, K, s + 1, n_ext, tmp)
                    nfev += n_ext - s
                    _fourier_step(t, h_e, u, K, dense, q_index, n_harm, gx, gw, max_phase,
                                  coef, W1, Wp, vals, rot)
                for m in range(n):
                    u[m] = unew[m]
                t = t + h_e
            apply_event(t, u, fp, ip, modes, k_ev)
            k_new = k_ev
            rhs(t, u, fp, ip, modes, K[0])
            events(t, u, fp, ip, modes, g0)
            _slopes(events, t, u, K[0], DELTA * h, n_event_state, g0, fp, ip, modes, buf, gbuf,
                    dg0)
            nfev += 1
            stats[ST_EVENTS] += 1
            stats[ST_STEPS] += 1
            continue
        want_out = io < t_out.shape[0] and t_out[io] <= t + h
        if (want_out or quad) and not have_dense:
            _stages(rhs, t, u, h, fp, ip, modes, a, c, K, s + 1, n_ext, tmp)
            nfev += n_ext - s - 1
        if want_out:
            io = _write_outputs(t_out, u_out, io, t, h, u, K, dense, t + h)
        if quad:
            _fourier_step(t, h, u, K, dense, q_index, n_harm, gx, gw, max_phase, coef, W1,
                          Wp, vals, rot)
        if fixed:
            grid += 1
            t = t_target
        elif t + h >= t1:
            t = t1
        else:
            t = t + h
        for m in range(n):
            u[m] = unew[m]
            K[0, m] = K[s, m]
        k_new = -1
        for k in range(ng):
            g0[k] = g1[k]
            dg0[k] = dg1[k]
        stats[ST_STEPS] += 1
        if not fixed:
            if err == 0.0:
                h *= _MAX_FACTOR
            else:
                h *= min(_MAX_FACTOR, max(_MIN_FACTOR, _SAFETY * err ** expo))
    stats[ST_FEV] = nfev


@njit(cache=True)
def work_size(n, n_ext, n_events, n_gauss, n_dense, n_q):
    """Length of :func:`run`'s work array for ``n`` states, ``n_ext`` stages, ``n_events``
    switching functions, ``n_gauss`` nodes, ``n_dense`` interpolation stages, ``n_q``
    quadratures."""
    ng = max(n_events, 1)
    return (n_ext * n + 4 * n + 5 * ng + 2 * n_gauss * n_dense + n_gauss * n_q
            + 4 * max(n_gauss, n_dense))


_rhs_at = function_at(RHS_TYPE)
_apply_at = function_at(APPLY_TYPE)


@njit(types.float64[::1](I1, types.int64, types.int64, types.float64, types.float64, F1, F1, I1,
                         I1, F2, F1, F1, F1, F1, F2, types.float64, types.float64,
                         types.float64, types.float64, types.float64, types.int64,
                         types.int64, F1, F2, I1, types.int64, F1, F1, types.float64, F2, I1),
      cache=True)
def integrate_fourier(funcs, n_events, n_event_state, t0, t1, u0, fp, ip, modes, a, c, b, e,
                      e_aux, dense, error_order, rtol, atol, h0, h_fixed, max_steps, n_err,
                      t_out, u_out, q_index, n_harm, gx, gw, max_phase, coef, stats):
    """:func:`integrate` with the three functions as their addresses ``funcs``
    (:func:`function_addresses`) and the step size controlled by the error of ``u[:n_err]``
    only, plus the Fourier integrals of ``u[q_index]`` (module docstring) added to ``coef``
    (2 n_harm + 1, len(q_index)). gx, gw : Gauss-Legendre nodes and weights on ``[0, 1]``;
    max_phase : radians of ``cos(n_harm t)`` per panel."""
    u = u0.copy()
    work = np.zeros(work_size(u.shape[0], a.shape[0], n_events, gx.shape[0], dense.shape[0],
                              q_index.shape[0]))
    run(_rhs_at(funcs[0], funcs[1]), _rhs_at(funcs[2], funcs[3]), _apply_at(funcs[4], funcs[5]),
        n_events, n_event_state, t0, t1, u, fp, ip, modes,
        (a, c, b, e, e_aux, dense, error_order), (rtol, atol, h0, h_fixed, max_steps, n_err),
        t_out, u_out, (q_index, n_harm, gx, gw, max_phase, coef), stats, work)
    return u


_FUNCTIONS: dict = {}


def function_addresses(rhs, events, apply_event) -> np.ndarray:
    """int64 (6,): the C-wrapper and native addresses of three kernels compiled with
    ``RHS_SIG``, ``RHS_SIG``, ``APPLY_SIG``, for :func:`integrate_fourier`. Passed as integers,
    not as numba function values: unboxing a function value looks its address up in Python on
    every call (~10 us each). The kernels are kept referenced here, so the addresses stay valid."""
    key = (id(rhs), id(events), id(apply_event))
    if key not in _FUNCTIONS:
        from numba.experimental.function_type import _get_jit_address, _get_wrapper_address

        addresses = [get(f, sig) for f, sig in ((rhs, RHS_SIG), (events, RHS_SIG),
                                                (apply_event, APPLY_SIG))
                     for get in (_get_wrapper_address, _get_jit_address)]
        _FUNCTIONS[key] = (rhs, events, apply_event, np.array(addresses, dtype=np.int64))
    return _FUNCTIONS[key][3]


_NO_INDEX = np.zeros(0, dtype=np.int64)
_NO_NODES = np.zeros(0)
_NO_COEF = np.zeros((1, 0))


def integrate(rhs, events, apply_event, n_events, n_event_state, t0, t1, u0, fp, ip, modes,
              a, c, b, e, e_aux, dense, error_order,
              rtol, atol, h0, h_fixed, max_steps, t_out, u_out, stats):
    """Integrate ``u' = rhs`` from ``t0`` to ``t1 > t0``; return ``u(t1)``.

    a, c, b, e, e_aux, dense : the tableau (see ``shooting.engine.tableaux``).  error_order : order of
    the embedded estimate.  h_fixed > 0 selects fixed steps on the grid ``t0 + j h_fixed`` (the
    error estimate is ignored; events still split steps); otherwise steps adapt to ``rtol``,
    ``atol`` starting from ``h0``.  t_out : sorted output times in ``[t0, t1]``; ``u_out``
    (len(t_out), n_lead) receives the leading ``n_lead`` components there (dense output).
    modes : updated in place by the events.  stats : int64 (5,), see ``ST_*``.

    :func:`integrate_fourier` without quadrature (one compiled kernel serves both).
    """
    return integrate_fourier(function_addresses(rhs, events, apply_event), n_events,
                             n_event_state, t0, t1, u0, fp, ip, modes, a, c, b, e, e_aux, dense,
                             error_order, rtol, atol, h0, h_fixed, max_steps, u0.shape[0],
                             t_out, u_out,
                             _NO_INDEX, 0, _NO_NODES, _NO_NODES, 1.0, _NO_COEF, stats)
