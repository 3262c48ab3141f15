/* rmc_f32_math.h: the single-precision kernels of the generated float (f32) steps, in place of libm's sinf,
 * cosf, atan2f, acosf, asinf, ceilf, fminf, fmaxf and isfinite (newlib's isfinite calls __fpclassifyf).
 *
 * Header only: every kernel is static inline, so a step carries its own copy and exports nothing. Plain C99
 * float arithmetic, no double, no libm but sqrtf (correctly rounded everywhere): the same source gives
 * the same bits on every IEEE single-precision target when no multiply-add is contracted (GCC in ISO C mode,
 * -std=c99, does not contract; clang is told so below). Polynomials: near-minimax fits (bench/f32_kernel_fit.py),
 * coefficients rounded to float. RMC_F32_<KERNEL>_MAX_ERR is the bound host/c/f32_math_check.c holds a kernel to
 * against double libm over its range (tests/test_f32_math.py: 10^6 inputs each, every float of the range in the
 * slow test). NaN or an infinity in gives NaN out; a finite argument outside a kernel's range gives an unspecified
 * value (the generated steps never pass one: tests/test_f32_math.py bounds every argument over the declared domain
 * by interval arithmetic).
 */
#ifndef RMC_F32_MATH_H
#define RMC_F32_MATH_H

#include <math.h>
#include <stdint.h>

#define RMC_F32_MATH_VERSION 0x00000000u /* stamped by rmc codegen */

#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

#define RMC_F32_TRIG_RANGE 256.0f     /* |x| of sincos and wrap (the generated steps pass at most 35) */
#define RMC_F32_SINCOS_MAX_ERR 1.0e-7 /* absolute, sin and cos */
#define RMC_F32_WRAP_MAX_ERR 1.2e-7   /* absolute, against x - 2 pi k in exact arithmetic */
#define RMC_F32_ATAN2_MAX_ERR 2.0e-7  /* absolute, any finite (y, x) */
#define RMC_F32_ACOS_MAX_ERR 2.2e-7   /* absolute, x in [-1, 1] */
#define RMC_F32_ASIN_MAX_ERR 1.3e-7   /* absolute, x in [-1, 1] */

/* pi, pi/2, pi/4, 3 pi/4 as a float and the float of the rest */
#define RMC_F32_PI_HI 3.14159274f
#define RMC_F32_PI_LO (-8.74227766e-08f)
#define RMC_F32_PIO2_HI 1.57079637f
#define RMC_F32_PIO2_LO (-4.37113883e-08f)
#define RMC_F32_PIO4_HI 0.785398185f
#define RMC_F32_PIO4_LO (-2.18556941e-08f)
#define RMC_F32_3PIO4_HI 2.3561945f
#define RMC_F32_3PIO4_LO (-5.96244032e-09f)

typedef struct {
    float s, c;
} rmc_f32_pair;

/* finite: x - x is 0 for a finite x and NaN for inf or NaN (no __fpclassifyf) */
static inline int rmc_f32_isfinite(float x)
{
    return x - x == 0.0f;
}

/* C99 fminf / fmaxf: a NaN operand gives the other one (one comparison when b is a constant) */
static inline float rmc_f32_fmin(float a, float b)
{
    return a <= b ? a : (b != b ? a : b);
}

static inline float rmc_f32_fmax(float a, float b)
{
    return a >= b ? a : (b != b ? a : b);
}

/* the bits of x */
static inline uint32_t rmc_f32_bits(float x)
{
    union {
        float f;
        uint32_t u;
    } b;
    b.f = x;
    return b.u;
}

/* 1.5 * 2^23: for |q| < 2^22, (q + RMC_F32_ROUND) - RMC_F32_ROUND is q rounded to an integer, and the low bits
 * of q + RMC_F32_ROUND are that integer's */
#define RMC_F32_ROUND 12582912.0f

/* sin and cos of one angle, |x| <= RMC_F32_TRIG_RANGE: x = j pi/2 + r, |r| <= pi/4, with pi/2 in two parts
 * (1.5703125 has 8 bits, so j * 1.5703125 and x - j * 1.5703125 are exact); then odd and even polynomials in r */
static inline rmc_f32_pair rmc_f32_sincos(float x)
{
    rmc_f32_pair out;
    uint32_t j;
    float fj, r, z, s, c, t;
    fj = x * 0.636619747f + RMC_F32_ROUND;
    j = rmc_f32_bits(fj);
    fj = fj - RMC_F32_ROUND;
    r = (x - fj * 1.5703125f) - fj * 4.83826792e-4f;
    z = r * r;
    s = r + r * z * (-0.166666508f + z * (8.33197311e-3f + z * (-1.94949549e-4f)));
    c = 1.0f - 0.5f * z + z * z * (4.16666456e-2f + z * (-1.38873619e-3f + z * 2.44377334e-5f));
    if (j & 1u) {
        t = s;
        s = c;
        c = -t;
    }
    if (j & 2u) {
        s = -s;
        c = -c;
    }
    out.s = s;
    out.c = c;
    return out;
}

