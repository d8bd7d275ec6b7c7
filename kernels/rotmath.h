/* rotmath.h - shared definitions for rotcli's kernels.
 *
 * Build options:  -DUSE_DOUBLE=0|1   precision of `real`
 *                 -DVW=1|2|4|8|16    rows per work-item (lanes of the vector type `rv`)
 *
 * Every function works on `rv` (VW rotations at once) so that PoCL, which does not
 * vectorise atan2/sin/... across work-items, uses its vector math library.  Masks are
 * `iv`; they are combined with the logical operators (&&, ||, !), which are element-wise
 * for vectors, so the same code is right for VW == 1 (scalars) too.
 */
#ifndef ROTMATH_H
#define ROTMATH_H

#if USE_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
typedef long ireal;
#define IREAL_NAME long
#define REAL_EPS DBL_EPSILON
#define VT(n) double##n
#define IT(n) long##n
#else
typedef float real;
typedef int ireal;
#define IREAL_NAME int
#define REAL_EPS FLT_EPSILON
#define VT(n) float##n
#define IT(n) int##n
#endif

/* Force inlining: the kernels are specialised by constant arguments (kinds), which
 * only folds away when the shared functions are inlined into each kernel. */
#define INLINE inline __attribute__((always_inline))

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)

#if VW == 1
typedef real rv;
typedef ireal iv;
#define ANY(m) ((m) != 0)
#define VLOAD(p) (*(p))
#define VSTORE(v, p) (*(p) = (v))
#else
#if USE_DOUBLE
typedef CAT(double, VW) rv;
typedef CAT(long, VW) iv;
#else
typedef CAT(float, VW) rv;
typedef CAT(int, VW) iv;
#endif
/* any(m) was a call into PoCL's kernel library (a quarter of the time of the plain
 * arithmetic kernels, by perf): OR the halves together instead.  True lanes are -1. */
INLINE int vany(iv m)
{
#if VW == 2
    ireal r = m.s0 | m.s1;
#elif VW == 4
    CAT(IREAL_NAME, 2) h = m.lo | m.hi;
    ireal r = h.s0 | h.s1;
#elif VW == 8
    CAT(IREAL_NAME, 4) q = m.lo | m.hi;
    CAT(IREAL_NAME, 2) h = q.lo | q.hi;
    ireal r = h.s0 | h.s1;
#else
    CAT(IREAL_NAME, 8) o = m.lo | m.hi;
    CAT(IREAL_NAME, 4) q = o.lo | o.hi;
    CAT(IREAL_NAME, 2) h = q.lo | q.hi;
    ireal r = h.s0 | h.s1;
#endif
    return r < 0;
}
#define ANY(m) vany(m)
/* Element-wise vector loads/stores: PoCL does not inline vloadN/vstoreN (each became a
 * call into its kernel library, and the data went through the stack); these compile to
 * plain (unaligned) vector moves.  `p` may point to any address space. */
#if VW == 2
#define VLOAD(p) ((rv)((p)[0], (p)[1]))
#define VSTORE(v, p) do { rv v_ = (v); (p)[0] = v_.s0; (p)[1] = v_.s1; } while (0)
#elif VW == 4
#define VLOAD(p) ((rv)((p)[0], (p)[1], (p)[2], (p)[3]))
#define VSTORE(v, p) do { rv v_ = (v); (p)[0] = v_.s0; (p)[1] = v_.s1; (p)[2] = v_.s2; (p)[3] = v_.s3; } while (0)
#elif VW == 8
#define VLOAD(p) ((rv)((p)[0], (p)[1], (p)[2], (p)[3], (p)[4], (p)[5], (p)[6], (p)[7]))
#define VSTORE(v, p) do { rv v_ = (v); (p)[0] = v_.s0; (p)[1] = v_.s1; (p)[2] = v_.s2; (p)[3] = v_.s3; \
                          (p)[4] = v_.s4; (p)[5] = v_.s5; (p)[6] = v_.s6; (p)[7] = v_.s7; } while (0)
