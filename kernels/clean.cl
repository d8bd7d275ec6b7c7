/* clean.cl - the window sums of the moving chordal mean (rotcli/clean/means.py).
 *
 * One work-item per output row r (row i = rows[r] of the buffer): the 10 distinct entries
 * of K = sum_j w_j q_j q_j^T over the window lo[r] <= j < hi[r], rows with ok[j] == 0
 * left out, w_j = 1 (box) or exp(-(t_j - t_i)^2 / (2 size^2)) (gaussian).  The terms are
 * added in window order and contraction into fma is off, so in double precision the box
 * sums are the NumPy reference's to the bit (each product (q_a w) q_b rounded, then
 * added); the gaussian's weights differ by the device's exp (an ulp or so).
 * The host takes each K's top eigenvector (numpy.linalg.eigh), as the reference does.
 * Layout of out: per row k00 k01 k02 k03 k11 k12 k13 k22 k23 k33.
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
