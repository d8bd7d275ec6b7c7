/* clean.cl - the moving chordal mean (rotcli/clean/means.py).
 *
 * window_means: four rows of `rows` per work-item (rows 4g .. 4g+3, one in each lane of a
 * real4, below): for each, the 10 distinct entries of K = sum_j w_j q_j q_j^T over its window
 * (which it finds itself), rows with ok[j] == 0 left out, w_j = 1 (box) or
 * exp(-(t_j - t_i)^2 / (2 size^2)) (gaussian).  The terms are added in window order and
 * contraction into fma is off, so in double precision the box sums are the NumPy
 * reference's to the bit (each product (q_a w) q_b rounded, then added); the gaussian's
 * weights differ by the device's exp (an ulp or so).  Then the power iteration of
 * rotcli/clean/common.py's _top_eigvec from ref[r] (8 steps, the trace bound), operation for
 * operation as NumPy does it (every product, sum, square root and quotient correctly
 * rounded in the same order: the same bits).  Out per row: k00 k01 k02 k03 k11 k12 k13 k22
 * k23 k33, then v0..v3 and done (1.0 where the bound proved convergence; the host solves
 * the other rows with eigh).
 */
#include "rotmath.h"
#pragma OPENCL FP_CONTRACT OFF

#if USE_DOUBLE
typedef double4 real4;
typedef long4 mask4;
#else
typedef float4 real4;
typedef int4 mask4;
#endif
#define POWER_STEPS 8
#define POWER_TOL 1e-15

/* out = C x, C symmetric from the 10 sums (c[a][b] = k_min(a,b),max(a,b)), each row summed
 * left to right as NumPy's c0 * x0 + c1 * x1 + c2 * x2 + c3 * x3 */
#define MATVEC(o, x) \
    o##0 = k00 * x##0 + k01 * x##1 + k02 * x##2 + k03 * x##3; \
    o##1 = k01 * x##0 + k11 * x##1 + k12 * x##2 + k13 * x##3; \
    o##2 = k02 * x##0 + k12 * x##1 + k22 * x##2 + k23 * x##3; \
    o##3 = k03 * x##0 + k13 * x##1 + k23 * x##2 + k33 * x##3;
#define SUMSQ(x) (x##0 * x##0 + x##1 * x##1 + x##2 * x##2 + x##3 * x##3)

/* Four rows per work-item (rows 4g .. 4g+3 of `rows`), one per lane of a real4: each
 * row's window [lo, hi) of the nt rows of the buffer (the box's rows i - before .. i + after,
 * or the rows with |t_j - t_i| <= reach, found from row i outwards, as means.py's _windows
 * finds them with searchsorted: the same rows), the terms of the union of the four windows in window order, each lane's weight 0 outside its
 * own window or on a row that is not ok (an exact +-0 term leaves a sum's bits as they are:
 * a sum that starts at +0 is never -0), and the power iteration lane by lane.  Every lane
 * does the scalar kernel's operations in its order (vector +, *, / and sqrt are correctly
 * rounded as the scalar ones; the gaussian's weights are the vector exp of the same
 * arguments): the same bits, with the terms and the iteration in SIMD (PoCL does not
 * vectorise a loop whose bounds differ between work-items).  The lanes are written out
 * one by one (no private arrays: Oclgrind 21.10's uninitialised-value check crashed on
 * them). */
/* [lo, hi) of row i's window in the nt rows of the buffer (means.py's _windows) */
inline int2 window_of(__global const real *t, const int i, const int nt, const int before, const int after,
                      const int gaussian, const real reach)
{
    int a = max(i - before, 0), b = min(i + after + 1, nt);  /* the box */
    if (gaussian) {  /* searchsorted(t, t_i - reach, left), searchsorted(t, t_i + reach, right) */
        const real tl = t[i] - reach, th = t[i] + reach;
        for (a = i; a > 0 && t[a - 1] >= tl; --a)
            ;
        for (b = i; b < nt && t[b] <= th; ++b)
            ;
    }
    return (int2)(a, b);
}

/* column c of the rows r0 .. r0 + lanes - 1 of out (15 a row), from the lanes of x */
#define STORE(c, x) { const real4 x_ = (x); o[c] = x_.s0; if (lanes > 1) o[15 + c] = x_.s1; \
                      if (lanes > 2) o[30 + c] = x_.s2; if (lanes > 3) o[45 + c] = x_.s3; }