#else
#define VLOAD(p) ((rv)((p)[0], (p)[1], (p)[2], (p)[3], (p)[4], (p)[5], (p)[6], (p)[7], \
                       (p)[8], (p)[9], (p)[10], (p)[11], (p)[12], (p)[13], (p)[14], (p)[15]))
#define VSTORE(v, p) do { rv v_ = (v); (p)[0] = v_.s0; (p)[1] = v_.s1; (p)[2] = v_.s2; (p)[3] = v_.s3; \
                          (p)[4] = v_.s4; (p)[5] = v_.s5; (p)[6] = v_.s6; (p)[7] = v_.s7; \
                          (p)[8] = v_.s8; (p)[9] = v_.s9; (p)[10] = v_.sa; (p)[11] = v_.sb; \
                          (p)[12] = v_.sc; (p)[13] = v_.sd; (p)[14] = v_.se; (p)[15] = v_.sf; } while (0)
#endif
#endif

#define K(x) ((real)(x))
#define PI_R K(3.14159265358979323846)

/* Per-lane helpers in plain operators.  PoCL does not inline its built-in functions:
 * sqrt, fabs, fmax and select each became a call (with vector arguments passed through
 * memory), which cost more than the arithmetic, and with one row per work-item a call
 * also stops PoCL vectorising across work-items.  Where the host says the compiler is
 * PoCL's clang (-DROTCLI_CLANG_SQRT), the square root is LLVM's (IEEE correctly
 * rounded, like sqrt), which compiles to the sqrt instruction. */
#if defined(ROTCLI_CLANG_SQRT) && USE_DOUBLE
#define SQRT1(x) __builtin_sqrt(x)
#elif defined(ROTCLI_CLANG_SQRT)
#define SQRT1(x) __builtin_sqrtf(x)
#else
#define SQRT1(x) sqrt(x)
#endif
#if VW == 1
#define SEL(a, b, m) ((m) ? (b) : (a)) /* m ? b : a, per lane */
#define SQRT(x) SQRT1(x)
#else
#define SEL(a, b, m) ((iv)(m) ? (b) : (a)) /* m ? b : a, per lane (a vector select) */
#if defined(ROTCLI_CLANG_SQRT)
INLINE rv vsqrt(rv x)
{
#if VW == 2
    return (rv)(SQRT1(x.s0), SQRT1(x.s1));
#elif VW == 4
    return (rv)(SQRT1(x.s0), SQRT1(x.s1), SQRT1(x.s2), SQRT1(x.s3));
#elif VW == 8
    return (rv)(SQRT1(x.s0), SQRT1(x.s1), SQRT1(x.s2), SQRT1(x.s3),
                SQRT1(x.s4), SQRT1(x.s5), SQRT1(x.s6), SQRT1(x.s7));
#else
    return (rv)(SQRT1(x.s0), SQRT1(x.s1), SQRT1(x.s2), SQRT1(x.s3),
                SQRT1(x.s4), SQRT1(x.s5), SQRT1(x.s6), SQRT1(x.s7),
                SQRT1(x.s8), SQRT1(x.s9), SQRT1(x.sa), SQRT1(x.sb),
                SQRT1(x.sc), SQRT1(x.sd), SQRT1(x.se), SQRT1(x.sf));
#endif
}
#define SQRT(x) vsqrt(x)
#else
#define SQRT(x) sqrt(x)
#endif
#endif
INLINE rv vabs(rv x) { return x < K(0.0) ? -x : x; }
INLINE rv vmax(rv a, rv b) { return a > b ? a : b; }
INLINE rv vmin(rv a, rv b) { return a < b ? a : b; }
/* not finite (NaN or +-inf): x - x is NaN exactly then */
#define NOTFIN(v) (!((v) - (v) == K(0.0)))

