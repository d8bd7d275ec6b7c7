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

/* exp(theta / 2): the unit quaternion of a rotation vector (rotcli.reference.rates.increments) */
INLINE qv rotvec_quat(real tx, real ty, real tz)
{
    const real a2 = tx * tx + ty * ty + tz * tz;
    real c, f;
    if (half_angle_series(a2, &c, &f)) { /* |theta| > pi (or NaN) */
        const real a = SQRT(a2);
        const real sn = SINCOS(K(0.5) * a, &c);
        f = sn / a;
    }
    qv r;
    r.w = c; r.x = tx * f; r.y = ty * f; r.z = tz * f;
    return r;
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
