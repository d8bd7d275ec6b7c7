/* resample.cl - slerp and squad evaluation of a rotation track at arbitrary output times.
 *
 * The math is rotcli/reference/resample.py (read its docstring for the squad control
 * points).  The host prepares, per segment k (keys k -> k+1), one row of `seg`:
 *
 *   [0..3]   q_k (w x y z)            [4..7]   q_k+1
 *   [8]      W   = sphere angle q_k..q_k+1    [9]  1/sin W (0 when W == 0)
 *   [10]     1/dt_k, negated when the segment is longer than --max-gap
 *   [11]     unused
 *   squad only (row width 24):
 *   [12..15] a_k (outgoing control)   [16..19] b_k+1 (incoming control)
 *   [20]     W_ab = sphere angle a_k..b_k+1   [21] 1/sin W_ab (0 when W_ab == 0)
 *
 * Key times are relative to the first key.  In single precision they (and the output
 * times) come as a hi + lo pair of floats (split = 1), so that tau - t_k keeps ~1e-7 of
 * the step even on long tracks; the search compares (tau_hi - t_hi) + (tau_lo - t_lo)
 * with 0 too, since a sample within a float of a key must land on the right side of it.
 *
 * Each work-item evaluates VW consecutive output samples as one vector (PoCL vectorises
 * sin/atan2 only across vector lanes).  Key search: a branch-free binary search of all
 * lanes together, over [bounds[2g], bounds[2g+1]] for work-group g when the output times
 * are sorted (the host finds those bounds with two bisections per work-group), else over
 * every segment.
 *
 * mode: 0 = clamp outside the key range, 1 = NaN outside.
 */
#include "rotmath.h"

#if VW == 1
#define IVSTORE(v, p) (*(p) = (v))
#else
#define IVSTORE(v, p) CAT(vstore, VW)((v), 0, (p))
#endif

/* Lanes of p[ix[j] * sw + c], built as a vector literal: PoCL keeps a private array
 * filled in a loop in memory, which made these gathers the dearest part of the kernel. */
#define GJ(j) p[(size_t)ix[j] * sw + c]
#if VW == 1
#define GATHER_LANES (GJ(0))
#elif VW == 2
#define GATHER_LANES ((rv)(GJ(0), GJ(1)))
#elif VW == 4
#define GATHER_LANES ((rv)(GJ(0), GJ(1), GJ(2), GJ(3)))
#elif VW == 8
#define GATHER_LANES ((rv)(GJ(0), GJ(1), GJ(2), GJ(3), GJ(4), GJ(5), GJ(6), GJ(7)))
#else
#define GATHER_LANES ((rv)(GJ(0), GJ(1), GJ(2), GJ(3), GJ(4), GJ(5), GJ(6), GJ(7), \
                           GJ(8), GJ(9), GJ(10), GJ(11), GJ(12), GJ(13), GJ(14), GJ(15)))
#endif

INLINE rv gather_rows(__global const real *p, const ireal ix[VW], int sw, int c)
{
    return GATHER_LANES;
}

INLINE qv gather_quat(__global const real *seg, const ireal ix[VW], int sw, int c)
{
    qv q;
    q.w = gather_rows(seg, ix, sw, c);
    q.x = gather_rows(seg, ix, sw, c + 1);
    q.y = gather_rows(seg, ix, sw, c + 2);
    q.z = gather_rows(seg, ix, sw, c + 3);
    return q;
}

/* wa * p + wb * r */
INLINE qv qlerp2(qv p, qv r, rv wa, rv wb)
{
    qv o;
    o.w = wa * p.w + wb * r.w;
    o.x = wa * p.x + wb * r.x;
    o.y = wa * p.y + wb * r.y;
    o.z = wa * p.z + wb * r.z;
    return o;
}

/* slerp with the sphere angle W and 1/sin W known (inv_s == 0 means W == 0). */
INLINE qv qslerp_known(qv p, qv r, rv h, rv om, rv inv_s)
{
    iv zero = inv_s == K(0.0);
    rv wa = SEL(rsin_0pi((K(1.0) - h) * om) * inv_s, K(1.0) - h, zero);
    rv wb = SEL(rsin_0pi(h * om) * inv_s, h, zero);
    return qlerp2(p, r, wa, wb);
}

