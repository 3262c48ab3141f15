/* rmc fixed-point runtime: atan2 in 32-bit arithmetic at two accuracy tiers (stated bounds: codegen/kernels.py).
 * Integer-only, see rmc_fx_runtime.h.
 *
 * The octant from the magnitudes (swapped so that ay <= ax), then a split near pi/8: beyond it the vector is turned
 * by -pi/4, whose tangent is (ax - ay) / (ax + ay). So atan is needed on q in [0, 0.4156] only (the fits are
 * minimax on [0, 0.42]): atan q = q - q^3 R(q^2), q = num / den by the reciprocal (rmc_fx_recip.c).
 * lo: R of degree 2 (approximation error 1.9e-7 rad); hi: degree 4 (1.9e-10 rad). */
#include "rmc_fx_runtime.h"

/* k pi/4 in Q30, rounded once */
static const uint32_t QUARTER_PI_Q30[5] = {0u, 843314857u, 1686629713u, 2529944570u, 3373259426u};

/* The first-octant ratio q in Q32 of (x, y) != (0, 0): at most 0.4156, below the true ratio by at most 2.7e-9
 * relative (the reciprocal) + 3 LSB. The angle is k pi/4 + atan q or k pi/4 - atan q (*minus), negated for y < 0. */
RMC_FX_SHARED uint32_t octant_ratio(int32_t y, int32_t x, uint32_t *k, uint32_t *minus)
{
    uint32_t ax = x < 0 ? 0u - (uint32_t)x : (uint32_t)x, ay = y < 0 ? 0u - (uint32_t)y : (uint32_t)y, num, den;
    uint32_t quarters = 0u, m = 0u;  /* angle = quarters pi/4 + (-1)^m t of the first-octant angle t */
    if (ay > ax) { uint32_t t = ax; ax = ay; ay = t; quarters = 2u; m = 1u; }  /* pi/2 - t */
    if (x < 0) { quarters = 4u - quarters; m ^= 1u; }                            /* pi - angle */
    if (ax >> 31) { ax >>= 1; ay >>= 1; }  /* |INT32_MIN|: ay loses its lowest bit, 2^-31 relative */
    (void)rmc_fx_normalise(&ax, &ay, 1u, 0);  /* ax (!= 0: ay <= ax) into [2^30, 2^31), so that ax + ay fits */
    if ((ay >> 8) * 77u > (ax >> 3)) {  /* ay / ax > 32/77 = 0.4156 (the exact threshold does not matter) */
        num = ax - ay;                     /* t = pi/4 - atan q */
        den = ax + ay;
        quarters = m ? quarters - 1u : quarters + 1u;
        m ^= 1u;
    } else {
        num = ay;
        den = ax;
    }
    if ((den >> 31) == 0u) { den <<= 1; num <<= 1; }
    *k = quarters;
    *minus = m;
    /* num < 0.42 den < 2^31 and the reciprocal < 2^31: both doubled, the product is q in Q32 */
    return rmc_fx_umulhi(num << 1, rmc_fx_recip(den) << 1);
}

/* the angle in Q29 from its parts (octant_ratio) and a = atan q (Q32) */
RMC_FX_SHARED int32_t unfold(int32_t y, uint32_t k, uint32_t minus, uint32_t a)
{
    a = (a + 2u) >> 2;  /* Q30 */
    a = ((minus ? QUARTER_PI_Q30[k] - a : QUARTER_PI_Q30[k] + a) + 1u) >> 1;
    return y < 0 ? -(int32_t)a : (int32_t)a;
}

int32_t rmc_fx_atan2_lo(int32_t y, int32_t x)
{
    uint32_t k, minus, q, z, r;
    if (x == 0 && y == 0) return 0;
    q = octant_ratio(y, x, &k, &minus);
    z = rmc_fx_umulhi(q, q);                                      /* q^2, Q32 */
    r = 844123928u - (rmc_fx_umulh16(z, rmc_fx_opaque(57562u)) >> 3);  /* c2 in Q19 */
    r = 1431172235u - rmc_fx_umulhi(z, r);                       /* R(q^2), Q32 */
    return unfold(y, k, minus, q - rmc_fx_umulhi(rmc_fx_umulhi(z, q), r));  /* q - q^3 R */
}

int32_t rmc_fx_atan2_hi(int32_t y, int32_t x)
{
    uint32_t k, minus, q, z, r;
    if (x == 0 && y == 0) return 0;
    q = octant_ratio(y, x, &k, &minus);
    z = rmc_fx_umulhi(q, q);
    r = 451362296u - rmc_fx_umulhi(z, 252634620u);
    r = 611202702u - rmc_fx_umulhi(z, r);
    r = 858893650u - rmc_fx_umulhi(z, r);
    r = 1431654286u - rmc_fx_umulhi(z, r);
    return unfold(y, k, minus, q - rmc_fx_umulhi(rmc_fx_umulhi(z, q), r));
}
