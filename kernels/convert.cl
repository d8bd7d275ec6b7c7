/* convert.cl - one fused kernel for every ordered pair of representations.
 *
 * Each work-item reads VW rows of the input (row-major, k_in columns), turns them into
 * unit quaternions, and writes them in the output representation: no round trip through
 * host memory.  The representations and Euler axes are kernel arguments (the same for
 * every work-item), so one build per precision serves all ~3,500 spec pairs.
 *
 * Kind codes follow rotcli/specs.py (KIND_CODES).  status[i]: bit 0 = row i is not a
 * rotation (its output is NaN), bit 1 = gimbal lock (third Euler angle set to 0).
 */
#include "rotmath.h"

#define KIND_QUAT 0
#define KIND_MATRIX 1
#define KIND_EULER 2
#define KIND_AXISANGLE 3
#define KIND_ROTVEC 4
#define KIND_MRP 5
#define KIND_GIBBS 6
#define KIND_6D 7

/* columns of each kind (a macro, so it folds to a constant in each kernel) */
#define NCOLS(kind) ((kind) == KIND_MATRIX ? 9 : (kind) == KIND_6D ? 6 : \
                     ((kind) == KIND_QUAT || (kind) == KIND_AXISANGLE) ? 4 : 3)


/* q or -q so that w > 0, or w == 0 and the first non-zero of x, y, z is positive
 * (scipy's canonical form: unique rotvec/mrp/axis-angle at 180 degrees). */
INLINE qv qcanon(qv q)
{
    iv neg = q.w < K(0.0);
    iv w0 = q.w == K(0.0);
    if (ANY(w0)) /* rare: exactly 180 degrees */
        neg = neg || (w0 && (q.x < K(0.0) ||
                             (q.x == K(0.0) && (q.y < K(0.0) || (q.y == K(0.0) && q.z < K(0.0))))));
    return qneg_where(q, neg);
}

/* A power of two that brings a subnormal size (the largest component of a quaternion or
 * axis) up to normal range: 1/big overflows to inf for big below 1/DBL_MAX, and a
 * quaternion of (5e-324, 5e-324, 0, 0) became NaN.  Multiplying by it is exact. */
#if USE_DOUBLE
#define SIZE_TINY K(0x1p-600)
#define SIZE_UP K(0x1p600)
#else
#define SIZE_TINY K(0x1p-100)
#define SIZE_UP K(0x1p100)
#endif
INLINE rv size_up(rv big)
{
    return SEL((rv)(K(1.0)), (rv)(SIZE_UP), big < SIZE_TINY);
}

/* Shepperd's method on an orthonormal matrix (branch on the largest of trace and
 * diagonal), as scipy does; stays exact at and near 180 degrees.  The quaternion is
 * returned unnormalised (its length is 2 to 4): see RAW_IN. */
INLINE qv quat_from_rotmat(const rv m[9])
{
    rv m00 = m[0], m01 = m[1], m02 = m[2];
    rv m10 = m[3], m11 = m[4], m12 = m[5];
    rv m20 = m[6], m21 = m[7], m22 = m[8];
    rv tr = m00 + m11 + m22;
    /* the largest of m00, m11, m22, tr picks the case; each case overrides the ones
     * before it (plain selects, no mask algebra) */
    qv q;
    q.x = K(1.0) - tr + K(2.0) * m00; /* case 0: m00 */
    q.y = m10 + m01;
    q.z = m20 + m02;
    q.w = m21 - m12;
    iv c = m11 > m00;                 /* case 1: m11 */
    q.x = SEL(q.x, m10 + m01, c);
    q.y = SEL(q.y, K(1.0) - tr + K(2.0) * m11, c);
    q.z = SEL(q.z, m21 + m12, c);
    q.w = SEL(q.w, m02 - m20, c);
    rv best = vmax(m00, m11);
    c = m22 > best;                   /* case 2: m22 */
    q.x = SEL(q.x, m20 + m02, c);
    q.y = SEL(q.y, m21 + m12, c);
    q.z = SEL(q.z, K(1.0) - tr + K(2.0) * m22, c);
    q.w = SEL(q.w, m10 - m01, c);
    best = vmax(best, m22);
    c = tr > best;                    /* case 3: the trace */
    q.x = SEL(q.x, m21 - m12, c);
    q.y = SEL(q.y, m02 - m20, c);
    q.z = SEL(q.z, m10 - m01, c);
    q.w = SEL(q.w, K(1.0) + tr, c);
    return q;
}

/* Largest matrix entries the polar iteration takes unscaled (their 4th powers stay in
 * range) */
#if USE_DOUBLE
#define MATRIX_SIZE_LO K(1e-30)
#define MATRIX_SIZE_HI K(1e30)
#else
#define MATRIX_SIZE_LO K(1e-5)
#define MATRIX_SIZE_HI K(1e5)
#endif

