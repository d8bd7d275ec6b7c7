/* rates.cl - angular velocity / acceleration of sampled rotations, and integration of
 * angular velocity as a parallel prefix scan of quaternion products.
 *
 * The math is rotcli/reference/rates.py (read its docstring).  One row per work-item
 * (built with VW=1): the windows differ from row to row, and PoCL vectorises this
 * straight-line arithmetic (no library calls: acos_over_sin, the half-angle series and
 * the inline sin/cos of rotmath.h) across work-items.
 */
#include "rotmath.h"

#define REACH 3

INLINE qv qload(__global const real *q, int i)
{
    qv r;
    r.w = q[4 * (size_t)i]; r.x = q[4 * (size_t)i + 1];
    r.y = q[4 * (size_t)i + 2]; r.z = q[4 * (size_t)i + 3];
    return r;
}

INLINE void qstore(__global real *q, int i, qv r)
{
    q[4 * (size_t)i] = r.w; q[4 * (size_t)i + 1] = r.x;
    q[4 * (size_t)i + 2] = r.y; q[4 * (size_t)i + 3] = r.z;
}

INLINE qv qconj(qv q)
{
    q.x = -q.x; q.y = -q.y; q.z = -q.z;
    return q;
}

INLINE qv qident(void)
{
    qv r;
    r.w = K(1.0); r.x = r.y = r.z = K(0.0);
    return r;
}

/* R(q) v, v in the vector part of `v` */
INLINE qv qrotate(qv q, qv v)
{
    qv r = qmul(qmul(q, v), qconj(q));
    r.w = K(0.0);
    return r;
}

/* ------------------------------------------------------------------ differentiation
 *
 * q: (n, 4) unit quaternions; dt: (n,) steps dt[i] = t[i+1] - t[i]; lo, hi: (n,) window
 * offsets (rotcli.reference.rates.windows; lo == hi: NaN).  order 1: velocity, 2:
 * acceleration; world: rotate the body result by q_i.  out: (n, 3).
 */
__kernel void derive(__global const real *q, __global const real *dt,
                     __global const char *lo, __global const char *hi,
                     __global real *out, const int n, const int order, const int world)
{
    const int i = (int)get_global_id(0);
    if (i >= n) return;
    const int a = lo[i], b = hi[i];
    if (a == b) {
        out[3 * (size_t)i] = out[3 * (size_t)i + 1] = out[3 * (size_t)i + 2] = (real)(NAN);
        return;
    }
    real s[2 * REACH + 1];
    s[REACH] = K(0.0);
    real acc = K(0.0);
    for (int k = 1; k <= b; k++) { acc = acc + dt[i + k - 1]; s[REACH + k] = acc; }
    acc = K(0.0);
    for (int k = 1; k <= -a; k++) { acc = acc + dt[i - k]; s[REACH - k] = -acc; }

    const qv qi = qload(q, i);
    const qv qc = qconj(qi);
    real ox = K(0.0), oy = K(0.0), oz = K(0.0);
    for (int k = a; k <= b; k++) {
        if (k == 0) continue;
        const real sk = s[REACH + k];
        real c0 = K(1.0), c1 = K(0.0), den = sk;
        for (int j = a; j <= b; j++) {
            if (j == 0 || j == k) continue;
            const real sj = s[REACH + j];
            c1 = c0 - sj * c1;
            c0 = -sj * c0;
            den = den * (sk - sj);
        }
        const real wk = (order == 1 ? c0 : K(2.0) * c1) / den;
        qv r = qmul(qc, qload(q, i + k));
        if (r.w < K(0.0)) { r.w = -r.w; r.x = -r.x; r.y = -r.y; r.z = -r.z; }
        const real f = K(2.0) * acos_over_sin(vmin(r.w, K(1.0))) * wk;
        ox += f * r.x; oy += f * r.y; oz += f * r.z;
    }
    if (world) {
        qv v;
        v.w = K(0.0); v.x = ox; v.y = oy; v.z = oz;
        v = qrotate(qi, v);
        ox = v.x; oy = v.y; oz = v.z;
    }
    out[3 * (size_t)i] = ox; out[3 * (size_t)i + 1] = oy; out[3 * (size_t)i + 2] = oz;
}