/* slerp from p (h = 0) to r (h = 1), angle 2 atan2(|p - r|, |p + r|), no sign flip. */
INLINE qv qslerp(qv p, qv r, rv h)
{
    rv dw = p.w - r.w, dx = p.x - r.x, dy = p.y - r.y, dz = p.z - r.z;
    rv sw = p.w + r.w, sx = p.x + r.x, sy = p.y + r.y, sz = p.z + r.z;
    rv om = K(2.0) * ratan2(SQRT(dw * dw + dx * dx + dy * dy + dz * dz),
                           SQRT(sw * sw + sx * sx + sy * sy + sz * sz));
    rv s = rsin_0pi(om);
    iv zero = !(s > K(0.0));
    rv inv_s = K(1.0) / SEL(s, (rv)(K(1.0)), zero);
    rv wa = SEL(rsin_0pi((K(1.0) - h) * om) * inv_s, K(1.0) - h, zero);
    rv wb = SEL(rsin_0pi(h * om) * inv_s, h, zero);
    return qlerp2(p, r, wa, wb);
}

__kernel void resample(__global const real *kt, __global const real *kt_lo,
                       __global const real *seg, const int sw, const int squad,
                       __global const real *ot, __global const real *ot_lo, const int split,
                       __global const int *bounds, const int sorted,
                       __global real *out, const int n, const int m, const int mode)
{
    const int base = (int)get_global_id(0) * VW;
    if (base >= m) return;
    const int nseg = n - 1;

    rv tau = gather(ot, base, 0, 1, m);
    rv tau_lo = split ? gather(ot_lo, base, 0, 1, m) : (rv)(K(0.0));

    /* ---- key search: largest k in [lo, hi] with kt[k] <= tau (lo when none) */
    int lo = 0, hi = nseg - 1;
    if (sorted) { /* lanes past m hold tau = 0: the walk leaves them at lane m-1's segment */
        const int g = (int)get_group_id(0);
        lo = bounds[2 * g];
        hi = bounds[2 * g + 1];
    }
    ireal ix[VW];
    if (sorted) {
        /* lane 0: scalar bisection in the work-group's range, then walk lane by lane */
        real ts[VW], tl[VW];
        VSTORE(tau, ts);
        VSTORE(tau_lo, tl);
        int kk = lo, len = hi - lo + 1;
        while (len > 1) {
            const int step = len >> 1;
            const int mid = kk + step;
            real dm = ts[0] - kt[mid];
            if (split) dm += tl[0] - kt_lo[mid];
            kk = dm >= K(0.0) ? mid : kk;
            len -= step;
        }
        ix[0] = kk;
        for (int j = 1; j < VW; j++) {
            while (kk < hi) {
                real dm = ts[j] - kt[kk + 1];
                if (split) dm += tl[j] - kt_lo[kk + 1];
                if (dm < K(0.0)) break;
                kk++;
            }
            ix[j] = kk;
        }
    } else {
        /* every lane bisects all segments together, branch-free */
        iv k = (iv)(lo);
        int len = hi - lo + 1;
        while (len > 1) {
            const int step = len >> 1;
            iv mid = k + (iv)(step);
            IVSTORE(mid, ix);
            rv dm = tau - gather_rows(kt, ix, 1, 0);
            if (split) dm += tau_lo - gather_rows(kt_lo, ix, 1, 0);
            k = SEL(k, mid, dm >= K(0.0));
            len -= step;
        }
        IVSTORE(k, ix);
    }

    /* ---- local time in the segment */
    rv d = tau - gather_rows(kt, ix, 1, 0);
    if (split) d += tau_lo - gather_rows(kt_lo, ix, 1, 0);
    rv inv_dt = gather_rows(seg, ix, sw, 10);
    rv t = d * vabs(inv_dt);
    iv gap = inv_dt < K(0.0) && t > K(0.0) && t < K(1.0);
    rv before = (tau - kt[0]) + (split ? tau_lo - kt_lo[0] : (rv)(K(0.0)));
    rv after = (tau - kt[n - 1]) + (split ? tau_lo - kt_lo[n - 1] : (rv)(K(0.0)));
    iv outside = before < K(0.0) || after > K(0.0);
    t = vmin(vmax(t, K(0.0)), K(1.0));

    /* ---- evaluation */
    qv q0 = gather_quat(seg, ix, sw, 0);
    qv q1 = gather_quat(seg, ix, sw, 4);
    qv p = qslerp_known(q0, q1, t, gather_rows(seg, ix, sw, 8), gather_rows(seg, ix, sw, 9));
    if (squad) {
        qv a = gather_quat(seg, ix, sw, 12);
        qv b = gather_quat(seg, ix, sw, 16);
        qv r = qslerp_known(a, b, t, gather_rows(seg, ix, sw, 20), gather_rows(seg, ix, sw, 21));
        p = qslerp(p, r, K(2.0) * t * (K(1.0) - t));
    }
    /* keys exactly: t = 0 and t = 1 are the end keys bit for bit */
    iv at0 = t == K(0.0), at1 = t == K(1.0);
    p.w = SEL(SEL(p.w, q0.w, at0), q1.w, at1);
    p.x = SEL(SEL(p.x, q0.x, at0), q1.x, at1);
    p.y = SEL(SEL(p.y, q0.y, at0), q1.y, at1);
    p.z = SEL(SEL(p.z, q0.z, at0), q1.z, at1);

    iv nan_out = gap || ((iv)(mode == 1) && outside);
    rv nanv = (rv)(NAN);
    scatter(out, SEL(p.w, nanv, nan_out), base, 0, 4, m);
    scatter(out, SEL(p.x, nanv, nan_out), base, 1, 4, m);
    scatter(out, SEL(p.y, nanv, nan_out), base, 2, 4, m);
    scatter(out, SEL(p.z, nanv, nan_out), base, 3, 4, m);
}