INLINE rv det3(const rv m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/* In the lanes of `wide`, a matrix whose largest entry is outside [MATRIX_SIZE_LO,
 * MATRIX_SIZE_HI] divided by it (exactly scaled up first where it is subnormal); returns
 * `bad` with those lanes' det > 0 test redone.  Not inlined: it is rare, and inlined it
 * cost the common path 2-3% (register allocation). */
__attribute__((noinline)) iv unit_size(rv m[9], iv wide, iv bad)
{
    rv mx = K(0.0);
    for (int i = 0; i < 9; i++) mx = vmax(mx, vabs(m[i]));
    iv far = wide && !(mx > MATRIX_SIZE_LO && mx < MATRIX_SIZE_HI);
    if (ANY(far)) {
        rv up = size_up(mx);
        rv sc = K(1.0) / SEL((rv)(K(1.0)), mx * up, far && mx > K(0.0));
        for (int i = 0; i < 9; i++) m[i] = SEL(m[i], (m[i] * up) * sc, far);
        bad = SEL(bad, !(det3(m) > K(0.0)), far); /* wide lanes had finite input */
    }
    return bad;
}

/* Replace, in the lanes of `need`, m by its orthogonal polar factor (the nearest
 * rotation in the Frobenius norm; m must have det > 0).  Newton's iteration
 * X <- (g X + X^-T / g) / 2 with Higham's Frobenius scaling g converges
 * quadratically; it stops once the step is below SQRT(eps) (the error after that step
 * is about eps). */
INLINE void polar_factor(rv m[9], iv need)
{
    const real conv = sqrt(REAL_EPS);
    iv active = need;
    for (int it = 0; it < 60 && ANY(active); it++) {
        rv c[9];
        c[0] = m[4] * m[8] - m[5] * m[7];
        c[1] = m[5] * m[6] - m[3] * m[8];
        c[2] = m[3] * m[7] - m[4] * m[6];
        c[3] = m[2] * m[7] - m[1] * m[8];
        c[4] = m[0] * m[8] - m[2] * m[6];
        c[5] = m[1] * m[6] - m[0] * m[7];
        c[6] = m[1] * m[5] - m[2] * m[4];
        c[7] = m[2] * m[3] - m[0] * m[5];
        c[8] = m[0] * m[4] - m[1] * m[3];
        rv det = m[0] * c[0] + m[1] * c[1] + m[2] * c[2];
        rv nm = K(0.0), nc = K(0.0);
        for (int i = 0; i < 9; i++) { nm += m[i] * m[i]; nc += c[i] * c[i]; }
        /* ||X^-1||_F = ||C||_F / |det| */
        rv g = SQRT(SQRT(nc / nm) / vabs(det));
        rv a = K(0.5) * g, b = K(0.5) / (g * det);
        rv delta = K(0.0);
        for (int i = 0; i < 9; i++) {
            rv x = a * m[i] + b * c[i];
            rv d = x - m[i];
            delta += d * d;
            m[i] = SEL(m[i], x, active);
        }
        active = active && (SQRT(delta) > conv) && !NOTFIN(delta);
    }
}


/* Rows base..base+VW-1 of a row-major (n, k) array, as k column vectors: lane j of
 * column c is element j*k + c of the block of VW*k values that starts at row base.
 * Everything is written with constant indices (no private block array, no vloadN),
 * so it stays in registers: PoCL kept a private block on the stack and called its
 * library for each vloadN/vstoreN.  In the last, partial block missing rows read 0. */
#if VW == 1
#define LANES(s, c, k, f) f((s), (c), 0)
#elif VW == 2
#define LANES(s, c, k, f) (rv)(f((s), (c), 0), f((s), (c) + (k), 1))
#elif VW == 4
#define LANES(s, c, k, f) (rv)(f((s), (c), 0), f((s), (c) + (k), 1), f((s), (c) + 2 * (k), 2), \
                               f((s), (c) + 3 * (k), 3))
#elif VW == 8
#define LANES(s, c, k, f) (rv)(f((s), (c), 0), f((s), (c) + (k), 1), f((s), (c) + 2 * (k), 2), \
                               f((s), (c) + 3 * (k), 3), f((s), (c) + 4 * (k), 4), f((s), (c) + 5 * (k), 5), \
                               f((s), (c) + 6 * (k), 6), f((s), (c) + 7 * (k), 7))
#else
#define LANES(s, c, k, f) (rv)(f((s), (c), 0), f((s), (c) + (k), 1), f((s), (c) + 2 * (k), 2), \
                               f((s), (c) + 3 * (k), 3), f((s), (c) + 4 * (k), 4), f((s), (c) + 5 * (k), 5), \
                               f((s), (c) + 6 * (k), 6), f((s), (c) + 7 * (k), 7), f((s), (c) + 8 * (k), 8), \
                               f((s), (c) + 9 * (k), 9), f((s), (c) + 10 * (k), 10), f((s), (c) + 11 * (k), 11), \
                               f((s), (c) + 12 * (k), 12), f((s), (c) + 13 * (k), 13), f((s), (c) + 14 * (k), 14), \
                               f((s), (c) + 15 * (k), 15))
#endif
/* lane j of a vector, j a constant */
#if VW == 1
#define LANE(v, j) (v)
#else
#define LANE(v, j) ((j) == 0 ? (v).s0 : (j) == 1 ? (v).s1 : LANE_2(v, j))
#if VW == 2
#define LANE_2(v, j) (v).s1
#elif VW == 4
#define LANE_2(v, j) ((j) == 2 ? (v).s2 : (v).s3)
#elif VW == 8
#define LANE_2(v, j) ((j) == 2 ? (v).s2 : (j) == 3 ? (v).s3 : (j) == 4 ? (v).s4 : (j) == 5 ? (v).s5 : \
                      (j) == 6 ? (v).s6 : (v).s7)
#else
#define LANE_2(v, j) ((j) == 2 ? (v).s2 : (j) == 3 ? (v).s3 : (j) == 4 ? (v).s4 : (j) == 5 ? (v).s5 : \
                      (j) == 6 ? (v).s6 : (j) == 7 ? (v).s7 : (j) == 8 ? (v).s8 : (j) == 9 ? (v).s9 : \
                      (j) == 10 ? (v).sa : (j) == 11 ? (v).sb : (j) == 12 ? (v).sc : (j) == 13 ? (v).sd : \
                      (j) == 14 ? (v).se : (v).sf)
#endif
#endif

#define FULL_AT(s, i, j) (s)[i]
#define TAIL_AT(s, i, j) ((j) < rows ? (s)[i] : K(0.0))

/* A full block is read as k vector loads of VW values and transposed in registers
 * (constant-index lane moves: shuffles), and written the same way. */