/* Lanes of column `c` of rows base..base+VW-1 of a row-major (n, k) array. */
#if VW == 1
INLINE rv gather(__global const real *p, int base, int c, int k, int n)
{
    return p[(size_t)base * k + c];
}

INLINE void scatter(__global real *p, rv v, int base, int c, int k, int n)
{
    p[(size_t)base * k + c] = v;
}
#else
INLINE rv gather(__global const real *p, int base, int c, int k, int n)
{
    real t[VW];
    if (base + VW <= n) {
        for (int j = 0; j < VW; j++) t[j] = p[(size_t)(base + j) * k + c];
    } else {
        for (int j = 0; j < VW; j++) t[j] = (base + j < n) ? p[(size_t)(base + j) * k + c] : K(0.0);
    }
    return VLOAD(t);
}

INLINE void scatter(__global real *p, rv v, int base, int c, int k, int n)
{
    real t[VW];
    VSTORE(v, t);
    if (base + VW <= n) {
        for (int j = 0; j < VW; j++) p[(size_t)(base + j) * k + c] = t[j];
    } else {
        for (int j = 0; j < VW; j++)
            if (base + j < n) p[(size_t)(base + j) * k + c] = t[j];
    }
}
#endif

/* Sign bit set (negative numbers, -0, -NaN), by reinterpreting the bits. */
#if VW == 1
#define SIGNBIT(x) (CAT(as_, IREAL_NAME)(x) < 0)
#else
#define SIGNBIT(x) (CAT(CAT(as_, IREAL_NAME), VW)(x) < 0)
#endif

/* atan2(y, x) inline, to about 2 ulp in double, with C's signed-zero rules (the
 * library's atan2 is a call on PoCL and took ~70% of a quaternion -> Euler kernel).
 * Reduced to u in [-tan(pi/8), tan(pi/8)] by swapping and by atan t = pi/4 +
 * atan((t-1)/(t+1)); there atan u = u + u^3 P(u^2), a degree-9 Chebyshev fit
 * (max error 1.5e-16 against extended precision).  x = y = 0 gives 0 or +-pi.
 * atan_reduced: that fit, for |u| <= tan(pi/8). */
INLINE rv atan_reduced(rv u)
{
    rv z = u * u;
    rv p = K(0.022753072847294123);
    p = p * z + K(-0.044838630120351504);
    p = p * z + K(0.057366279011616415);
    p = p * z + K(-0.06649682693169966);
    p = p * z + K(0.07691061891185508);
    p = p * z + K(-0.09090852628183839);
    p = p * z + K(0.11111109604982772);
    p = p * z + K(-0.1428571426424);
    p = p * z + K(0.1999999999986884);
    p = p * z + K(-0.33333333333333154);
    return u + u * z * p;
}

INLINE rv ratan2(rv y, rv x)
{
    rv ax = vabs(x), ay = vabs(y);
    iv swap = ay > ax;
    rv num = SEL(ay, ax, swap), den = SEL(ax, ay, swap); /* num <= den */
    iv big = num > K(0.41421356237309503) * den;         /* num/den > tan(pi/8) */
    rv un = SEL(num, num - den, big), ud = SEL(den, num + den, big);
    rv r = atan_reduced(un / SEL(ud, (rv)(K(1.0)), ud == K(0.0)));
    r = SEL(r, r + PI_R * K(0.25), big);
    r = SEL(r, PI_R * K(0.5) - r, swap);
    r = SEL(r, PI_R - r, SIGNBIT(x));
    return SEL(r, -r, SIGNBIT(y));
}

/* atan2(s, w) for s > 0, w >= 0 (the half angle of a quaternion with w >= 0, s = |v|),
 * and 1/s from the same division: 1 / (ud s) gives both 1/ud (for the reduced argument)
 * and 1/s.  Where s is 0, both are NaN/inf: callers select their own value there.  ud s
 * stays normal for the s and |q| the kernels pass (s >= 1e-162 or 0, |q| >= 1e-15). */