/* ------------------------------------------------------------------ integration
 *
 * A running product of quaternions is a scan with an associative operator: "a, then b"
 * is a (x) b in the body frame and b (x) a in the world frame.  Work-efficient block
 * scan: each work-item multiplies ITEMS consecutive steps in turn, the work-group scans
 * the items' totals in local memory (Blelloch: up-sweep, down-sweep), and each item
 * puts its exclusive prefix in front of its own products.  One total per block goes to
 * `sums`, which the host scans with the same kernel (recursively) and hands back to
 * `add_prefix`.
 */
#ifndef ITEMS
#define ITEMS 8
#endif

INLINE qv then(qv first, qv second, int world)
{
    return world ? qmul(second, first) : qmul(first, second);
}

INLINE qv lload(__local real *l, int i)
{
    qv r;
    r.w = l[4 * i]; r.x = l[4 * i + 1]; r.y = l[4 * i + 2]; r.z = l[4 * i + 3];
    return r;
}

INLINE void lstore(__local real *l, int i, qv r)
{
    l[4 * i] = r.w; l[4 * i + 1] = r.x; l[4 * i + 2] = r.y; l[4 * i + 3] = r.z;
}

/* in: (m, 3) rotation vectors (rotvecs = 1) or (m, 4) quaternions; out: (m, 4) inclusive
 * products within each block; sums: one block total per work-group.  The local size
 * must be a power of two; loc holds 4 reals per work-item. */