#define BLK_AT(s, e, j) LANE((s)[(e) / VW], (e) % VW)
#define OUT_AT(s, e, j) LANE((s)[(e) % k], (e) / k)

/* PoCL on a CPU (-DROTCLI_PREFETCH=d): ask for the cache lines of the block d
 * work-items ahead (k, the columns of a row, from the caller's scope), for reading
 * (rw 0) or writing (rw 1).  Measured on a 2-core EPYC
 * (1e6 rows, double): matrix -> quat 7.6 -> 5.8 ms, quat -> matrix 4.2 -> 3.8 ms; the
 * hardware prefetcher alone left the loads of 9-column rows waiting on memory.
 * Reads are non-temporal prefetches (locality 0, prefetchnta): each input line is read
 * once, and kept out of the outer caches it no longer pushes out the data of the host
 * code around the call.  1e6 rows: quat->mrp 1.98 -> 1.75 ms (kernel 1.74 -> 1.61, the
 * rest of the call 0.21 -> 0.14), quat->gibbs 1.97 -> 1.85, matrix->quat 4.92 -> 4.70,
 * 6d->quat 4.62 -> 4.37, quat reorder 1.90 -> 1.80; 1e7 rows within 1% for most, 2-3%
 * slower for quat->rotvec (31.9 -> 32.7) and matrix->euler (110.5 -> 113). */
#define PREFETCH_BLOCKS(p, rw)                                                             \
    _Pragma("unroll") for (int b_ = 0; b_ < VW * k * (int)sizeof(real); b_ += 64)          \
        __builtin_prefetch((__global const char *)(p) + ROTCLI_PREFETCH * VW * k * (int)sizeof(real) + b_, \
                           rw, (rw) ? 3 : 0)

#if USE_DOUBLE && VW >= 4 && defined(ROTCLI_NT)
/* Non-temporal stores (PoCL on a CPU, -DROTCLI_NT; doubles, VW a multiple of 4): they
 * write whole cache lines without first reading them (a copy kernel: 41 -> 63 GB/s).
 * Blocks of 4-column rows (quaternions) are transposed a group of 4 rows at a time in
 * two stages of two-source shuffles (pairs of lanes, then halves) and then stored; the
 * one-step lane picks of the generic path (LANES) did not gain from these stores.
 * Blocks of 9-column rows (matrices) keep the generic transposes.  Measured, 1e7 rows:
 * quat reorder 20.9 -> 17.1 ms, gibbs->quat 17.8 -> 15.5, mrp->quat 17.9 -> 16.9,
 * matrix->quat 50.0 -> 46.5, quat->matrix 33.3 -> 32.2, rotvec->matrix 44.2 -> 39.8;
 * for 3 and 6 columns they did not help (quat->mrp 16.8 -> 17.6, quat->6d 23.3 -> 23.9).
 * The host asks for them (nt) only where the output is 32-byte aligned and, for inputs
 * of the same width, does not trail the input by less than 512 bytes modulo 4096: there
 * the loads ran into the pending stores' addresses (4K aliasing) and the kernel took
 * twice as long. */
typedef double4 d4;
INLINE void tr4(d4 a, d4 b, d4 c, d4 d, d4 o[4])
{
    d4 t0 = (d4)(a.s0, b.s0, a.s2, b.s2), t1 = (d4)(a.s1, b.s1, a.s3, b.s3);
    d4 t2 = (d4)(c.s0, d.s0, c.s2, d.s2), t3 = (d4)(c.s1, d.s1, c.s3, d.s3);
    o[0] = (d4)(t0.lo, t2.lo);
    o[1] = (d4)(t1.lo, t3.lo);
    o[2] = (d4)(t0.hi, t2.hi);
    o[3] = (d4)(t1.hi, t3.hi);
}
/* lanes 4g..4g+3 of v */
#define PART4(v, g) ((d4)(LANE(v, 4 * (g)), LANE(v, 4 * (g) + 1), LANE(v, 4 * (g) + 2), LANE(v, 4 * (g) + 3)))
#define NT_STORES 1
#else
#define NT_STORES 0
#endif

INLINE void load_rows(__global const real *p, int base, int n, const int k, rv v[9])
{
    __global const real *src = p + (size_t)base * k;
#ifdef ROTCLI_PREFETCH
    PREFETCH_BLOCKS(src, 0);
#endif
    if (base + VW <= n) {
        rv blk[9];
        _Pragma("unroll") for (int i = 0; i < 9; i++)
            if (i < k) blk[i] = VLOAD(src + i * VW);
        _Pragma("unroll") for (int c = 0; c < 9; c++)
            if (c < k) v[c] = LANES(blk, c, k, BLK_AT);
    } else {
        const int rows = n - base;
        _Pragma("unroll") for (int c = 0; c < 9; c++)
            if (c < k) v[c] = LANES(src, c, k, TAIL_AT);
    }
}

