/* guess.cl - rotcli guess: every candidate convention of one family against a gyro, on
 * all rows (rotcli/engine/guess.py; the NumPy reference is rotcli/guessing/gyro.py: rates,
 * track_at and _fit; docs/guess.md).
 *
 * One work-item per ROWS consecutive track rows r0 .. r1-1 and the gyro samples whose track
 * interval k (t_k <= tau_j < t_k+1, tau the gyro's time plus the offset) lies there (the
 * host drops the samples outside the track and gives each item its range, sstart).  Once
 * per item, for all candidates: the rows' rate windows (rotcli.reference.rates.windows:
 * lo/hi from the host, the Lagrange weights of derive in rates.cl) and, for three
 * columns, the half-angle sines and cosines of every value in both units (every Euler
 * sequence shares them: the axis only says which component takes the sine).  Then for
 * each candidate in turn:
 *   1. each row's unit quaternion by the candidate's rule: a 4 x 4 map M of the four
 *      columns (order, --invert, --axes) normalised, or Euler angles / a rotation vector
 *      on three of them followed by M (rotcli.comparison.sync.to_quat, Frame.apply);
 *   2. each row's body rate (derive of rates.cl, each step's log shared by the rows on
 *      either side of it) and world rate R(q) w_b;
 *   3. for each sample, rows k and k+1 interpolated at the fraction h (0 where tau is
 *      t_k exactly, as np.interp), added to the sums (in double where the device has
 *      fp64: ACC_DOUBLE):
 *        0: n, 1-3: sum g, then per frame f (body 0, world 1) at 4 + 13 f:
 *        +0..2 sum w, +3 sum |w|^2, +4 sum g.w, +5..7 sum r, +8 sum |r|^2 (r = g - w,
 *        rad/s), +9..11 sum r, +12 sum |r|^2 (r = g - (180/pi) w, deg/s),
 *      written to partial[item][candidate] for the host to add up and fit
 *      (rotcli/guessing/fused.py).
 */
#include "rotmath.h"

#ifndef ROWS
#define ROWS 128 /* track rows per work-item */
#endif
#define QROWS (ROWS + 5) /* and the two on either side their windows reach, and one more */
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
    int kind, c0, c1, c2, a0, a1, a2, ext, unit, framed;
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


INLINE qv axis_q(int axis, real c, real s)
{
    qv q;
    q.w = c;
    q.x = axis == 0 ? s : K(0.0);
    q.y = axis == 1 ? s : K(0.0);
    q.z = axis == 2 ? s : K(0.0);
    return q;
}

/* vals: (n, k) the family's columns (k = 3 or 4); dt: (n,) steps; lo, hi: (n,) windows;
 * gk, gh, g: the gyro samples inside the track (interval, fraction, (m, 3) values), in
 * time order; sstart: (items + 1,) each item's first sample; ci: (C, 9) kind, columns
 * c0..c2, Euler axes a0..a2, extrinsic, unit; cm: (C, 16) M; sc0, sc1: the two units'
 * angle scales; partial: (items of this launch, C, NSUM).  Items p0 .. p0 + items - 1. */
