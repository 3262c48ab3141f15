/* rmc fixed-point runtime: atan2 in 32-bit arithmetic at two accuracy tiers (stated bounds: codegen/kernels.py).
 * Integer-only, see rmc_fx_runtime.h.
 *
 * The octant from the magnitudes (swapped so that ay <= ax), then a split near pi/8: beyond it the vector is turned
 * by -pi/4, whose tangent is (ax - ay) / (ax + ay). So atan is needed on q in [0, 0.4156] only (the fits are
 * minimax on [0, 0.42]): atan q = q - q^3 R(q^2), q = num / den by the reciprocal (rmc_fx_recip.c).
 * lo: R of degree 2 (approximation error 1.9e-7 rad); hi: degree 4 (1.9e-10 rad). */
#include "rmc_fx_runtime.h"

#define PI_4_Q30 843314857u   /* pi/4 and pi/2 in Q30, rounded */
#define PI_2_Q30 1686629713u

/* The first-octant ratio q in Q30 of (x, y) != (0, 0): at most 0.4156, below the true ratio by at most 2^-26.5
 * relative + 3 LSB. The angle is then base + atan q or base - atan q (*minus), base in Q30, and negated for y < 0. */
RMC_FX_LEAF uint32_t octant_ratio(int32_t y, int32_t x, uint32_t *base, uint32_t *minus)
{
    uint32_t ax = x < 0 ? 0u - (uint32_t)x : (uint32_t)x, ay = y < 0 ? 0u - (uint32_t)y : (uint32_t)y, num, den;
    uint32_t b = 0u, m = 0u;  /* angle = b + (-1)^m t of the first-octant angle t */
    if (ay > ax) { uint32_t t = ax; ax = ay; ay = t; b = PI_2_Q30; m = 1u; }  /* pi/2 - t */
    if (x < 0) { b = 2u * PI_2_Q30 - b; m ^= 1u; }                              /* pi - angle */
    if (ax >> 31) { ax >>= 1; ay >>= 1; }  /* |INT32_MIN|: ay loses its lowest bit, 2^-31 relative */
    /* ax into [2^30, 2^31) so that ax + ay fits (no count-leading-zeros on ARMv6-M) */
    if ((ax >> 15) == 0u) { ax <<= 16; ay <<= 16; }
    if ((ax >> 23) == 0u) { ax <<= 8; ay <<= 8; }
    if ((ax >> 27) == 0u) { ax <<= 4; ay <<= 4; }
    if ((ax >> 29) == 0u) { ax <<= 2; ay <<= 2; }
    if ((ax >> 30) == 0u) { ax <<= 1; ay <<= 1; }
    if ((ay >> 8) * 77u > (ax >> 3)) {  /* ay / ax > 32/77 = 0.4156 (the exact threshold does not matter) */
        num = ax - ay;                     /* t = pi/4 - atan q */
        den = ax + ay;
        b = m ? b - PI_4_Q30 : b + PI_4_Q30;
        m ^= 1u;
    } else {
        num = ay;
        den = ax;
    }
    if ((den >> 31) == 0u) { den <<= 1; num <<= 1; }
    *base = b;
    *minus = m;
    return rmc_fx_umulhi(num, rmc_fx_recip(den));
}

/* the angle in Q29 from its parts (octant_ratio) and a = atan q (Q30) */
RMC_FX_LEAF int32_t unfold(int32_t y, uint32_t base, uint32_t minus, uint32_t a)
{
    a = ((minus ? base - a : base + a) + 1u) >> 1;
    return y < 0 ? -(int32_t)a : (int32_t)a;
}

int32_t rmc_fx_atan2_lo(int32_t y, int32_t x)
{
    uint32_t base, minus, q, z, r;
    if (x == 0 && y == 0) return 0;
    q = octant_ratio(y, x, &base, &minus);
    z = rmc_fx_umulhi(q << 2, q << 2);                                          /* q^2, Q32 */
    r = 844123928u - rmc_fx_umulh16(z, rmc_fx_opaque(7195u));
    r = 1431172235u - rmc_fx_umulh16(z, r >> 16);                               /* R(q^2), Q32 */
    return unfold(y, base, minus, q - rmc_fx_umulhi(rmc_fx_umulhi(z, q), r));  /* q - q^3 R */
}

int32_t rmc_fx_atan2_hi(int32_t y, int32_t x)
{
    uint32_t base, minus, q, z, r;
    if (x == 0 && y == 0) return 0;
    q = octant_ratio(y, x, &base, &minus);
    z = rmc_fx_umulhi(q << 2, q << 2);
    r = 451362296u - rmc_fx_umulhi(z, 252634620u);
    r = 611202702u - rmc_fx_umulhi(z, r);
    r = 858893650u - rmc_fx_umulhi(z, r);
    r = 1431654286u - rmc_fx_umulhi(z, r);
    return unfold(y, base, minus, q - rmc_fx_umulhi(rmc_fx_umulhi(z, q), r));
}