/* ------------------------------------------------------------------ segment table
 *
 * One row of `seg` (layout above) per segment k = keys k -> k+1, VW segments per
 * work-item: the squad control points of rotcli/reference/resample.py (squad_controls),
 * computed here so that the host's O(keys) work is only the hemisphere alignment.
 * q: (n, 4) aligned keys; dt: (n-1,) segment durations, negated for segments longer than
 * --max-gap.
 */

#define CLAMP_ROW(i) ((i) < 0 ? 0 : (i) > n - 1 ? n - 1 : (i)) /* clamp() was a library call */
#define GK(j) p[(size_t)CLAMP_ROW(base + (j) + off) * k + c]
#if VW == 1
#define GATHER_ROWS (GK(0))
#elif VW == 2
#define GATHER_ROWS ((rv)(GK(0), GK(1)))
#elif VW == 4
#define GATHER_ROWS ((rv)(GK(0), GK(1), GK(2), GK(3)))
#elif VW == 8
#define GATHER_ROWS ((rv)(GK(0), GK(1), GK(2), GK(3), GK(4), GK(5), GK(6), GK(7)))
#else
#define GATHER_ROWS ((rv)(GK(0), GK(1), GK(2), GK(3), GK(4), GK(5), GK(6), GK(7), \
                          GK(8), GK(9), GK(10), GK(11), GK(12), GK(13), GK(14), GK(15)))
#endif

/* Column c of rows base+off .. base+off+VW-1 of an (n, k) array, rows clamped to [0, n-1]. */
INLINE rv gather_off(__global const real *p, int base, int off, int c, int k, int n)
{
    return GATHER_ROWS;
}

INLINE qv gather_key(__global const real *q, int base, int off, int n)
{
    qv r;
    r.w = gather_off(q, base, off, 0, 4, n);
    r.x = gather_off(q, base, off, 1, 4, n);
    r.y = gather_off(q, base, off, 2, 4, n);
    r.z = gather_off(q, base, off, 3, 4, n);
    return r;
}

INLINE qv qconj(qv q)
{
    q.x = -q.x; q.y = -q.y; q.z = -q.z;
    return q;
}

/* log of a unit quaternion: the half-angle vector (w slot 0). ratan2(|v|, w)/|v| has no
 * cancellation; |v| == 0 gives 1/w. */
INLINE qv qlog(qv q)
{
    rv s = SQRT(q.x * q.x + q.y * q.y + q.z * q.z);
    iv zero = !(s > K(0.0));
    rv f = SEL(ratan2(s, q.w) / SEL(s, (rv)(K(1.0)), zero), K(1.0) / q.w, zero);
    qv u;
    u.w = (rv)(K(0.0));
    u.x = q.x * f; u.y = q.y * f; u.z = q.z * f;
    return u;
}


/* exp of a pure quaternion (w ignored) */
INLINE qv qexp(qv u)
{
    rv a2 = u.x * u.x + u.y * u.y + u.z * u.z;
    /* |u| <= pi/2: the half-angle series of 2|u| (sin |u| / |u| = 2 f); else sin/cos */
    rv c, f;
    iv wide = half_angle_series(K(4.0) * a2, &c, &f);
    f = K(2.0) * f;
    if (ANY(wide)) {
        rv a = SQRT(a2);
        rv cw, sw = SINCOS(a, &cw);
        c = SEL(c, cw, wide);
        f = SEL(f, sw / SEL(a, (rv)(K(1.0)), !wide), wide);
    }
    qv q;
    q.w = c;
    q.x = u.x * f; q.y = u.y * f; q.z = u.z * f;
    return q;
}

