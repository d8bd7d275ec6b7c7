/* guess.cl - rotcli guess: every candidate convention of one family against a gyro, on
 * all rows, in one launch (rotcli/engine/guess.py; the NumPy reference is
 * rotcli/guessing/gyro.py: rates, track_at and _fit; docs/guess.md).
 *
 * NDRange (groups * ls, C): dimension 1 is the candidate (uniform in a work-group), and
 * each work-item takes SPAN gyro samples j = group * ls * SPAN + s * ls + lid.  For a
 * sample, the host gives the track interval k (t_k <= tau_j < t_k+1, tau_j the gyro's
 * time plus the offset; -1: outside the track) and the fraction h (0 where tau_j is t_k
 * exactly, as np.interp).  The work-item:
 *   1. converts the rows of k's (and k+1's) window from the file's values to a unit
 *      quaternion by the candidate's rule (cand_quat: a 4 x 4 map of the four columns,
 *      or Euler angles / a rotation vector on three of them, then the --axes/--invert
 *      map M, normalised), as rotcli.comparison.sync.to_quat and Frame.apply;
 *   2. differentiates as rates.cl's derive (the windows lo/hi of
 *      rotcli.reference.rates.windows, from the host): the body rate, and the world rate
 *      R(q_k) w_b;
 *   3. interpolates rows k and k+1 linearly at h, and adds the sample to its sums
 *      (in double where the device has fp64: ACC_DOUBLE):
 *        0: n, 1-3: sum g, then per frame f (body 0, world 1) at 4 + 13 f:
 *        +0..2 sum w, +3 sum |w|^2, +4 sum g.w, +5..7 sum r, +8 sum |r|^2 (r = g - w,
 *        rad/s), +9..11 sum r, +12 sum |r|^2 (r = g - (180/pi) w, deg/s).
 * The work-group adds its work-items' sums in local memory; the host adds the groups'
 * and fits bias, residual and scale (rotcli/guessing/fused.py).
 */
#include "rotmath.h"

#ifndef SPAN
#define SPAN 16
#endif
#define NSUM 30
#define REACH 3
#define KIND_LINEAR 0 /* four columns: q = M v */
#define KIND_EULER 1
#define KIND_ROTVEC 2

#if ACC_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double acc_t;
#define DEG_PER_RAD 57.29577951308232
#else
typedef float acc_t;
#define DEG_PER_RAD 57.29577951308232f
#endif

typedef struct {
    int kind, k, c0, c1, c2, a0, a1, a2, ext;
    real sc;
    real m[16];
} cand_t;

INLINE qv qconj(qv q)
{
    q.x = -q.x; q.y = -q.y; q.z = -q.z;
    return q;
}

INLINE qv qmap(const cand_t *c, qv q)
{
    qv r;
    r.w = c->m[0] * q.w + c->m[1] * q.x + c->m[2] * q.y + c->m[3] * q.z;
    r.x = c->m[4] * q.w + c->m[5] * q.x + c->m[6] * q.y + c->m[7] * q.z;
    r.y = c->m[8] * q.w + c->m[9] * q.x + c->m[10] * q.y + c->m[11] * q.z;
    r.z = c->m[12] * q.w + c->m[13] * q.x + c->m[14] * q.y + c->m[15] * q.z;
    return r;
}

/* exp(v / 2), v a rotation vector (rates.cl's rotvec_quat) */
INLINE qv rotvec_to_quat(real tx, real ty, real tz)
{
    const real a2 = tx * tx + ty * ty + tz * tz;
    real c, f;
    if (half_angle_series(a2, &c, &f)) { /* |v| > pi */
        const real a = SQRT(a2);
        const real sn = SINCOS(K(0.5) * a, &c);
        f = sn / a;
    }
    qv r;
    r.w = c; r.x = tx * f; r.y = ty * f; r.z = tz * f;
    return r;
}