/* x - 2 pi k for x - 2 pi k in (-pi, pi] (SPEC's wrap; pi as its float), |x| <= RMC_F32_TRIG_RANGE; 2 pi in two
 * parts as in sincos. Within an ulp of an odd multiple of pi either end is a rounding of the wrap. */
static inline float rmc_f32_wrap(float x)
{
    float k, r;
    k = (x * 0.159154937f + RMC_F32_ROUND) - RMC_F32_ROUND;
    r = (x - k * 6.28125f) - k * 1.93530717e-3f;
    if (!(fabsf(r) < RMC_F32_PI_HI) && r != RMC_F32_PI_HI) {  /* the nearest turn was the wrong one */
        k = r > 0.0f ? k + 1.0f : k - 1.0f;
        r = (x - k * 6.28125f) - k * 1.93530717e-3f;
    }
    return r;
}

/* the sign bit (atan2 of signed zeros as C99's) */
static inline uint32_t rmc_f32_signbit(float x)
{
    return rmc_f32_bits(x) >> 31;
}

/* atan2(y, x) as C99's for finite (y, x), signed zeros included (an infinite operand may give NaN): one division
 * brings the angle of (|x|, |y|) to base + atan(t), |t| <= tan(pi/8), base 0, pi/4 or pi/2; an odd polynomial */
static inline float rmc_f32_atan2(float y, float x)
{
    static const float hi[5] = {0.0f, RMC_F32_PIO4_HI, RMC_F32_PIO2_HI, RMC_F32_3PIO4_HI, RMC_F32_PI_HI};
    static const float lo[5] = {0.0f, RMC_F32_PIO4_LO, RMC_F32_PIO2_LO, RMC_F32_3PIO4_LO, RMC_F32_PI_LO};
    const float ax = fabsf(x), ay = fabsf(y);
    float t, z, p;
    int octant;
    if (ay <= 0.414213568f * ax) {
        t = ax > 0.0f ? ay / ax : 0.0f;
        octant = 0;
    } else if (ax <= 0.414213568f * ay) {
        t = -ax / ay;
        octant = 2;
    } else {
        t = (ay - ax) / (ay + ax);
        octant = 1;
    }
    z = t * t;
    p = t + t * z * (-0.333327472f + z * (0.199715793f + z * (-0.138212979f + z * 7.89248273e-2f)));
    if (rmc_f32_signbit(x)) {  /* pi - (base + p) */
        octant = 4 - octant;
        p = -p;
    }
    p = hi[octant] + (lo[octant] + p);
    return rmc_f32_signbit(y) ? -p : p;
}

/* asin(x) - x = x z P(z), z = x^2, |x| <= 0.5 */
static inline float rmc_f32_asin_tail(float x, float z)
{
    return x * z * (0.166668221f + z * (7.49307722e-2f + z * (4.57077958e-2f + z * (2.31422372e-2f
                                                                                 + z * 4.37631235e-2f))));
}

/* acos(x), x in [-1, 1] (NaN outside): pi/2 - asin(x) for |x| <= 0.5, else 2 asin(s), s = sqrt((1 - |x|) / 2)
 * with (1 - |x|) / 2 exact; the small parts are summed first */
static inline float rmc_f32_acos(float x)
{
    const float ax = fabsf(x);
    float z, s;
    if (ax <= 0.5f) {
        z = x * x;
        return RMC_F32_PIO2_HI - (x + (rmc_f32_asin_tail(x, z) - RMC_F32_PIO2_LO));
    }
    z = (1.0f - ax) * 0.5f;
    s = sqrtf(z);
    if (x > 0.0f) {
        return 2.0f * (s + rmc_f32_asin_tail(s, z));
    }
    return RMC_F32_PI_HI - (2.0f * s + (2.0f * rmc_f32_asin_tail(s, z) - RMC_F32_PI_LO));
}

/* asin(x), x in [-1, 1] (NaN outside) */
static inline float rmc_f32_asin(float x)
{
    const float ax = fabsf(x);
    float z, s, a;
    if (ax <= 0.5f) {
        return x + rmc_f32_asin_tail(x, x * x);
    }
    z = (1.0f - ax) * 0.5f;
    s = sqrtf(z);
    a = RMC_F32_PIO2_HI - (2.0f * s + (2.0f * rmc_f32_asin_tail(s, z) - RMC_F32_PIO2_LO));
    return x > 0.0f ? a : -a;
}

#endif