INLINE rv ratan2_q1(rv s, rv w, rv *inv_s)
{
    iv swap = s > w;
    rv num = SEL(s, w, swap), den = SEL(w, s, swap);
    iv big = num > K(0.41421356237309503) * den;
    rv un = SEL(num, num - den, big), ud = SEL(den, num + den, big);
    rv r1 = K(1.0) / (ud * s);
    *inv_s = ud * r1;
    rv r = atan_reduced(un * s * r1);
    r = SEL(r, r + PI_R * K(0.25), big);
    return SEL(r, PI_R * K(0.5) - r, swap);
}

/* 1/sqrt(n2), as sqrt(n2) * (1/n2): the square root and the division do not wait for
 * each other (about 1.5 ulp).  near1 (a compile-time flag): n2 is usually within 2e-3
 * of 1 (quaternions read from files), and there the binomial series to e^6 (e = n2 - 1,
 * truncation below 3e-20) replaces both; lanes further out take them, behind a
 * block-uniform branch. */
INLINE rv rnorm(rv n2, int near1)
{
    if (!near1)
        return SQRT(n2) * (K(1.0) / n2);
    rv e = n2 - K(1.0);
    rv r = K(0.2255859375);                    /* 231/1024 */
    r = r * e + K(-0.24609375);
    r = r * e + K(0.2734375);
    r = r * e + K(-0.3125);
    r = r * e + K(0.375);
    r = r * e + K(-0.5);
    r = r * e + K(1.0);
    iv far = !(vabs(e) <= K(2e-3));
    if (ANY(far))
        r = SEL(r, SQRT(n2) * (K(1.0) / n2), far);
    return r;
}

/* acos(w) / sqrt(1 - w^2) for 0 <= w <= 1: the half angle of a unit quaternion with
 * w >= 0 over |v|, so a rotation vector is 2 * this * v, with no square root, division
 * or atan2.  Analytic on [0, 1] (1 at w = 1); a degree-21 Chebyshev interpolant in
 * y = w - 1/2 (error 9e-18, about 1 ulp as evaluated), by Estrin's scheme so that the
 * terms do not wait for each other. */
INLINE rv acos_over_sin(rv w)
{
    rv y = w - K(0.5);
    rv y2 = y * y, y4 = y2 * y2, y8 = y4 * y4, y16 = y8 * y8;
    rv p0 = K(1.2091995761561452) + K(-0.5272002825625699) * y;
    rv p1 = K(0.2789327682081878) + K(-0.15869717537984313) * y;
    rv p2 = K(0.09378606359930279) + K(-0.05673371075439777) * y;
    rv p3 = K(0.03486553524128977) + K(-0.021671673310520223) * y;
    rv p4 = K(0.013586868002035497) + K(-0.00857556037034955) * y;
    rv p5 = K(0.00544183045476119) + K(-0.003468585678019203) * y;
    rv p6 = K(0.002219447772147238) + K(-0.0014243650267017863) * y;
    rv p7 = K(0.0009135482720474192) + K(-0.0005892147626322888) * y;
    rv p8 = K(0.0003953237101842806) + K(-0.0002560417122437251) * y;
    rv p9 = K(0.00012283334015718888) + K(-7.964563657263701e-05) * y;
    rv p10 = K(0.00012457839720996145) + K(-8.121007252839173e-05) * y;
    rv q0 = p0 + p1 * y2, q1 = p2 + p3 * y2, q2 = p4 + p5 * y2, q3 = p6 + p7 * y2, q4 = p8 + p9 * y2;
    rv o0 = q0 + q1 * y4, o1 = q2 + q3 * y4, o2 = q4 + p10 * y4;
    return (o0 + o1 * y8) + o2 * y16;
}