/* Row i's unit quaternion under candidate c. */
INLINE qv cand_quat(__global const real *v, int i, const cand_t *c)
{
    __global const real *p = v + (size_t)i * c->k;
    qv q;
    if (c->kind == KIND_LINEAR) {
        q.w = p[0]; q.x = p[1]; q.y = p[2]; q.z = p[3];
    } else if (c->kind == KIND_EULER) {
        const qv qa = qaxis(c->a0, p[c->c0] * c->sc);
        const qv qb = qaxis(c->a1, p[c->c1] * c->sc);
        const qv qc = qaxis(c->a2, p[c->c2] * c->sc);
        q = c->ext ? qmul(qc, qmul(qb, qa)) : qmul(qmul(qa, qb), qc);
    } else {
        q = rotvec_to_quat(p[c->c0] * c->sc, p[c->c1] * c->sc, p[c->c2] * c->sc);
    }
    q = qmap(c, q);
    const real s = K(1.0) / SQRT(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    q.w *= s; q.x *= s; q.y *= s; q.z *= s;
    return q;
}

/* Body and world rate of row i (derive of rates.cl, order 1); 0 where i has no window. */
INLINE int rate_at(__global const real *v, __global const real *dt, __global const char *lo,
                   __global const char *hi, int i, const cand_t *c, real wb[3], real ww[3])
{
    const int a = lo[i], b = hi[i];
    if (a == b) return 0;
    real s[2 * REACH + 1];
    s[REACH] = K(0.0);
    real acc = K(0.0);
    for (int k = 1; k <= b; k++) { acc = acc + dt[i + k - 1]; s[REACH + k] = acc; }
    acc = K(0.0);
    for (int k = 1; k <= -a; k++) { acc = acc + dt[i - k]; s[REACH - k] = -acc; }
    const qv qi = cand_quat(v, i, c);
    const qv qc = qconj(qi);
    real ox = K(0.0), oy = K(0.0), oz = K(0.0);
    for (int k = a; k <= b; k++) {
        if (k == 0) continue;
        const real sk = s[REACH + k];
        real c0 = K(1.0), den = sk;
        for (int j = a; j <= b; j++) {
            if (j == 0 || j == k) continue;
            const real sj = s[REACH + j];
            c0 = -sj * c0;
            den = den * (sk - sj);
        }
        const real wk = c0 / den;
        qv r = qmul(qc, cand_quat(v, i + k, c));
        if (r.w < K(0.0)) { r.w = -r.w; r.x = -r.x; r.y = -r.y; r.z = -r.z; }
        const real f = K(2.0) * acos_over_sin(vmin(r.w, K(1.0))) * wk;
        ox += f * r.x; oy += f * r.y; oz += f * r.z;
    }
    wb[0] = ox; wb[1] = oy; wb[2] = oz;
    qv u;
    u.w = K(0.0); u.x = ox; u.y = oy; u.z = oz;
    u = qmul(qmul(qi, u), qc);
    ww[0] = u.x; ww[1] = u.y; ww[2] = u.z;
    return 1;
}

INLINE void add_frame(acc_t *a, const real *g, const real *w)
{
    const acc_t g0 = g[0], g1 = g[1], g2 = g[2];
    const acc_t w0 = w[0], w1 = w[1], w2 = w[2];
    a[0] += w0; a[1] += w1; a[2] += w2;
    a[3] += w0 * w0 + w1 * w1 + w2 * w2;
    a[4] += g0 * w0 + g1 * w1 + g2 * w2;
    acc_t r0 = g0 - w0, r1 = g1 - w1, r2 = g2 - w2;
    a[5] += r0; a[6] += r1; a[7] += r2;
    a[8] += r0 * r0 + r1 * r1 + r2 * r2;
    r0 = g0 - DEG_PER_RAD * w0; r1 = g1 - DEG_PER_RAD * w1; r2 = g2 - DEG_PER_RAD * w2;
    a[9] += r0; a[10] += r1; a[11] += r2;
    a[12] += r0 * r0 + r1 * r1 + r2 * r2;
}

/* The sample's track rates (body wb, world ww) at k + h; 0 where there are none. */
INLINE int rates_at(__global const real *v, __global const real *dt, __global const char *lo,
                    __global const char *hi, int k, real h, const cand_t *c, real wb[3], real ww[3])
{
    if (!rate_at(v, dt, lo, hi, k, c, wb, ww)) return 0;
    if (h != K(0.0)) {
        real b1[3], w1[3];
        if (!rate_at(v, dt, lo, hi, k + 1, c, b1, w1)) return 0;
        for (int q = 0; q < 3; q++) {
            wb[q] = wb[q] + (b1[q] - wb[q]) * h;
            ww[q] = ww[q] + (w1[q] - ww[q]) * h;
        }
    }
    const real t = wb[0] + wb[1] + wb[2] + ww[0] + ww[1] + ww[2];
    return !NOTFIN(t);
}

/* vals: (n, k) the family's columns; dt: (n,) steps; lo, hi: (n,) windows; gk, gh: (m,)
 * interval and fraction of each gyro sample; g: (m, 3) gyro; ci: (C, 9) kind, k, columns
 * c0..c2, Euler axes a0..a2, extrinsic; cr: (C, 17) scale, M; partial: (C, groups, NSUM). */
__kernel void fit_family(__global const real *vals, __global const real *dt, __global const char *lo,
                         __global const char *hi, __global const int *gk, __global const real *gh,
                         __global const real *g, const int m, __global const int *ci,
                         __global const real *cr, __global acc_t *partial, __local acc_t *loc)
{
    const int lid = (int)get_local_id(0);
    const int ls = (int)get_local_size(0);
    const int grp = (int)get_group_id(0);
    const int ngroups = (int)get_num_groups(0);
    const int cidx = (int)get_global_id(1);
    cand_t c;
    __global const int *pi = ci + 9 * (size_t)cidx;
    c.kind = pi[0]; c.k = pi[1]; c.c0 = pi[2]; c.c1 = pi[3]; c.c2 = pi[4];
    c.a0 = pi[5]; c.a1 = pi[6]; c.a2 = pi[7]; c.ext = pi[8];
    __global const real *pr = cr + 17 * (size_t)cidx;
    c.sc = pr[0];
    for (int q = 0; q < 16; q++) c.m[q] = pr[1 + q];

    acc_t a[NSUM];
    for (int q = 0; q < NSUM; q++) a[q] = (acc_t)0;
    const int base = grp * ls * SPAN + lid;
    for (int s = 0; s < SPAN; s++) {
        const int j = base + s * ls;
        if (j >= m) break;
        const int k = gk[j];
        if (k < 0) continue;
        real wb[3], ww[3];
        if (!rates_at(vals, dt, lo, hi, k, gh[j], &c, wb, ww)) continue;
        const real gj[3] = {g[3 * (size_t)j], g[3 * (size_t)j + 1], g[3 * (size_t)j + 2]};
        a[0] += (acc_t)1;
        a[1] += gj[0]; a[2] += gj[1]; a[3] += gj[2];
        add_frame(a + 4, gj, wb);
        add_frame(a + 17, gj, ww);
    }
    for (int q = 0; q < NSUM; q++) loc[lid * NSUM + q] = a[q];
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int q = lid; q < NSUM; q += ls) {
        acc_t t = (acc_t)0;
        for (int i = 0; i < ls; i++) t += loc[i * NSUM + q];
        partial[((size_t)cidx * ngroups + grp) * NSUM + q] = t;
    }
}
