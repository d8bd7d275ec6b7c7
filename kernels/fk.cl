/* fk.cl - forward kinematics of a BVH skeleton (rotcli/engine/fk.py, docs/skeleton.md).
 *
 * One work-item per frame, a fused traversal of the nodes in file order (parents first):
 *   L_i = q(axis_1, a_1) q(axis_2, a_2) q(axis_3, a_3)   (the node's rotation channels, degrees)
 *   t_i = its position channels per axis, else its OFFSET
 *   W_i = W_parent L_i,  p_i = p_parent + W_parent t_i   (the root: W = L, p = t)
 * The joint table is in global memory: per node 10 ints (parent, three rotation channel
 * columns or -1, their axes 0..2, the X/Y/Z position channel columns or -1) and 3 reals
 * (OFFSET).  The world rotations of a frame's parents are read back from the output rows
 * this work-item has written.  Built with VW=1: plain arithmetic, PoCL vectorises across
 * work-items.  Quaternions wxyz.
 */
#include "rotmath.h"

__kernel void fk(__global const real *vals, const int nch, __global const int *tab,
                 __global const real *offs, const int nodes, __global real *wq,
                 __global real *wp, const int n)
{
    const int f = (int)get_global_id(0);
    if (f >= n) return;
    __global const real *v = vals + (size_t)f * (size_t)nch;
    __global real *q = wq + (size_t)f * (size_t)nodes * 4;
    __global real *p = wp + (size_t)f * (size_t)nodes * 3;
    for (int i = 0; i < nodes; ++i) {
        __global const int *t = tab + 10 * i;
        real lw = K(1.0), lx = K(0.0), ly = K(0.0), lz = K(0.0);
        for (int k = 0; k < 3; ++k) {
            const int c = t[1 + k];
            if (c < 0) break;
            real co;
            const real s = SINCOS(v[c] * K(0.017453292519943295) * K(0.5), &co);
            const int ax = t[4 + k];
            const real bx = ax == 0 ? s : K(0.0), by = ax == 1 ? s : K(0.0), bz = ax == 2 ? s : K(0.0);
            const real nw = lw * co - lx * bx - ly * by - lz * bz;
            const real nx = lw * bx + lx * co + ly * bz - lz * by;
            const real ny = lw * by - lx * bz + ly * co + lz * bx;
            const real nz = lw * bz + lx * by - ly * bx + lz * co;
            lw = nw; lx = nx; ly = ny; lz = nz;
        }
        const real tx = t[7] >= 0 ? v[t[7]] : offs[3 * i];
        const real ty = t[8] >= 0 ? v[t[8]] : offs[3 * i + 1];
        const real tz = t[9] >= 0 ? v[t[9]] : offs[3 * i + 2];
        const int par = t[0];
        __global real *qi = q + 4 * i;
        __global real *pi_ = p + 3 * i;
        if (par < 0) {
            qi[0] = lw; qi[1] = lx; qi[2] = ly; qi[3] = lz;
            pi_[0] = tx; pi_[1] = ty; pi_[2] = tz;
            continue;
        }
        __global const real *qp = q + 4 * par;
        __global const real *pp = p + 3 * par;
        const real aw = qp[0], ax_ = qp[1], ay = qp[2], az = qp[3];
        qi[0] = aw * lw - ax_ * lx - ay * ly - az * lz;
        qi[1] = aw * lx + ax_ * lw + ay * lz - az * ly;
        qi[2] = aw * ly - ax_ * lz + ay * lw + az * lx;
        qi[3] = aw * lz + ax_ * ly - ay * lx + az * lw;
        /* v + 2 (w (u x v) + u x (u x v)), u = (ax_, ay, az) */
        const real cx = ay * tz - az * ty, cy = az * tx - ax_ * tz, cz = ax_ * ty - ay * tx;
        const real dx = ay * cz - az * cy, dy = az * cx - ax_ * cz, dz = ax_ * cy - ay * cx;
        pi_[0] = pp[0] + (tx + K(2.0) * (aw * cx + dx));
        pi_[1] = pp[1] + (ty + K(2.0) * (aw * cy + dy));
        pi_[2] = pp[2] + (tz + K(2.0) * (aw * cz + dz));
    }
}
