/* rmc fixed-point runtime: the reciprocal in 32-bit arithmetic, for the kernels that divide (atan2, the 32-bit
 * division). Integer-only, see rmc_fx_runtime.h. */
#include "rmc_fx_runtime.h"

/* 2 / (lo + hi) of the intervals [lo, hi) = [1/2 + j/256, 1/2 + (j + 1)/256), j = 0..127, Q15 rounded: the seed y of
 * 1/x with |1 - x y| <= 2^-8 for every x of its interval */
static const uint16_t RECIP_SEED[128] = {
    65281, 64777, 64281, 63792, 63310, 62836, 62369, 61909, 61455, 61008, 60568, 60133, 59705, 59283, 58867, 58457,
    58053, 57654, 57260, 56872, 56489, 56111, 55738, 55370, 55007, 54649, 54295, 53946, 53601, 53261, 52925, 52593,
    52265, 51942, 51622, 51306, 50995, 50686, 50382, 50081, 49784, 49490, 49200, 48913, 48630, 48349, 48072, 47798,
    47528, 47260, 46995, 46733, 46474, 46218, 45965, 45714, 45467, 45222, 44979, 44739, 44502, 44267, 44035, 43805,
    43577, 43352, 43129, 42908, 42690, 42474, 42260, 42048, 41838, 41631, 41425, 41222, 41020, 40820, 40623, 40427,
    40233, 40041, 39851, 39662, 39476, 39291, 39108, 38926, 38746, 38568, 38392, 38217, 38044, 37872, 37702, 37533,
    37366, 37200, 37036, 36873, 36712, 36552, 36393, 36236, 36080, 35926, 35772, 35620, 35470, 35320, 35172, 35026,
    34880, 34735, 34592, 34450, 34309, 34169, 34031, 33893, 33757, 33622, 33487, 33354, 33222, 33091, 32961, 32832};

/* Y ~ 2^62 / d, i.e. 1/x in Q30 for x = d / 2^32, for d in [2^31, 2^32). Two Newton steps y' = y (2 - x y) from the
 * seed, y in Q15 and the factor 2 - x y in Q31 (positive, so every product is unsigned 16x32). A Newton step never
 * overshoots 1/x, x y is rounded up and every product down, so Y <= 2^62 / d. The first step leaves
 * 1 - x y <= 2^-16 + 2^-15 (the seed's square, and y cut to Q15), the second its square (2^-28.8) and its own
 * roundings (a few 2^-31). */
uint32_t rmc_fx_recip(uint32_t d)
{
    uint32_t y = RECIP_SEED[(d >> 24) & 127u];
    uint32_t w = 0u - (rmc_fx_umulh16(d, y) + 2u);  /* 2 - x y, Q31: the product's two floors are below 2 */
    y = rmc_fx_umulh16(w, y) >> 15;                  /* Q15, <= 2^16 */
    w = 0u - (rmc_fx_umulh16(d, y) + 2u);
    return rmc_fx_umulh16(w, y);
}