/* sin and cos of x together, inline (the library's is a call on PoCL).  Double only:
 * x = k pi/2 + r with k rounded by the 1.5 * 2^52 trick and r from a four-part pi/2
 * (Cody & Waite), then Taylor series on |r| <= pi/4 to x^17 / x^18 (truncation below
 * 1e-19): about 1 ulp up to |x| = 1.5e9 (PoCL's own sincos is off by ~5e-7 at 1e9);
 * beyond, the library. */
#if USE_DOUBLE
INLINE rv rsincos(rv x, rv *cos_out)
{
    const real magic = K(6755399441055744.0);
    rv t = x * K(0.6366197723675814) + magic;
    rv k = t - magic;
#if VW == 1
    iv q = as_long(t) & 3;
#else
    iv q = CAT(as_long, VW)(t) & 3;
#endif
    /* pi/2 in four parts of 23 bits (the last rounded): k * part is exact for
     * |k| < 2^30, and the subtractions cancel exactly */
    rv r = x - k * K(1.570796251296997);
    r = r - k * K(7.549789415861596e-08);
    r = r - k * K(5.390302529957765e-15);
    r = r - k * K(3.2820035428735005e-22);
    rv z = r * r;
    rv ps = K(2.8114572543455206e-15);
    ps = ps * z + K(-7.647163731819816e-13);
    ps = ps * z + K(1.6059043836821613e-10);
    ps = ps * z + K(-2.505210838544172e-08);
    ps = ps * z + K(2.7557319223985893e-06);
    ps = ps * z + K(-0.0001984126984126984);
    ps = ps * z + K(0.008333333333333333);
    ps = ps * z + K(-0.16666666666666666);
    rv pc = K(-1.5619206968586225e-16);
    pc = pc * z + K(4.779477332387385e-14);
    pc = pc * z + K(-1.1470745597729725e-11);
    pc = pc * z + K(2.08767569878681e-09);
    pc = pc * z + K(-2.755731922398589e-07);
    pc = pc * z + K(2.48015873015873e-05);
    pc = pc * z + K(-0.001388888888888889);
    pc = pc * z + K(0.041666666666666664);
    rv sr = r + r * z * ps;
    rv cr = K(1.0) - K(0.5) * z + z * z * pc;
    iv odd = (q & 1) != 0;
    rv sn = SEL(sr, cr, odd), cs = SEL(cr, sr, odd);
    sn = SEL(sn, -sn, (q & 2) != 0);
    cs = SEL(cs, -cs, ((q + 1) & 2) != 0);
    iv far = !(vabs(x) <= K(1.5e9)); /* also NaN */
    if (ANY(far)) {
        /* sin and cos, not sincos: a built-in writing through a private pointer stops
         * Oclgrind's uninitialised-value check ("Work item needed to access private
         * memory!", tests/test_oclgrind.py); this path is rare */
        sn = SEL(sn, sin(x), far);
        cs = SEL(cs, cos(x), far);
    }
    *cos_out = cs;
    return sn;
}
#define SINCOS(x, c) rsincos((x), (c))
#else
#define SINCOS(x, c) sincos((x), (c))
#endif

/* cos(t/2) and sin(t/2)/t for t^2 = a2 <= pi^2, as polynomials of degree 8 in t^2: the
 * Chebyshev interpolants on [0, pi^2] (truncation below 4e-17; with the rounding of the
 * evaluation, at most 1.8e-16 and 6.7e-17 off, where the Taylor series to degree 10 were
 * 1.5e-16 and 6.5e-17 off with two more terms each; 1e7 rows: rotvec->quat 23.1 -> 21.0 ms,
 * rotvec->matrix 39.8 -> 37.6).  No square root, sin/cos or division; 1 and 1/2 exactly
 * at a2 = 0.  Returns the lanes where a2 is larger (or NaN); the caller computes those its
 * own way. */
