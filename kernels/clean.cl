/* clean.cl - the moving chordal mean (rotcli/clean/means.py).
 *
 * window_sums: one work-item per output row r (row i = rows[r] of the buffer): the 10
 * distinct entries of K = sum_j w_j q_j q_j^T over the window lo[r] <= j < hi[r], rows with
 * ok[j] == 0 left out, w_j = 1 (box) or exp(-(t_j - t_i)^2 / (2 size^2)) (gaussian).  The
 * terms are added in window order and contraction into fma is off, so in double precision
 * the box sums are the NumPy reference's to the bit (each product (q_a w) q_b rounded, then
 * added); the gaussian's weights differ by the device's exp (an ulp or so).
 * Layout of out: per row k00 k01 k02 k03 k11 k12 k13 k22 k23 k33.
 *
 * window_means: the same sums, then the power iteration of rotcli/clean/common.py's
 * _top_eigvec from ref[r] (8 steps, the trace bound), operation for operation as NumPy
 * does it (every product, sum, square root and quotient correctly rounded in the same
 * order: the same bits).  Out per row: the 10 sums, then v0..v3 and done (1.0 where the
 * bound proved convergence; the host solves the other rows with eigh).
 */
#include "rotmath.h"
#pragma OPENCL FP_CONTRACT OFF

__kernel void window_sums(__global const real *q, __global const real *t, __global const int *ok,
                          __global const int *rows, __global const int *lo, __global const int *hi,
                          const int gaussian, const real size, __global real *out, const int m)
{
    const int r = get_global_id(0);
    if (r >= m)
        return;
    const int i = rows[r];
    real k00 = 0, k01 = 0, k02 = 0, k03 = 0, k11 = 0, k12 = 0, k13 = 0, k22 = 0, k23 = 0, k33 = 0;
    for (int j = lo[r]; j < hi[r]; ++j) {
        if (!ok[j])
            continue;
        real w = (real)1;
        if (gaussian) {
            const real d = (t[j] - t[i]) / size;
            w = exp((real)-0.5 * d * d);
        }
        const real b0 = q[4 * j], b1 = q[4 * j + 1], b2 = q[4 * j + 2], b3 = q[4 * j + 3];
        const real a0 = b0 * w, a1 = b1 * w, a2 = b2 * w, a3 = b3 * w;
        k00 += a0 * b0; k01 += a0 * b1; k02 += a0 * b2; k03 += a0 * b3;
        k11 += a1 * b1; k12 += a1 * b2; k13 += a1 * b3;
        k22 += a2 * b2; k23 += a2 * b3;
        k33 += a3 * b3;
    }
    __global real *o = out + 10 * (size_t)r;
    o[0] = k00; o[1] = k01; o[2] = k02; o[3] = k03; o[4] = k11;
    o[5] = k12; o[6] = k13; o[7] = k22; o[8] = k23; o[9] = k33;
}

#if USE_DOUBLE
typedef double4 real4;
#else
typedef float4 real4;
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

__kernel void window_means(__global const real *q, __global const real *t, __global const int *ok,
                           __global const int *rows, __global const int *lo, __global const int *hi,
                           const int gaussian, const real size, __global const real *ref,
                           __global real *out, const int m)
{
    const int r = get_global_id(0);
    if (r >= m)
        return;
    const int i = rows[r];
    real k00 = 0, k01 = 0, k02 = 0, k03 = 0, k11 = 0, k12 = 0, k13 = 0, k22 = 0, k23 = 0, k33 = 0;
    const int h = hi[r] - 1;
    for (int j0 = lo[r]; j0 <= h; j0 += 4) {
        /* the gaussian's weights four at a time: a vector exp is 6x faster than four scalar
           ones in this loop on PoCL (the terms are still added one by one, in window order) */
        real4 w = (real4)(1, 1, 1, 1);
        if (gaussian) {
            const real4 tj = (real4)(t[j0], t[min(j0 + 1, h)], t[min(j0 + 2, h)], t[min(j0 + 3, h)]);
            const real4 d = (tj - t[i]) / size;
            w = exp((real)-0.5 * d * d);
        }
        const real wk[4] = {w.s0, w.s1, w.s2, w.s3};
        for (int k = 0; k < 4 && j0 + k <= h; ++k) {
            const int j = j0 + k;
            if (!ok[j])
                continue;
            const real b0 = q[4 * j], b1 = q[4 * j + 1], b2 = q[4 * j + 2], b3 = q[4 * j + 3];
            const real a0 = b0 * wk[k], a1 = b1 * wk[k], a2 = b2 * wk[k], a3 = b3 * wk[k];
            k00 += a0 * b0; k01 += a0 * b1; k02 += a0 * b2; k03 += a0 * b3;
            k11 += a1 * b1; k12 += a1 * b2; k13 += a1 * b3;
            k22 += a2 * b2; k23 += a2 * b3;
            k33 += a3 * b3;
        }
    }
    __global real *o = out + 15 * (size_t)r;
    o[0] = k00; o[1] = k01; o[2] = k02; o[3] = k03; o[4] = k11;
    o[5] = k12; o[6] = k13; o[7] = k22; o[8] = k23; o[9] = k33;
    if (k00 == 0 && k11 == 0 && k22 == 0 && k33 == 0) {  /* no valid row: the host writes NaN */
        k00 = 1; k11 = 1; k22 = 1; k33 = 1;
    }
    real v0 = ref[4 * r], v1 = ref[4 * r + 1], v2 = ref[4 * r + 2], v3 = ref[4 * r + 3];
    if (SUMSQ(v) == 0) {
        v0 = 1; v1 = 0; v2 = 0; v3 = 0;
    }
    real n = sqrt(SUMSQ(v));
    v0 = v0 / n; v1 = v1 / n; v2 = v2 / n; v3 = v3 / n;
    real u0, u1, u2, u3, step = 0;
    for (int s = 0; s < POWER_STEPS; ++s) {
        MATVEC(u, v)
        n = sqrt(SUMSQ(u));
        u0 = u0 / n; u1 = u1 / n; u2 = u2 / n; u3 = u3 / n;
        if (s == POWER_STEPS - 1) {
            const real d0 = u0 - v0, d1 = u1 - v1, d2 = u2 - v2, d3 = u3 - v3;
            step = sqrt(SUMSQ(d));
        }
        v0 = u0; v1 = u1; v2 = u2; v3 = u3;
    }
    MATVEC(u, v)
    const real rho = v0 * u0 + v1 * u1 + v2 * u2 + v3 * u3;
    const real rr = (k00 + k11 + k22 + k33 - rho) / rho;
    const int fin = isfinite(v0) && isfinite(v1) && isfinite(v2) && isfinite(v3);
    const int done = rho > 0 && rr < (real)0.5 && step * rr / ((real)1 - rr) < (real)POWER_TOL && fin;
    o[10] = v0; o[11] = v1; o[12] = v2; o[13] = v3; o[14] = done ? (real)1 : (real)0;
}
