/* compare.cl - rotcli compare's sync and per-row errors in one pass (rotcli/engine/compare.py;
 * the NumPy reference is rotcli/reference/compare.py, docs/compare.md).
 *
 * One REF row per work-item (VW = 1: PoCL vectorises the plain arithmetic across work-items):
 *   1. key search: the largest k in [0, nk - 2] with t_k <= tau (a bisection over EST's key
 *      times, in seconds from REF's first time);
 *   2. EST at tau: slerp of keys k, k+1 (aligned into one hemisphere by the host) at the
 *      fraction (tau - t_k) / (t_k+1 - t_k), clamped to [0, 1], with the angle
 *      2 atan2(|p - r|, |p + r|) (as resample.cl's qslerp), then A . EST . B;
 *   3. the error rotation REF^-1 . EST (world = 0) or EST . REF^-1 (world = 1) and its angle
 *      2 atan2(|v|, |w|).
 * Times come as hi + lo pairs (lo is 0 in double precision), so that in single precision
 * tau - t_k keeps ~1e-7 of the step on long tracks.
 * Outputs: est (m x 4), err (m x 4), angle (m), quaternions wxyz.
 */
#include "rotmath.h"

INLINE qv qload(__global const real *p, int i)
{
    qv q;
    q.w = p[4 * (size_t)i];
    q.x = p[4 * (size_t)i + 1];
    q.y = p[4 * (size_t)i + 2];
    q.z = p[4 * (size_t)i + 3];
    return q;
}

INLINE void qstore(__global real *p, int i, qv q)
{
    p[4 * (size_t)i] = q.w;
    p[4 * (size_t)i + 1] = q.x;
    p[4 * (size_t)i + 2] = q.y;
    p[4 * (size_t)i + 3] = q.z;
}

INLINE qv qconj(qv q)
{
    q.x = -q.x;
    q.y = -q.y;
    q.z = -q.z;
    return q;
}

/* slerp from p (h = 0) to r (h = 1), no sign flip: resample.cl's qslerp at VW = 1. */
INLINE qv slerp1(qv p, qv r, real h)
{
    real dw = p.w - r.w, dx = p.x - r.x, dy = p.y - r.y, dz = p.z - r.z;
    real sw = p.w + r.w, sx = p.x + r.x, sy = p.y + r.y, sz = p.z + r.z;
    real om = K(2.0) * ratan2(SQRT(dw * dw + dx * dx + dy * dy + dz * dz),
                              SQRT(sw * sw + sx * sx + sy * sy + sz * sz));
    real s = rsin_0pi(om);
    qv o;
    if (!(s > K(0.0))) {
        o.w = (K(1.0) - h) * p.w + h * r.w;
        o.x = (K(1.0) - h) * p.x + h * r.x;
        o.y = (K(1.0) - h) * p.y + h * r.y;
        o.z = (K(1.0) - h) * p.z + h * r.z;
        return o;
    }
    /* divide (not multiply by 1/s): h = 0 and h = 1 give weights of exactly 1 and 0 */
    real wa = rsin_0pi((K(1.0) - h) * om) / s, wb = rsin_0pi(h * om) / s;
    o.w = wa * p.w + wb * r.w;
    o.x = wa * p.x + wb * r.x;
    o.y = wa * p.y + wb * r.y;
    o.z = wa * p.z + wb * r.z;
    return o;
}

__kernel void sync_errors(__global const real *kt, __global const real *kt_lo, __global const real *kq,
                          const int nk, __global const real *tau, __global const real *tau_lo,
                          __global const real *rq, const int m, const int world,
                          __global const real *ab, __global real *est, __global real *err,
                          __global real *angle)
{
    const int i = (int)get_global_id(0);
    if (i >= m) return;
    const real th = tau[i], tl = tau_lo[i];
    int k = 0, len = nk - 1;
    while (len > 1) {
        const int step = len >> 1;
        const int mid = k + step;
        k = ((th - kt[mid]) + (tl - kt_lo[mid])) >= K(0.0) ? mid : k;
        len -= step;
    }
    const real num = (th - kt[k]) + (tl - kt_lo[k]);
    const real den = (kt[k + 1] - kt[k]) + (kt_lo[k + 1] - kt_lo[k]);
    real h = num / den;
    h = h < K(0.0) ? K(0.0) : (h > K(1.0) ? K(1.0) : h);
    qv e = slerp1(qload(kq, k), qload(kq, k + 1), h);
    e = qmul(qmul(qload(ab, 0), e), qload(ab, 1));
    qstore(est, i, e);
    const qv rc = qconj(qload(rq, i));
    const qv d = world ? qmul(e, rc) : qmul(rc, e);
    qstore(err, i, d);
    angle[i] = K(2.0) * ratan2(SQRT(d.x * d.x + d.y * d.y + d.z * d.z), vabs(d.w));
}