__kernel void window_means(__global const real *q, __global const real *t, __global const int *ok,
                           __global const int *rows, const int nt, const int before, const int after,
                           const int gaussian, const real size, const real reach, __global const real *ref,
                           __global real *out, const int m)
{
    const int r0 = 4 * get_global_id(0);
    if (r0 >= m)
        return;
    const int ra = r0, rb = min(r0 + 1, m - 1), rc = min(r0 + 2, m - 1), rd = min(r0 + 3, m - 1);
    const int ia = rows[ra], ib = rows[rb], ic = rows[rc], id = rows[rd];
    /* a lane past the last row (r0 + l >= m): no terms, nothing written */
    const int2 none2 = (int2)(0, 0);
    const int2 wa = window_of(t, ia, nt, before, after, gaussian, reach);
    const int2 wb = r0 + 1 < m ? window_of(t, ib, nt, before, after, gaussian, reach) : none2;
    const int2 wc = r0 + 2 < m ? window_of(t, ic, nt, before, after, gaussian, reach) : none2;
    const int2 wd = r0 + 3 < m ? window_of(t, id, nt, before, after, gaussian, reach) : none2;
    const int jlo = min(min(wa.x, r0 + 1 < m ? wb.x : nt), min(r0 + 2 < m ? wc.x : nt, r0 + 3 < m ? wd.x : nt));
    const int jhi = max(max(wa.y, wb.y), max(wc.y, wd.y));
    const mask4 wlo = (mask4)(wa.x, wb.x, wc.x, wd.x), whi = (mask4)(wa.y, wb.y, wc.y, wd.y);
    const real4 ti = (real4)(t[ia], t[ib], t[ic], t[id]);
    const real4 zero = (real4)(0, 0, 0, 0), one = (real4)(1, 1, 1, 1);
    real4 k00 = zero, k01 = zero, k02 = zero, k03 = zero, k11 = zero, k12 = zero, k13 = zero, k22 = zero,
          k23 = zero, k33 = zero;
    for (int j = jlo; j < jhi; ++j) {
        const mask4 in = ((mask4)(j) >= wlo) & ((mask4)(j) < whi) & (mask4)(ok[j] ? -1 : 0);
        real4 w;
        if (gaussian) {
            const real4 d = ((real4)(t[j]) - ti) / size;
            w = select(zero, exp((real)-0.5 * d * d), in);
        } else {
            w = select(zero, one, in);
        }
        const real4 b0 = (real4)(q[4 * j]), b1 = (real4)(q[4 * j + 1]), b2 = (real4)(q[4 * j + 2]),
                    b3 = (real4)(q[4 * j + 3]);
        const real4 a0 = b0 * w, a1 = b1 * w, a2 = b2 * w, a3 = b3 * w;
        k00 += a0 * b0; k01 += a0 * b1; k02 += a0 * b2; k03 += a0 * b3;
        k11 += a1 * b1; k12 += a1 * b2; k13 += a1 * b3;
        k22 += a2 * b2; k23 += a2 * b3;
        k33 += a3 * b3;
    }
    __global real *o = out + 15 * (size_t)r0;
    const int lanes = min(m - r0, 4);
    STORE(0, k00) STORE(1, k01) STORE(2, k02) STORE(3, k03) STORE(4, k11)
    STORE(5, k12) STORE(6, k13) STORE(7, k22) STORE(8, k23) STORE(9, k33)
    /* no valid row (the host writes NaN): the identity */
    const mask4 none = (k00 == zero) & (k11 == zero) & (k22 == zero) & (k33 == zero);
    k00 = select(k00, one, none); k11 = select(k11, one, none);
    k22 = select(k22, one, none); k33 = select(k33, one, none);
    real4 v0 = (real4)(ref[4 * ra], ref[4 * rb], ref[4 * rc], ref[4 * rd]),
          v1 = (real4)(ref[4 * ra + 1], ref[4 * rb + 1], ref[4 * rc + 1], ref[4 * rd + 1]),
          v2 = (real4)(ref[4 * ra + 2], ref[4 * rb + 2], ref[4 * rc + 2], ref[4 * rd + 2]),
          v3 = (real4)(ref[4 * ra + 3], ref[4 * rb + 3], ref[4 * rc + 3], ref[4 * rd + 3]);
    const mask4 unset = SUMSQ(v) == zero;
    v0 = select(v0, one, unset); v1 = select(v1, zero, unset);
    v2 = select(v2, zero, unset); v3 = select(v3, zero, unset);
    real4 n = sqrt(SUMSQ(v));
    v0 = v0 / n; v1 = v1 / n; v2 = v2 / n; v3 = v3 / n;
    real4 u0, u1, u2, u3, step = zero;
    for (int s = 0; s < POWER_STEPS; ++s) {
        MATVEC(u, v)
        n = sqrt(SUMSQ(u));
        u0 = u0 / n; u1 = u1 / n; u2 = u2 / n; u3 = u3 / n;
        if (s == POWER_STEPS - 1) {
            const real4 d0 = u0 - v0, d1 = u1 - v1, d2 = u2 - v2, d3 = u3 - v3;
            step = sqrt(SUMSQ(d));
        }
        v0 = u0; v1 = u1; v2 = u2; v3 = u3;
    }
    MATVEC(u, v)
    const real4 rho = v0 * u0 + v1 * u1 + v2 * u2 + v3 * u3;
    const real4 rr = (k00 + k11 + k22 + k33 - rho) / rho;
    const mask4 fin = isfinite(v0) & isfinite(v1) & isfinite(v2) & isfinite(v3);
    const mask4 done = (rho > zero) & (rr < (real4)(0.5)) & (step * rr / (one - rr) < (real4)(POWER_TOL)) & fin;
    STORE(10, v0) STORE(11, v1) STORE(12, v2) STORE(13, v3) STORE(14, select(zero, one, done))
}