INLINE void store_rows(__global real *p, int base, int n, const int k, const rv o[9], int nt)
{
    __global real *dst = p + (size_t)base * k;
    nt = nt && ((size_t)p & 31) == 0; /* the host checks this too: never a misaligned store */
#ifdef ROTCLI_PREFETCH
    if (!(NT_STORES && (k == 4 || k == 9) && nt)) /* a line asked for is a line read */
        PREFETCH_BLOCKS(dst, 1);
#endif
    if (base + VW <= n) {
#if NT_STORES
        if (k == 4 && nt) {
            _Pragma("unroll") for (int g = 0; g < VW / 4; g++) {
                d4 r[4];
                tr4(PART4(o[0], g), PART4(o[1], g), PART4(o[2], g), PART4(o[3], g), r);
                _Pragma("unroll") for (int j = 0; j < 4; j++)
                    __builtin_nontemporal_store(r[j], (__global d4 *)(dst + 16 * g + 4 * j));
            }
            return;
        }
        if (k == 9 && nt) {
            _Pragma("unroll") for (int i = 0; i < 9; i++) {
                rv blk = LANES(o, i * VW, 1, OUT_AT);
                _Pragma("unroll") for (int g = 0; g < VW / 4; g++)
                    __builtin_nontemporal_store(PART4(blk, g), (__global d4 *)(dst + i * VW + 4 * g));
            }
            return;
        }
#endif
        _Pragma("unroll") for (int i = 0; i < 9; i++) {
            if (i < k) {
                rv blk = LANES(o, i * VW, 1, OUT_AT);
                VSTORE(blk, dst + i * VW);
            }
        }
    } else {
        const int rows = n - base;
        _Pragma("unroll") for (int j = 0; j < VW; j++) {
            if (j < rows) {
                _Pragma("unroll") for (int c = 0; c < 9; c++)
                    if (c < k) dst[j * k + c] = LANE(o[c], j);
            }
        }
    }
}

/* Input kinds whose quaternion to_quat leaves unnormalised (a positive multiple of the
 * unit one, of length within 1e-15..1e15): each output normalises only as far as it
 * must (Euler angles, axis-angle and Gibbs vectors not at all, matrices with one
 * division and no square root, MRPs with one square root, quaternions and rotation
 * vectors by 1/|q|, a series for nearly unit quaternions), which saves square roots and
 * divisions. */
#define RAW_IN(kind) ((kind) == KIND_QUAT || (kind) == KIND_MATRIX || (kind) == KIND_6D || \
                      (kind) == KIND_MRP || (kind) == KIND_GIBBS)

/* Rows of the input -> quaternions (unit, or unnormalised for RAW_IN kinds); *bad
 * marks rows that are not rotations. */
