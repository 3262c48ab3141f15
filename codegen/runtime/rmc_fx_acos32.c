/* rmc fixed-point runtime: acos and asin in 32-bit arithmetic at two accuracy tiers (stated bounds:
 * codegen/kernels.py). Integer-only, see rmc_fx_runtime.h.
 *
 * For |x| <= 1/2 asin |x| directly; beyond, acos |x| = 2 asin t with t = sqrt((1 - |x|)/2) <= 1/2
 * (rmc_fx_sqrt32.c). asin t = t + t^3 R(t^2) on [0, 1/2], R minimax with positive coefficients: lo degree 3
 * (approximation error 2.9e-8 rad), hi degree 5 (8.5e-11). */
#include "rmc_fx_runtime.h"

#define PI_2_Q30 1686629713u  /* pi/2 and pi in Q30, rounded */
#define PI_Q30 3373259426u

/* |x| of a Q30 argument clamped to [-1, 1] (counted) */
RMC_FX_LEAF uint32_t unit_magnitude(int32_t x, uint32_t *sat)
{
    uint32_t a = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    if (a > 0x40000000u) { ++*sat; a = 0x40000000u; }
    return a;
}

/* asin t - t (Q32) for t in [0, 1/2] (Q32) */
RMC_FX_SHARED uint32_t asin_excess(uint32_t t, int hi)
{
    uint32_t z = rmc_fx_umulhi(t, t), r;                 /* t^2, Q32 */
    if (hi) {
        r = 56739897u + rmc_fx_umulhi(z, 167883902u);
        r = 138170102u + rmc_fx_umulhi(z, r);
        r = 190985083u + rmc_fx_umulhi(z, r);
        r = 322157525u + rmc_fx_umulhi(z, r);
        r = 715827306u + rmc_fx_umulhi(z, r);
    } else {
        r = 168334281u + (rmc_fx_umulh16(z, rmc_fx_opaque(54093u)) >> 4);  /* c3 in Q20 */
        r = 324443188u + rmc_fx_umulhi(z, r);
        r = 715753130u + rmc_fx_umulhi(z, r);
    }
    return rmc_fx_umulhi(rmc_fx_umulhi(z, t), r);          /* t^3 R(t^2) */
}

/* For a = |x| (Q30, <= 1): *small = a <= 1/2, and then asin a, else acos a; Q30 */
RMC_FX_SHARED uint32_t unit_angle(uint32_t a, uint32_t *small, int hi)
{
    uint32_t n, t;
    unsigned j;
    *small = a <= 0x20000000u;
    if (*small) {
        t = a << 2;                                         /* Q32 */
        return (t + asin_excess(t, hi) + 2u) >> 2;
    }
    n = (0x40000000u - a) << 1;                            /* (1 - a)/2 in Q32, < 2^30 */
    if (n == 0u) return 0u;
    /* n 4^j in [2^30, 2^32) */
    j = rmc_fx_normalise_even(&n) / 2u;
    t = (hi ? rmc_fx_sqrt_unit_hi(n) : rmc_fx_sqrt_unit_lo(n)) >> (j - 1u);  /* sqrt, Q32 */
    return (t + asin_excess(t, hi) + 1u) >> 1;              /* 2 asin t, Q30 */
}

RMC_FX_LEAF int32_t acos_tier(int32_t x, uint32_t *sat, int hi)
{
    uint32_t small, a = unit_angle(unit_magnitude(x, sat), &small, hi);
    if (small) a = x < 0 ? PI_2_Q30 + a : PI_2_Q30 - a;
    else if (x < 0) a = PI_Q30 - a;
    return (int32_t)((a + 1u) >> 1);                       /* Q29 */
}

RMC_FX_LEAF int32_t asin_tier(int32_t x, uint32_t *sat, int hi)
{
    uint32_t small, a = unit_angle(unit_magnitude(x, sat), &small, hi);
    if (!small) a = PI_2_Q30 - a;
    a = (a + 1u) >> 1;
    return x < 0 ? -(int32_t)a : (int32_t)a;
}

int32_t rmc_fx_acos_lo(int32_t x, uint32_t *sat) { return acos_tier(x, sat, 0); }
int32_t rmc_fx_acos_hi(int32_t x, uint32_t *sat) { return acos_tier(x, sat, 1); }
int32_t rmc_fx_asin_lo(int32_t x, uint32_t *sat) { return asin_tier(x, sat, 0); }
int32_t rmc_fx_asin_hi(int32_t x, uint32_t *sat) { return asin_tier(x, sat, 1); }