INLINE iv half_angle_series(rv a2, rv *c_out, rv *f_out)
{
    rv c = K(7.032740788271785e-19), f = K(2.0763968981158023e-20);
    c = c * a2 + K(-6.996400086521775e-16);    f = f * a2 + K(-2.3324666009434914e-17);
    c = c * a2 + K(5.096816855452432e-13);     f = f * a2 + K(1.960319931455879e-14);
    c = c * a2 + K(-2.6911441788111085e-10);   f = f * a2 + K(-1.2232474067660898e-11);
    c = c * a2 + K(9.688120030240205e-08);     f = f * a2 + K(5.3822889084432824e-09);
    c = c * a2 + K(-2.1701388888707797e-05);   f = f * a2 + K(-1.5500992063444278e-06);
    c = c * a2 + K(0.0026041666666664926);     f = f * a2 + K(0.00026041666666666206);
    c = c * a2 + K(-0.12499999999999993);      f = f * a2 + K(-0.020833333333333332);
    c = c * a2 + K(1.0);                       f = f * a2 + K(0.5);
    *c_out = c;
    *f_out = f;
    return !(a2 <= K(9.869604401089358)); /* pi^2 */
}

/* sin x for 0 <= x <= pi (slerp's weights), inline in both precisions: folded to
 * [0, pi/2] about pi/2 (pi - x from pi in two parts), then the half-angle series of
 * 2x.  The library's sin was a call on PoCL: 40% of a squad resampling. */
#if USE_DOUBLE
#define PI_LO_R K(1.2246467991473532e-16)
#else
#define PI_LO_R K(-8.742278e-08)
#endif
INLINE rv rsin_0pi(rv x)
{
    rv t = SEL(x, (PI_R - x) + PI_LO_R, x > PI_R * K(0.5));
    rv c, f;
    half_angle_series(K(4.0) * t * t, &c, &f); /* f = sin(t) / (2 t) */
    return K(2.0) * t * f;
}

/* A quaternion of VW lanes, w first. */
typedef struct { rv w, x, y, z; } qv;

INLINE qv qmul(qv a, qv b)
{
    qv r;
    r.w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z;
    r.x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y;
    r.y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x;
    r.z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w;
    return r;
}

#if VW == 1
/* exp(v / 2): the unit quaternion of a rotation vector v (rotcli.reference.rates.increments;
 * kernels/rates.cl's integration, kernels/guess.cl's rotation-vector candidates) */
INLINE qv rotvec_quat(real tx, real ty, real tz)
{
    const real a2 = tx * tx + ty * ty + tz * tz;
    real c, f;
    if (half_angle_series(a2, &c, &f)) { /* |v| > pi (or NaN) */
        const real a = SQRT(a2);
        const real sn = SINCOS(K(0.5) * a, &c);
        f = sn / a;
    }
    qv r;
    r.w = c; r.x = tx * f; r.y = ty * f; r.z = tz * f;
    return r;
}
#endif

INLINE qv qneg_where(qv q, iv m)
{
    q.w = SEL(q.w, -q.w, m);
    q.x = SEL(q.x, -q.x, m);
    q.y = SEL(q.y, -q.y, m);
    q.z = SEL(q.z, -q.z, m);
    return q;
}

/* Component `axis` (0 x, 1 y, 2 z) of the vector part; axis is the same for all lanes. */
INLINE rv qcomp(qv q, int axis)
{
    return axis == 0 ? q.x : (axis == 1 ? q.y : q.z);
}

/* Unit quaternion of a rotation by `angle` about basis axis `axis`. */
INLINE qv qaxis(int axis, rv angle)
{
    rv c, s = SINCOS(angle * K(0.5), &c);
    qv q;
    q.w = c;
    q.x = axis == 0 ? s : (rv)(K(0.0));
    q.y = axis == 1 ? s : (rv)(K(0.0));
    q.z = axis == 2 ? s : (rv)(K(0.0));
    return q;
}

#endif /* ROTMATH_H */