INLINE qv to_quat(__global const real *in, int base, int n, int kind, int flag,
                  int a0, int a1, int a2, real scale, int sum_test, iv *bad)
{
    const int k = NCOLS(kind);
    rv v[9];
    load_rows(in, base, n, k, v);
    /* x - x is 0 for finite x and NaN otherwise: one test for the whole row */
    rv fin = K(0.0);
    _Pragma("unroll") for (int c = 0; c < 9; c++)
        if (c < k) fin += v[c] - v[c];
    iv nf = !(fin == K(0.0));
    /* rows with a NaN/Inf become zeros before any math: their output is NaN anyway, and
     * a NaN lane can change the other lanes' results of PoCL's vector math functions
     * (seen in float: 1 ulp), so a row's output must not depend on its neighbours */
    if (ANY(nf)) {
        _Pragma("unroll") for (int c = 0; c < 9; c++)
            if (c < k) v[c] = SEL(v[c], (rv)(K(0.0)), nf);
    }
    qv q;
    iv b = nf;
    if (kind == KIND_QUAT) {
        if (flag & 1) { q.x = v[0]; q.y = v[1]; q.z = v[2]; q.w = v[3]; }
        else          { q.w = v[0]; q.x = v[1]; q.y = v[2]; q.z = v[3]; }
        rv n2 = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
        /* huge and tiny quaternions (|q|^2 would overflow or lose digits): scale by the
         * largest component first; rare, so only blocks that hold one pay for it */
        iv odd = !(n2 > K(1e-30) && n2 < K(1e30));
        if (ANY(odd)) {
            rv big = vmax(vmax(vabs(q.w), vabs(q.x)), vmax(vabs(q.y), vabs(q.z)));
            b = b || !(big > K(0.0));
            rv up = size_up(big);
            q.w *= up; q.x *= up; q.y *= up; q.z *= up;
            rv s = SEL((rv)(K(1.0)), K(1.0) / SEL(big * up, (rv)(K(1.0)), b), odd);
            q.w *= s; q.x *= s; q.y *= s; q.z *= s;
        }
    } else if (kind == KIND_MATRIX || kind == KIND_6D) {
        rv m[9];
        if (kind == KIND_MATRIX) {
            if (flag & 1) {
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++) m[3 * i + j] = v[3 * j + i];
            } else {
                for (int i = 0; i < 9; i++) m[i] = v[i];
            }
            rv det = det3(m);
            /* orthonormal already?  max |M^T M - I|.  Entries whose products overflow
             * make it inf or NaN (the diagonal entries come last in the loop, so a NaN
             * from an off-diagonal one is never replaced by a finite value), entries
             * whose products underflow make it about 1: either way not orthonormal. */
            rv err = K(0.0);
            for (int i = 0; i < 3; i++)
                for (int j = i; j < 3; j++) {
                    rv g = m[i] * m[j] + m[3 + i] * m[3 + j] + m[6 + i] * m[6 + j];
                    err = vmax(err, vabs(g - (i == j ? K(1.0) : K(0.0))));
                }
            iv need = !(err <= K(16.0) * REAL_EPS) && !b;
            b = b || !(det > K(0.0));
            if (ANY(need)) {
                /* the nearest rotation (SPEC): of c M for any c > 0 it is that of M, so a
                 * matrix far from unit size is first divided by its largest entry, after
                 * which neither det nor the polar iteration (squares of cofactors: entries
                 * to the 4th power) overflows or underflows (1e100 times a rotation had
                 * been a NaN row, 1e-200 times one invalid).  Column lengths within 30% of
                 * 1 (err < 0.5) rule that out without looking at the entries. */
                iv wide = need && !(err < K(0.5));
                if (ANY(wide))
                    b = unit_size(m, wide, b);
                need = need && !b;
                if (ANY(need)) polar_factor(m, need);
            }
        } else {
            /* 6d: first two columns, Gram-Schmidt as a, c = |a|^2 b - (a.b) a, then
             * both divided by their lengths, 1/|a| = |a| / |a|^2: the square roots and
             * divisions do not wait for each other, where normalising a before c made
             * a chain of them */
            rv ax = v[0], ay = v[1], az = v[2], bx = v[3], by = v[4], bz = v[5];
            rv sa = ax * ax + ay * ay + az * az;
            rv d = ax * bx + ay * by + az * bz;
            rv cx = sa * bx - d * ax, cy = sa * by - d * ay, cz = sa * bz - d * az;
            rv sc = cx * cx + cy * cy + cz * cz;
            rv na = SQRT(sa), nc = SQRT(sc);
            /* where |a|^2 and |c|^2 (~|a|^4 |b|^2) neither overflow nor underflow */
            const real lo = USE_DOUBLE ? K(1e-30) : K(1e-15), hi = USE_DOUBLE ? K(1e30) : K(1e15);
            iv ok = sa > lo && sa < hi && sc > lo && sc < hi;
            rv ia = na * (K(1.0) / sa), ic = nc * (K(1.0) / sc);
            ax *= ia; ay *= ia; az *= ia;
            bx = cx * ic; by = cy * ic; bz = cz * ic;
            if (ANY(!ok)) {
                /* huge, tiny or nearly parallel columns: normalise a first */
                rv ux = v[0], uy = v[1], uz = v[2], wx = v[3], wy = v[4], wz = v[5];
                rv nu = SQRT(ux * ux + uy * uy + uz * uz);
                rv iu = K(1.0) / nu;
                ux *= iu; uy *= iu; uz *= iu;
                rv e = ux * wx + uy * wy + uz * wz;
                wx -= e * ux; wy -= e * uy; wz -= e * uz;
                rv nw = SQRT(wx * wx + wy * wy + wz * wz);
                rv iw = K(1.0) / nw;
                b = b || (!ok && (!(nu > K(0.0)) || !(nw > K(0.0)) || NOTFIN(iw)));
                ax = SEL(ax, ux, !ok); ay = SEL(ay, uy, !ok); az = SEL(az, uz, !ok);
                bx = SEL(bx, wx * iw, !ok); by = SEL(by, wy * iw, !ok); bz = SEL(bz, wz * iw, !ok);
            }
            m[0] = ax; m[3] = ay; m[6] = az;
            m[1] = bx; m[4] = by; m[7] = bz;
            m[2] = ay * bz - az * by;
            m[5] = az * bx - ax * bz;
            m[8] = ax * by - ay * bx;
        }
        q = quat_from_rotmat(m);
    } else if (kind == KIND_EULER) {
        qv q0 = qaxis(a0, v[0] * scale);
        qv q1 = qaxis(a1, v[1] * scale);
        qv q2 = qaxis(a2, v[2] * scale);
        if (flag & 1) q = qmul(q2, qmul(q1, q0)); /* extrinsic: fixed axes */
        else          q = qmul(qmul(q0, q1), q2); /* intrinsic: rotating axes */
    } else if (kind == KIND_AXISANGLE) {
        rv ux = v[0], uy = v[1], uz = v[2];
        rv n2 = ux * ux + uy * uy + uz * uz;
        /* huge or tiny (non-unit) axes: divide by the largest component first so the
         * norm neither overflows nor underflows; rare, so only blocks with one pay */
        iv odd = !(n2 > K(1e-30) && n2 < K(1e30));
        iv zero = (iv)(0);
        if (ANY(odd)) {
            rv big = vmax(vabs(ux), vmax(vabs(uy), vabs(uz)));
            zero = !(big > K(0.0));
            rv up = size_up(big);
            ux *= up; uy *= up; uz *= up;
            rv ib = SEL((rv)(K(1.0)), K(1.0) / SEL(big * up, (rv)(K(1.0)), zero), odd);
            ux *= ib; uy *= ib; uz *= ib;
            n2 = ux * ux + uy * uy + uz * uz;
        }
        rv ang = v[3] * scale;
        /* a zero axis is the identity only when the angle is zero too */
        b = b || (zero && ang != K(0.0));
        /* |angle| <= pi (nearly every row): the series; axes are usually unit */
        rv c, f;
        iv wide = half_angle_series(ang * ang, &c, &f);
        rv s = ang * f;
        if (ANY(wide)) {
            rv cw, sw = SINCOS(ang * K(0.5), &cw);
            c = SEL(c, cw, wide);
            s = SEL(s, sw, wide);
        }
        f = SEL(s * rnorm(n2, 1), (rv)(K(0.0)), zero);
        q.w = c; q.x = ux * f; q.y = uy * f; q.z = uz * f;
    } else if (kind == KIND_ROTVEC) {
        rv x = v[0] * scale, y = v[1] * scale, z = v[2] * scale;
        rv a2 = x * x + y * y + z * z;
        /* angle <= pi (nearly every row): series in angle^2 */
        rv c, f;
        iv wide = half_angle_series(a2, &c, &f);
        if (ANY(wide)) {
            rv ang = SQRT(a2);
            rv cw, sw = SINCOS(ang * K(0.5), &cw);
            c = SEL(c, cw, wide);
            f = SEL(f, sw / SEL(ang, (rv)(K(1.0)), !wide), wide);
        }
        q.w = c; q.x = x * f; q.y = y * f; q.z = z * f;
    } else if (kind == KIND_MRP) {
        /* (1 - s, 2 p), of length 1 + s; divided by 1 + s where that is large */
        rv s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        q.w = K(1.0) - s;
        q.x = K(2.0) * v[0]; q.y = K(2.0) * v[1]; q.z = K(2.0) * v[2];
        iv large = s > K(1e14);
        if (ANY(large)) {
            rv d = SEL((rv)(K(1.0)), K(1.0) / (K(1.0) + s), large);
            q.w *= d; q.x *= d; q.y *= d; q.z *= d;
        }
    } else { /* KIND_GIBBS: (1, g), divided by max |g_i| where that is large (the huge
              * vectors of rotations near 180 degrees would overflow the squares) */
        q.w = (rv)(K(1.0)); q.x = v[0]; q.y = v[1]; q.z = v[2];
        rv big = vmax(vabs(v[0]), vmax(vabs(v[1]), vabs(v[2])));
        iv large = big > K(1e14);
        if (ANY(large)) {
            rv d = SEL((rv)(K(1.0)), K(1.0) / big, large);
            q.w *= d; q.x *= d; q.y *= d; q.z *= d;
        }
    }
    /* the components are below 1e15 in size (RAW_IN) or unit: their sum overflows only
     * where one of them is not finite.  Quaternions read are finite here unless already
     * marked (the input test, then the scaling of huge ones), so they skip the test
     * (1e7 rows: quat->euler 74.8 -> 69.9 ms, quat->rotvec 30.8 -> 29.5, quat->gibbs
     * 16.7 -> 15.5, quat->mrp 16.6 -> 16.2), except where the caller keeps it (sum_test;
     * see convert_rows). */
    if (kind != KIND_QUAT || sum_test)
        b = b || NOTFIN(q.w + q.x + q.y + q.z);
    *bad = b;
    return q;
}