__kernel void fit_family(__global const real *vals, const int k, __global const real *dt,
                         __global const char *lo, __global const char *hi, const int n,
                         __global const int *gk, __global const real *gh, __global const real *g,
                         __global const int *sstart, const int p0, const int items,
                         __global const int *ci, __global const real *cm, const int ncand,
                         const real sc0, const real sc1, __global acc_t *partial)
{
    const int it = (int)get_global_id(0);
    if (it >= items) return;
    const int p = p0 + it;
    const int r0 = p * ROWS;
    const int r1 = min(r0 + ROWS, n);
    const int re = min(r1, n - 1);          /* rates for rows r0 .. re */
    const int q0 = max(r0 - 2, 0);
    const int q1 = min(re + 2, n - 1);      /* quaternions for rows q0 .. q1 */
    const int j0 = sstart[p], j1 = sstart[p + 1];

    /* the rows' windows: up to two neighbours (offset, weight) each */
    char no[ROWS + 1][2];
    real nw[ROWS + 1][2];
    for (int r = r0; r <= re; r++) {
        const int a = lo[r], b = hi[r], i = r - r0;
        no[i][0] = no[i][1] = 0;
        nw[i][0] = nw[i][1] = K(0.0);
        if (a == b) continue;
        real s[2 * REACH + 1];
        s[REACH] = K(0.0);
        real acc = K(0.0);
        for (int e = 1; e <= b; e++) { acc = acc + dt[r + e - 1]; s[REACH + e] = acc; }
        acc = K(0.0);
        for (int e = 1; e <= -a; e++) { acc = acc + dt[r - e]; s[REACH - e] = -acc; }
        int used = 0;
        for (int e = a; e <= b; e++) {
            if (e == 0) continue;
            const real se = s[REACH + e];
            real c0 = K(1.0), den = se;
            for (int f = a; f <= b; f++) {
                if (f == 0 || f == e) continue;
                const real sf = s[REACH + f];
                c0 = -sf * c0;
                den = den * (se - sf);
            }
            no[i][used] = (char)e;
            nw[i][used] = c0 / den;
            used++;
        }
    }
    /* three columns: the half angles' cosines and sines, both units, every row */
    real hc[QROWS][6], hs[QROWS][6];
    if (k == 3) {
        for (int r = q0; r <= q1; r++) {
            for (int col = 0; col < 3; col++) {
                const real v = vals[(size_t)r * 3 + col];
                real c;
                hs[r - q0][col] = SINCOS(v * sc0 * K(0.5), &c);
                hc[r - q0][col] = c;
                hs[r - q0][3 + col] = SINCOS(v * sc1 * K(0.5), &c);
                hc[r - q0][3 + col] = c;
            }
        }
    }
    for (int cand = 0; cand < ncand; cand++) {
        cand_t c;
        __global const int *pi = ci + 9 * (size_t)cand;
        c.kind = pi[0]; c.c0 = pi[1]; c.c1 = pi[2]; c.c2 = pi[3];
        c.a0 = pi[4]; c.a1 = pi[5]; c.a2 = pi[6]; c.ext = pi[7]; c.unit = pi[8];
        c.framed = 0;
        for (int e = 0; e < 16; e++) {
            c.m[e] = cm[16 * (size_t)cand + e];
            c.framed |= c.m[e] != ((e % 5) == 0 ? K(1.0) : K(0.0)); /* M is not the identity */
        }
        qv q[QROWS];
        for (int r = q0; r <= q1; r++) {
            qv x;
            if (c.kind == KIND_LINEAR) {
                __global const real *pv = vals + (size_t)r * 4;
                x.w = pv[0]; x.x = pv[1]; x.y = pv[2]; x.z = pv[3];
            } else if (c.kind == KIND_EULER) {
                const int u = 3 * c.unit, i = r - q0;
                const qv qa = axis_q(c.a0, hc[i][u + c.c0], hs[i][u + c.c0]);
                const qv qb = axis_q(c.a1, hc[i][u + c.c1], hs[i][u + c.c1]);
                const qv qc = axis_q(c.a2, hc[i][u + c.c2], hs[i][u + c.c2]);
                x = c.ext ? qmul(qc, qmul(qb, qa)) : qmul(qmul(qa, qb), qc);
            } else {
                __global const real *pv = vals + (size_t)r * 3;
                const real sc = c.unit ? sc1 : sc0;
                x = rotvec_quat(pv[c.c0] * sc, pv[c.c1] * sc, pv[c.c2] * sc);
            }
            if (c.framed) x = qmap(&c, x);
            if (c.kind == KIND_LINEAR) { /* products of unit quaternions are unit to rounding */
                const real f = K(1.0) / SQRT(x.w * x.w + x.x * x.x + x.y * x.y + x.z * x.z);
                x.w *= f; x.x *= f; x.y *= f; x.z *= f;
            }
            q[r - q0] = x;
        }
        /* each step's rotation vector 2 log(q_r^-1 q_r+1), the short way: the +1 node of row r
         * and, negated, the -1 node of row r+1 (log of the conjugate) */
        real lf[QROWS][3];
        for (int r = q0; r < q1; r++) {
            qv d = qmul(qconj(q[r - q0]), q[r + 1 - q0]);
            if (d.w < K(0.0)) { d.w = -d.w; d.x = -d.x; d.y = -d.y; d.z = -d.z; }
            const real f = K(2.0) * acos_over_sin(vmin(d.w, K(1.0)));
            lf[r - q0][0] = f * d.x; lf[r - q0][1] = f * d.y; lf[r - q0][2] = f * d.z;
        }
        real wr[ROWS + 1][6];
        for (int r = r0; r <= re; r++) {
            const int i = r - r0;
            const qv qi = q[r - q0], qcj = qconj(qi);
            real ox = K(0.0), oy = K(0.0), oz = K(0.0);
            for (int e = 0; e < 2; e++) {
                const int off = no[i][e];
                if (off == 0) continue;
                real vx, vy, vz;
                if (off == 1 || off == -1) {
                    const int l = off == 1 ? r - q0 : r - 1 - q0;
                    const real sgn = off == 1 ? K(1.0) : K(-1.0);
                    vx = sgn * lf[l][0]; vy = sgn * lf[l][1]; vz = sgn * lf[l][2];
                } else { /* two rows away: a window at the end of a run */
                    qv d = qmul(qcj, q[r + off - q0]);
                    if (d.w < K(0.0)) { d.w = -d.w; d.x = -d.x; d.y = -d.y; d.z = -d.z; }
                    const real f = K(2.0) * acos_over_sin(vmin(d.w, K(1.0)));
                    vx = f * d.x; vy = f * d.y; vz = f * d.z;
                }
                ox += nw[i][e] * vx; oy += nw[i][e] * vy; oz += nw[i][e] * vz;
            }
            /* R(q) w = w + 2 q.w (v x w) + 2 v x (v x w), v the vector part (reference/rates.py rotate) */
            const real tx = K(2.0) * (qi.y * oz - qi.z * oy), ty = K(2.0) * (qi.z * ox - qi.x * oz),
                       tz = K(2.0) * (qi.x * oy - qi.y * ox);
            qv u;
            u.x = ox + qi.w * tx + (qi.y * tz - qi.z * ty);
            u.y = oy + qi.w * ty + (qi.z * tx - qi.x * tz);
            u.z = oz + qi.w * tz + (qi.x * ty - qi.y * tx);
            const real bad = no[i][0] == 0 ? (real)(NAN) : K(0.0); /* no window: no rate */
            wr[i][0] = ox + bad; wr[i][1] = oy + bad; wr[i][2] = oz + bad;
            wr[i][3] = u.x + bad; wr[i][4] = u.y + bad; wr[i][5] = u.z + bad;
        }
        acc_t a[NSUM];
        for (int e = 0; e < NSUM; e++) a[e] = (acc_t)0;
        for (int j = j0; j < j1; j++) {
            const int i = gk[j] - r0;
            const real h = gh[j];
            real w[6];
            for (int e = 0; e < 6; e++) w[e] = wr[i][e];
            if (h != K(0.0))
                for (int e = 0; e < 6; e++) w[e] = w[e] + (wr[i + 1][e] - w[e]) * h;
            if (NOTFIN(w[0] + w[1] + w[2] + w[3] + w[4] + w[5])) continue;
            const real gj[3] = {g[3 * (size_t)j], g[3 * (size_t)j + 1], g[3 * (size_t)j + 2]};
            a[0] += (acc_t)1;
            a[1] += gj[0]; a[2] += gj[1]; a[3] += gj[2];
            add_frame(a + 4, gj, w);
            add_frame(a + 17, gj, w + 3);
        }
        __global acc_t *out = partial + ((size_t)it * ncand + cand) * NSUM;
        for (int e = 0; e < NSUM; e++) out[e] = a[e];
    }
}