INLINE rv sphere_angle(qv p, qv r)
{
    rv dw = p.w - r.w, dx = p.x - r.x, dy = p.y - r.y, dz = p.z - r.z;
    rv sw = p.w + r.w, sx = p.x + r.x, sy = p.y + r.y, sz = p.z + r.z;
    return K(2.0) * ratan2(SQRT(dw * dw + dx * dx + dy * dy + dz * dz),
                          SQRT(sw * sw + sx * sx + sy * sy + sz * sz));
}

INLINE rv inv_sin(rv om)
{
    rv s = rsin_0pi(om);
    iv pos = s > K(0.0);
    return SEL((rv)(K(0.0)), K(1.0) / SEL((rv)(K(1.0)), s, pos), pos);
}

/* Columns col..col+9 of a segment row: the two ends p and r of an arc, its angle on the
 * unit sphere and 1/sin of it (what slerp needs at evaluation). */
INLINE void store_arc(__global real *seg, qv p, qv r, int col, int base, int sw, int nseg)
{
    scatter(seg, p.w, base, col + 0, sw, nseg); scatter(seg, p.x, base, col + 1, sw, nseg);
    scatter(seg, p.y, base, col + 2, sw, nseg); scatter(seg, p.z, base, col + 3, sw, nseg);
    scatter(seg, r.w, base, col + 4, sw, nseg); scatter(seg, r.x, base, col + 5, sw, nseg);
    scatter(seg, r.y, base, col + 6, sw, nseg); scatter(seg, r.z, base, col + 7, sw, nseg);
    rv om = sphere_angle(p, r);
    scatter(seg, om, base, col + 8, sw, nseg);
    scatter(seg, inv_sin(om), base, col + 9, sw, nseg);
}


__kernel void segments(__global const real *q, __global const real *dt, __global real *seg,
                       const int sw, const int squad, const int n)
{
    const int nseg = n - 1;
    const int base = (int)get_global_id(0) * VW;
    if (base >= nseg) return;
    qv q0 = gather_key(q, base, 0, n);
    qv q1 = gather_key(q, base, 1, n);
    rv dts = gather_off(dt, base, 0, 0, 1, nseg);
    rv d = vabs(dts);
    store_arc(seg, q0, q1, 0, base, sw, nseg);
    scatter(seg, SEL(K(1.0) / d, -(K(1.0) / d), dts < K(0.0)), base, 10, sw, nseg);
    scatter(seg, (rv)(K(0.0)), base, 11, sw, nseg);
    if (!squad) return;

    /* neighbours (clamped at the ends, where the one-sided tangent is used instead) */
    qv qm = gather_key(q, base, -1, n);
    qv q2 = gather_key(q, base, 2, n);
    rv dm = vabs(gather_off(dt, base, -1, 0, 1, nseg));
    rv dn = vabs(gather_off(dt, base, 1, 0, 1, nseg));
    qv L = qlog(qmul(qconj(q0), q1));
    qv Lm = qlog(qmul(qconj(qm), q0));
    qv Ln = qlog(qmul(qconj(q1), q2));
    rv kidx = (rv)(K(0.0));
    {
        real t[VW];
        for (int j = 0; j < VW; j++) t[j] = (real)(base + j);
        kidx = VLOAD(t);
    }
    iv first = kidx == K(0.0);
    iv last = kidx == (real)(nseg - 1);
    /* T_k and T_k+1 (half angular velocities per unit time) */
    rv im = K(1.0) / (dm + d), ip = K(1.0) / (d + dn), id = K(1.0) / d;
    rv t0x = SEL((Lm.x + L.x) * im, L.x * id, first);
    rv t0y = SEL((Lm.y + L.y) * im, L.y * id, first);
    rv t0z = SEL((Lm.z + L.z) * im, L.z * id, first);
    rv t1x = SEL((L.x + Ln.x) * ip, L.x * id, last);
    rv t1y = SEL((L.y + Ln.y) * ip, L.y * id, last);
    rv t1z = SEL((L.z + Ln.z) * ip, L.z * id, last);
    qv oa, ob;
    oa.w = ob.w = (rv)(K(0.0));
    oa.x = K(0.5) * (t0x * d - L.x); oa.y = K(0.5) * (t0y * d - L.y); oa.z = K(0.5) * (t0z * d - L.z);
    ob.x = K(0.5) * (L.x - t1x * d); ob.y = K(0.5) * (L.y - t1y * d); ob.z = K(0.5) * (L.z - t1z * d);
    qv a = qmul(q0, qexp(oa));
    qv b = qmul(q1, qexp(ob));
    store_arc(seg, a, b, 12, base, sw, nseg);
    scatter(seg, (rv)(K(0.0)), base, 22, sw, nseg);
    scatter(seg, (rv)(K(0.0)), base, 23, sw, nseg);
}