/* Euler angles from a unit quaternion: Bernardes & Viollet (2022), as in scipy, for
 * all 12 sequences.  The gimbal-lock test looks at the distance to the singularity
 * computed directly (not as pi - angle), with a tolerance of a few epsilons of the
 * precision in use, so rows even 1e-9 rad from the singularity keep full accuracy. */
INLINE void quat_to_euler(qv q, int s0, int s1, int s2, int extrinsic, rv ang[3], iv *gimbal)
{
    int i = extrinsic ? s0 : s2;
    int j = s1;
    int k = extrinsic ? s2 : s0;
    int symmetric = i == k;
    if (symmetric) k = 3 - i - j;
    int sgn = (i - j) * (j - k) * (k - i) / 2;
    rv qi = qcomp(q, i), qj = qcomp(q, j), qk = qcomp(q, k) * (real)sgn;
    rv a, b, c, d;
    if (symmetric) { a = q.w; b = qi; c = qj; d = qk; }
    else { a = q.w - qj; b = qi + qk; c = qj + q.w; d = qk - qi; }
    rv hs = ratan2(b, a);
    rv hd = ratan2(d, c);
    /* |q| = 1 bounds a..d by 2, so no overflow; squares that underflow belong to rows
     * within 1e-150 of the singularity, which are gimbal lock either way */
    rv hab = SQRT(a * a + b * b), hcd = SQRT(c * c + d * d);
    rv mid = K(2.0) * ratan2(hcd, hab);
    const real tol = K(10.0) * REAL_EPS;
    iv case1 = mid <= tol;
    /* pi - mid = 2 ratan2(hab, hcd) <= tol, tested without cancellation or an atan2 */
    iv case2 = (K(2.0) * hab <= tol * hcd) && !case1;
    iv case0 = !(case1 || case2);
    rv e[3];
    e[1] = mid;
    rv a0 = SEL(K(2.0) * hd * (extrinsic ? K(-1.0) : K(1.0)), K(2.0) * hs, case1);
    int first = extrinsic ? 0 : 2, third = extrinsic ? 2 : 0;
    e[0] = a0;
    e[2] = (rv)(K(0.0));
    rv ef = SEL(first == 0 ? e[0] : e[2], hs - hd, case0);
    if (first == 0) e[0] = ef; else e[2] = ef;
    rv a3 = SEL(third == 0 ? e[0] : e[2], hs + hd, case0);
    if (!symmetric) {
        a3 = a3 * (real)sgn;
        e[1] = e[1] - PI_R * K(0.5);
    }
    if (third == 0) e[0] = a3; else e[2] = a3;
    for (int t = 0; t < 3; t++) {
        /* wrap to [-pi, pi] like scipy: the raw angles lie in [-2 pi, 2 pi], so add or
         * take one turn where outside (a floor-based wrap would turn a middle angle of
         * pi, in range for proper Euler sequences, into -pi) */
        rv x = e[t];
        x = SEL(x, x + K(2.0) * PI_R, x < -PI_R);
        ang[t] = SEL(x, x - K(2.0) * PI_R, x > PI_R);
    }
    *gimbal = !case0;
}

/* The frame transform (rotcli/frames): a flag, then the 4x4 matrix M row by row. */
#define FRAME_PARAMS const int frame,                                                      \
    const real f00, const real f01, const real f02, const real f03,                        \
    const real f10, const real f11, const real f12, const real f13,                        \
    const real f20, const real f21, const real f22, const real f23,                        \
    const real f30, const real f31, const real f32, const real f33
#define FRAME_ARGS frame, f00, f01, f02, f03, f10, f11, f12, f13, f20, f21, f22, f23, \
    f30, f31, f32, f33

#if VW > 1
typedef CAT(uchar, VW) uchar_vu __attribute__((aligned(1))); /* any address */
#endif