__kernel void scan_block(__global const real *in, const int rotvecs, __global real *out,
                         __global real *sums, __local real *loc, const int m, const int world)
{
    const int lid = (int)get_local_id(0);
    const int ls = (int)get_local_size(0);
    const int base = ((int)get_group_id(0) * ls + lid) * ITEMS;
    qv part[ITEMS];
    qv acc = qident();
    for (int j = 0; j < ITEMS; j++) {
        const int e = base + j;
        qv x = qident();
        if (e < m) {
            if (rotvecs) x = rotvec_quat(in[3 * (size_t)e], in[3 * (size_t)e + 1], in[3 * (size_t)e + 2]);
            else x = qload(in, e);
        }
        acc = j == 0 ? x : then(acc, x, world);
        part[j] = acc;
    }
    lstore(loc, lid, acc);
    /* up-sweep */
    for (int d = 1; d < ls; d <<= 1) {
        barrier(CLK_LOCAL_MEM_FENCE);
        const int idx = (lid + 1) * 2 * d - 1;
        if (idx < ls) lstore(loc, idx, then(lload(loc, idx - d), lload(loc, idx), world));
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    qv total = lload(loc, ls - 1);
    barrier(CLK_LOCAL_MEM_FENCE);
    if (lid == 0) lstore(loc, ls - 1, qident());
    /* down-sweep: a left child gets its parent's prefix, a right child the parent's
     * prefix followed by the left subtree's total */
    for (int d = ls >> 1; d >= 1; d >>= 1) {
        barrier(CLK_LOCAL_MEM_FENCE);
        const int idx = (lid + 1) * 2 * d - 1;
        if (idx < ls) {
            const qv left = lload(loc, idx - d);
            const qv parent = lload(loc, idx);
            lstore(loc, idx - d, parent);
            lstore(loc, idx, then(parent, left, world));
        }
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    const qv pre = lload(loc, lid);
    for (int j = 0; j < ITEMS; j++) {
        const int e = base + j;
        if (e < m) qstore(out, e, lid == 0 ? part[j] : then(pre, part[j], world));
    }
    if (lid == 0) qstore(sums, (int)get_group_id(0), total);
}

/* out[e] := (scanned sums of the blocks before e's) then out[e]; final = 1 also puts the
 * initial rotation q0 first and renormalises. */
__kernel void add_prefix(__global real *out, __global const real *scanned, const int per_block,
                         const int m, const int world, const int final, __global const real *q0)
{
    const int e = (int)get_global_id(0);
    if (e >= m) return;
    const int g = e / per_block;
    qv x = qload(out, e);
    if (g > 0) x = then(qload(scanned, g - 1), x, world);
    if (final) {
        x = then(qload(q0, 0), x, world);
        const real r = K(1.0) / SQRT(x.w * x.w + x.x * x.x + x.y * x.y + x.z * x.z);
        x.w *= r; x.x *= r; x.y *= r; x.z *= r;
    }
    qstore(out, e, x);
}

/* ------------------------------------------------------------------ rates of the curves
 *
 * The analytic angular velocity and acceleration of resample's slerp and squad curves
 * (rotcli/reference/interp_rates.py): squad's S(t) = p exp(g log(p^-1 r)) evaluated on
 * second-order Taylor jets in t.  seg: (n-1, 16) rows [q_k, a_k, L_k, M_k, -, -]; per
 * sample: its segment idx, local time t in [0, 1] and the segment's duration span (the
 * host places them, as resample does, and masks clamped / NaN samples afterwards).
 */
typedef struct { real a0, a1, a2; } sjet;
typedef struct { qv a0, a1, a2; } qjet;

__constant real SN_C[14] = {1.0, -0.16666666666666666, 0.008333333333333333, -0.0001984126984126984,
    2.7557319223985893e-06, -2.505210838544172e-08, 1.6059043836821613e-10, -7.647163731819816e-13,
    2.8114572543455206e-15, -8.22063524662433e-18, 1.9572941063391263e-20, -3.8681701706306835e-23,
    6.446950284384474e-26, -9.183689863795546e-29};
__constant real CS_C[14] = {1.0, -0.5, 0.041666666666666664, -0.001388888888888889, 2.48015873015873e-05,
    -2.755731922398589e-07, 2.08767569878681e-09, -1.1470745597729725e-11, 4.779477332387385e-14,
    -1.5619206968586225e-16, 4.110317623312165e-19, -8.896791392450574e-22, 1.6117375710961184e-24,
    -2.4795962632247972e-27};
__constant real B_C[18] = {1.0, 0.3333333333333333, 0.13333333333333333, 0.05714285714285715,
    0.0253968253968254, 0.011544011544011546, 0.005328005328005329, 0.002486402486402487,
    0.0011700717583070525, 0.0005542445170928144, 0.0002639259605203878, 0.0001262254593793159,
    6.0588220502071636e-05, 2.9172106167664122e-05, 1.4083085736113715e-05, 6.8143963239259915e-06,
    3.303949732812602e-06, 1.604775584508978e-06};

/* sum c[k] x^k and its first two derivatives */
INLINE sjet series(__constant const real *c, int nc, real x)
{
    real p = K(0.0), d1 = K(0.0), d2 = K(0.0);
    for (int k = nc - 1; k >= 0; k--) {
        d2 = d2 * x + K(2.0) * d1;
        d1 = d1 * x + p;
        p = p * x + c[k];
    }
    sjet r = {p, d1, d2};
    return r;
}

/* f(y) from f, f', f'' at y.a0 */
INLINE sjet compose(sjet f, sjet y)
{
    sjet r = {f.a0, f.a1 * y.a1, f.a1 * y.a2 + K(0.5) * f.a2 * y.a1 * y.a1};
    return r;
}

INLINE real dot3(qv a, qv b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

INLINE qv qscale(qv a, real s)
{
    a.w *= s; a.x *= s; a.y *= s; a.z *= s;
    return a;
}

INLINE qv qadd(qv a, qv b)
{
    a.w += b.w; a.x += b.x; a.y += b.y; a.z += b.z;
    return a;
}

INLINE qjet jqmul(qjet a, qjet b)
{
    qjet r;
    r.a0 = qmul(a.a0, b.a0);
    r.a1 = qadd(qmul(a.a0, b.a1), qmul(a.a1, b.a0));
    r.a2 = qadd(qadd(qmul(a.a0, b.a2), qmul(a.a1, b.a1)), qmul(a.a2, b.a0));
    return r;
}

/* scalar jet times a (vector or quaternion) jet */
INLINE qjet jscale(sjet s, qjet v)
{
    qjet r;
    r.a0 = qscale(v.a0, s.a0);
    r.a1 = qadd(qscale(v.a1, s.a0), qscale(v.a0, s.a1));
    r.a2 = qadd(qadd(qscale(v.a2, s.a0), qscale(v.a1, s.a1)), qscale(v.a0, s.a2));
    return r;
}

/* exp of a pure-quaternion jet (w slots ignored) */
INLINE qjet jexp(qjet v)
{
    v.a0.w = v.a1.w = v.a2.w = K(0.0);
    sjet y = {dot3(v.a0, v.a0), K(2.0) * dot3(v.a0, v.a1), K(2.0) * dot3(v.a0, v.a2) + dot3(v.a1, v.a1)};
    sjet sn, cs;
    if (y.a0 < K(1.0)) {
        sn = series(SN_C, 14, y.a0);
        cs = series(CS_C, 14, y.a0);
    } else {
        const real r = SQRT(y.a0);
        real c;
        const real s = SINCOS(r, &c);
        sn.a0 = s / r;
        sn.a1 = (c - sn.a0) / (K(2.0) * y.a0);
        sn.a2 = (K(-0.5) * sn.a0 - K(3.0) * sn.a1) / (K(2.0) * y.a0);
        cs.a0 = c;
        cs.a1 = K(-0.5) * sn.a0;
        cs.a2 = K(-0.5) * sn.a1;
    }
    const sjet cj = compose(cs, y);
    qjet e = jscale(compose(sn, y), v);
    e.a0.w = cj.a0; e.a1.w = cj.a1; e.a2.w = cj.a2;
    return e;
}

/* log of a unit quaternion jet -> half-angle vector jet (w slots 0) */
INLINE qjet jlog(qjet q)
{
    const sjet w = {q.a0.w, q.a1.w, q.a2.w};
    const real x = K(1.0) - w.a0;
    sjet b;
    if (x < K(0.1)) {
        b = series(B_C, 18, x);
        b.a1 = -b.a1;
    } else {
        const real s2 = (K(1.0) - w.a0) * (K(1.0) + w.a0);
        b.a0 = acos(w.a0) / SQRT(s2);
        b.a1 = (w.a0 * b.a0 - K(1.0)) / s2;
        b.a2 = (b.a0 + K(3.0) * w.a0 * b.a1) / s2;
    }
    q.a0.w = q.a1.w = q.a2.w = K(0.0);
    return jscale(compose(b, w), q);
}

INLINE qjet jconst(qv a)
{
    qjet r;
    r.a0 = a;
    r.a1.w = r.a1.x = r.a1.y = r.a1.z = K(0.0);
    r.a2 = r.a1;
    return r;
}

INLINE qjet jconj(qjet a)
{
    a.a0 = qconj(a.a0); a.a1 = qconj(a.a1); a.a2 = qconj(a.a2);
    return a;
}

INLINE qv seg_quat(__global const real *seg, int k, int c)
{
    __global const real *p = seg + 16 * (size_t)k + c;
    qv r;
    r.w = p[0]; r.x = p[1]; r.y = p[2]; r.z = p[3];
    return r;
}

INLINE qv seg_vec(__global const real *seg, int k, int c)
{
    __global const real *p = seg + 16 * (size_t)k + c;
    qv r;
    r.w = K(0.0); r.x = p[0]; r.y = p[1]; r.z = p[2];
    return r;
}

/* t (x) exp(t v) as a jet in t, for a constant v: the jet of t v is (t v, v, 0) */
INLINE qjet jline(qv base, qv v, real t)
{
    qjet tv;
    tv.a0 = qscale(v, t);
    tv.a1 = v;
    tv.a2.w = tv.a2.x = tv.a2.y = tv.a2.z = K(0.0);
    return jqmul(jconst(base), jexp(tv));
}

INLINE void store3(__global real *out, int i, qv v)
{
    out[3 * (size_t)i] = v.x; out[3 * (size_t)i + 1] = v.y; out[3 * (size_t)i + 2] = v.z;
}

__kernel void curve(__global const real *seg, __global const int *idx, __global const real *tt,
                    __global const real *span, __global real *vel, __global real *acc,
                    const int m, const int squad, const int world)
{
    const int i = (int)get_global_id(0);
    if (i >= m) return;
    const int k = idx[i];
    const real t = tt[i], d = span[i];
    qv v, a, s0;
    if (!squad) {
        s0 = seg_quat(seg, k, 0);
        v = qscale(seg_vec(seg, k, 8), K(2.0) / d);
        a.w = a.x = a.y = a.z = K(0.0);
    } else {
        const qjet p = jline(seg_quat(seg, k, 0), seg_vec(seg, k, 8), t);
        const qjet r = jline(seg_quat(seg, k, 4), seg_vec(seg, k, 11), t);
        const sjet g = {K(2.0) * t * (K(1.0) - t), K(2.0) - K(4.0) * t, K(-2.0)};
        const qjet s = jqmul(p, jexp(jscale(g, jlog(jqmul(jconj(p), r)))));
        const real n0 = K(1.0) / SQRT(s.a0.w * s.a0.w + s.a0.x * s.a0.x + s.a0.y * s.a0.y + s.a0.z * s.a0.z);
        s0 = qscale(s.a0, n0);
        const qv sc = qconj(s0);
        v = qscale(qmul(sc, s.a1), K(2.0) / d);
        a = qscale(qmul(sc, s.a2), K(4.0) / (d * d));
        v.w = a.w = K(0.0);
    }
    if (world) {
        v = qrotate(s0, v);
        a = qrotate(s0, a);
    }
    store3(vel, i, v);
    store3(acc, i, a);
}
