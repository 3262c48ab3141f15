/* rmc fixed-point runtime: the reciprocal in 32-bit arithmetic, for the kernels that divide (atan2, the 28-bit
 * division). Integer-only, see rmc_fx_runtime.h. */
#include "rmc_fx_runtime.h"

/* 2 / (lo + hi) of the intervals [lo, hi) = [1/2 + j/128, 1/2 + (j + 1)/128), j = 0..63, Q15 rounded: the seed y of
 * 1/x with |1 - x y| <= 2^-7 for every x of its interval */
static const uint16_t RECIP_SEED[64] = {
    65028, 64035, 63072, 62138, 61231, 60350, 59494, 58662, 57852, 57065, 56299, 55554, 54828, 54120, 53431, 52759,
    52103, 51464, 50840, 50231, 49637, 49056, 48489, 47935, 47393, 46864, 46346, 45839, 45344, 44859, 44384, 43919,
    43464, 43019, 42582, 42154, 41734, 41323, 40920, 40525, 40137, 39756, 39383, 39017, 38657, 38304, 37958, 37617,
    37283, 36954, 36631, 36314, 36003, 35696, 35395, 35099, 34808, 34521, 34239, 33962, 33689, 33421, 33157, 32897};

/* Y ~ 2^62 / d, i.e. 1/x in Q30 for x = d / 2^32, for d in [2^31, 2^32). Two Newton steps y' = y (2 - x y) from the
 * seed, y in Q15 and the factor 2 - x y in Q31 (positive, so every product is unsigned 16x32). A Newton step never
 * overshoots 1/x, x y is rounded up and every product down, so Y <= 2^62 / d. The first step leaves
 * 1 - x y <= 2^-14 + 2^-15 (the seed's square, and y cut to Q15), the second its square: Y >= 2^62 / d (1 - 2^-26.5). */
uint32_t rmc_fx_recip(uint32_t d)
{
    uint32_t y = RECIP_SEED[(d >> 25) & 63u];
    uint32_t w = 0u - (rmc_fx_umulh16(d, y) + 2u);  /* 2 - x y, Q31: the product's two floors are below 2 */
    y = rmc_fx_umulh16(w, y) >> 15;                  /* Q15, <= 2^16 */
    w = 0u - (rmc_fx_umulh16(d, y) + 2u);
    return rmc_fx_umulh16(w, y);
}