INLINE void convert_rows(__global const real *in, __global const real *ref, const int use_ref,
                         __global real *out, __global uchar *status, const int n,
                         const int in_kind, const int in_flag, const int in_a0, const int in_a1,
                         const int in_a2, const real in_scale,
                         const int out_kind, const int out_flag, const int out_a0, const int out_a1,
                         const int out_a2, const real out_scale, const int nt, FRAME_PARAMS)
{
    const int base = (int)get_global_id(0) * VW;
    if (base >= n) return;
    iv bad;
    /* quat -> 6D keeps the finiteness test of the sum: without it LLVM lowered the
     * column transposes with half again as many shuffles (1e7 rows: 23.5 -> 25.2 ms) */
    qv q = to_quat(in, base, n, in_kind, in_flag, in_a0, in_a1, in_a2, in_scale,
                   out_kind == KIND_6D, &bad);
    if (use_ref) {
        /* --relative-to (rotcli/conversion/relative.py): q -> r^-1 q, r the row's unit
         * quaternion (wxyz) of the reference group from a second input; a row whose
         * reference is not a rotation is not one either.  A compile-time constant: the
         * conversion kernels have no such code. */
        iv bad_r;
        qv r = to_quat(ref, base, n, KIND_QUAT, 0, 0, 0, 0, K(1.0), 1, &bad_r);
        bad = bad || bad_r;
        r.x = -r.x; r.y = -r.y; r.z = -r.z;
        q = qmul(r, q);
    }
    if (frame) {
        /* rotcli/frames: q -> M q, M the 4x4 matrix of q -> L q R (then conjugated for
         * --invert), L and R constant unit quaternions: axes change of basis, --pre,
         * --post and --invert in one product, the same for every work-item (one branch
         * on an argument, no second pass, no new program).  It keeps |q|, so the
         * unnormalised quaternions of RAW_IN kinds stay as they were. */
        qv r;
        r.w = f00 * q.w + f01 * q.x + f02 * q.y + f03 * q.z;
        r.x = f10 * q.w + f11 * q.x + f12 * q.y + f13 * q.z;
        r.y = f20 * q.w + f21 * q.x + f22 * q.y + f23 * q.z;
        r.z = f30 * q.w + f31 * q.x + f32 * q.y + f33 * q.z;
        q = r;
    }
    iv gimbal = (iv)(0);
    const int k = NCOLS(out_kind);
    const int raw = RAW_IN(in_kind);
    rv n2 = raw ? q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z : (rv)(K(1.0));
    rv o[9];
    if (out_kind == KIND_QUAT) {
        if (raw) {
            rv inv = rnorm(n2, in_kind == KIND_QUAT);
            q.w *= inv; q.x *= inv; q.y *= inv; q.z *= inv;
        }
        if (out_flag & 2) q = qcanon(q);
        if (out_flag & 1) { o[0] = q.x; o[1] = q.y; o[2] = q.z; o[3] = q.w; }
        else              { o[0] = q.w; o[1] = q.x; o[2] = q.y; o[3] = q.z; }
    } else if (out_kind == KIND_MATRIX || out_kind == KIND_6D) {
        rv w = q.w, x = q.x, y = q.y, z = q.z;
        rv t = raw ? K(2.0) / n2 : (rv)(K(2.0)); /* 2 / |q|^2 */
        rv r[9];
        r[0] = K(1.0) - t * (y * y + z * z);
        r[1] = t * (x * y - z * w);
        r[2] = t * (x * z + y * w);
        r[3] = t * (x * y + z * w);
        r[4] = K(1.0) - t * (x * x + z * z);
        r[5] = t * (y * z - x * w);
        r[6] = t * (x * z - y * w);
        r[7] = t * (y * z + x * w);
        r[8] = K(1.0) - t * (x * x + y * y);
        if (out_kind == KIND_6D) {
            o[0] = r[0]; o[1] = r[3]; o[2] = r[6]; o[3] = r[1]; o[4] = r[4]; o[5] = r[7];
        } else if (out_flag & 1) {
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) o[3 * j + i] = r[3 * i + j];
        } else {
            for (int i = 0; i < 9; i++) o[i] = r[i];
        }
    } else if (out_kind == KIND_EULER) {
        rv e[3]; /* the angles do not depend on the length of q */
        quat_to_euler(q, out_a0, out_a1, out_a2, out_flag & 1, e, &gimbal);
        o[0] = e[0] * out_scale; o[1] = e[1] * out_scale; o[2] = e[2] * out_scale;
        gimbal = gimbal && !bad;
    } else {
        /* Rotation vectors, axis-angle and MRPs are those of the quaternion with w >= 0
         * (qcanon).  Away from w == 0 that is the sign of w put on a factor of the result
         * instead of on all four components (the same bits: negation is exact); a block
         * holding a row at exactly 180 degrees takes qcanon's tie-break first.  Gibbs
         * vectors v / w do not depend on the sign of q, but for the sign of infinity.
         * 1e7 rows: quat->axisangle 41.0 -> 35.5 ms, quat->rotvec 32.6 -> 30.9,
         * quat->gibbs 17.3 -> 16.8. */
        if (ANY(q.w == K(0.0)))
            q = qcanon(q);
        iv neg = q.w < K(0.0);
        if (out_kind == KIND_ROTVEC) {
            /* angle * v / |v| = 2 acos(w) / sin(angle/2) * v, of the unit quaternion; the
             * sign on v, off the polynomial's path */
            rv inv = raw ? rnorm(n2, in_kind == KIND_QUAT) : (rv)(K(1.0));
            rv f = K(2.0) * acos_over_sin(vabs(q.w) * inv) * inv * out_scale;
            o[0] = SEL(q.x, -q.x, neg) * f;
            o[1] = SEL(q.y, -q.y, neg) * f;
            o[2] = SEL(q.z, -q.z, neg) * f;
        } else if (out_kind == KIND_AXISANGLE) {
            rv s = SQRT(q.x * q.x + q.y * q.y + q.z * q.z);
            rv inv; /* 1/s: one division with the atan2's */
            rv ang = K(2.0) * ratan2_q1(s, vabs(q.w), &inv);
            inv = SEL(inv, -inv, neg);
            iv zero = !(s > K(0.0));
            o[0] = SEL(q.x * inv, (rv)(K(1.0)), zero);
            o[1] = SEL(q.y * inv, (rv)(K(0.0)), zero);
            o[2] = SEL(q.z * inv, (rv)(K(0.0)), zero);
            o[3] = SEL(ang, (rv)(K(0.0)), zero) * out_scale;
        } else if (out_kind == KIND_MRP) {
            /* v / (|q| + w), |q| by a square root: the series of rnorm times n2 lay, with
             * the division after it, on the critical path (1e7 rows: 21.3 -> 16.9 ms); the
             * sign on v, off the division's path (on d it cost 3%) */
            rv d = K(1.0) / ((raw ? SQRT(n2) : (rv)(K(1.0))) + vabs(q.w));
            o[0] = SEL(q.x, -q.x, neg) * d;
            o[1] = SEL(q.y, -q.y, neg) * d;
            o[2] = SEL(q.z, -q.z, neg) * d;
        } else { /* gibbs: infinite at 180 degrees (1/w is inf); 0/0 there is 0 */
            rv iw = K(1.0) / q.w;
            o[0] = SEL(q.x * iw, (rv)(K(0.0)), q.x == K(0.0));
            o[1] = SEL(q.y * iw, (rv)(K(0.0)), q.y == K(0.0));
            o[2] = SEL(q.z * iw, (rv)(K(0.0)), q.z == K(0.0));
        }
    }
    if (ANY(bad)) {
        const rv nan_v = (rv)(NAN);
        _Pragma("unroll") for (int c = 0; c < 9; c++)
            if (c < k) o[c] = SEL(o[c], nan_v, bad);
    }
    store_rows(out, base, n, k, o, nt);
#if VW == 1
    status[base] = (uchar)((bad ? 1 : 0) | (gimbal ? 2 : 0));
#else
    /* true lanes of a mask are -1: bit 0 from bad, bit 1 from gimbal */
    iv st = (bad & (iv)(1)) | (gimbal & (iv)(2));
    if (base + VW <= n) {
        /* one store of VW bytes (the byte-by-byte stores were not merged) */
        *(__global uchar_vu *)(status + base) = CAT(convert_uchar, VW)(st);
    } else {
        const int rows = n - base;
        _Pragma("unroll") for (int j = 0; j < VW; j++)
            if (j < rows) status[base + j] = (uchar)LANE(st, j);
    }
#endif
}

/* One kernel per (input kind, output kind): the kinds are compile-time constants, so
 * after inlining each kernel holds only its own conversion (the runtime-kind version
 * ran 10-20x slower on PoCL: its private arrays and dead branches were not optimised
 * away).  Layouts, Euler axes and units stay kernel arguments. */
#define CONVERT_KERNEL(IN, OUT)                                                           \
    __kernel void convert_##IN##_##OUT(__global const real *in, __global real *out,        \
                                       __global uchar *status, const int n,                \
                                       const int in_flag, const int in_a0, const int in_a1, \
                                       const int in_a2, const real in_scale,               \
                                       const int out_flag, const int out_a0,               \
                                       const int out_a1, const int out_a2,                 \
                                       const real out_scale, const int nt, FRAME_PARAMS)   \
    {                                                                                      \
        convert_rows(in, in, 0, out, status, n, IN, in_flag, in_a0, in_a1, in_a2, in_scale, \
                     OUT, out_flag, out_a0, out_a1, out_a2, out_scale, nt, FRAME_ARGS);    \
    }

/* --relative-to: quaternions (wxyz) of a group and of the reference group in, r^-1 q
 * (then the frame) out in the output kind: the per-row product in the output pass.  Built
 * (-DONLY_REL_OUT) only when --relative-to asks for it. */
#define CONVERT_REL_KERNEL(OUT)                                                           \
    __kernel void convert_rel_##OUT(__global const real *in, __global const real *ref,    \
                                    __global real *out, __global uchar *status,          \
                                    const int n, const int out_flag, const int out_a0,   \
                                    const int out_a1, const int out_a2,                  \
                                    const real out_scale, const int nt, FRAME_PARAMS)    \
    {                                                                                      \
        convert_rows(in, ref, 1, out, status, n, KIND_QUAT, 0, 0, 0, 0, K(1.0), OUT,       \
                     out_flag, out_a0, out_a1, out_a2, out_scale, nt, FRAME_ARGS);         \
    }
#define CONVERT_REL_KERNEL_X(OUT) CONVERT_REL_KERNEL(OUT)

#define CONVERT_FROM(IN) \
    CONVERT_KERNEL(IN, 0) CONVERT_KERNEL(IN, 1) CONVERT_KERNEL(IN, 2) CONVERT_KERNEL(IN, 3) \
    CONVERT_KERNEL(IN, 4) CONVERT_KERNEL(IN, 5) CONVERT_KERNEL(IN, 6) CONVERT_KERNEL(IN, 7)

/* The host builds one program per (input kind, output kind) with -DONLY_IN/-DONLY_OUT:
 * a small program loads from the driver's cache in a few ms, where the program of all 64
 * kernels took ~100 ms (and 3 s to compile cold).  Without them, every kernel is built. */
#define CONVERT_KERNEL_X(IN, OUT) CONVERT_KERNEL(IN, OUT)
#if defined(ONLY_REL_OUT)
CONVERT_REL_KERNEL_X(ONLY_REL_OUT)
#elif defined(ONLY_IN) && defined(ONLY_OUT)
CONVERT_KERNEL_X(ONLY_IN, ONLY_OUT)
#else
CONVERT_FROM(0) CONVERT_FROM(1) CONVERT_FROM(2) CONVERT_FROM(3)
CONVERT_FROM(4) CONVERT_FROM(5) CONVERT_FROM(6) CONVERT_FROM(7)
#endif
