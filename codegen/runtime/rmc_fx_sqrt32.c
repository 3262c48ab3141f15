/* rmc fixed-point runtime: square roots in 32-bit arithmetic (stated bounds: codegen/kernels.py). Integer-only, see
 * rmc_fx_runtime.h. */
#include "rmc_fx_runtime.h"

/* sqrt(2 / (lo + hi)) of the intervals [lo, hi) = [i/128, (i + 1)/128), i = 32..127, Q15 rounded: the seed y of
 * 1/sqrt(x) with |1 - x y^2| <= 2^-6 on its interval */
static const uint16_t RSQRT_SEED[96] = {
    65030, 64052, 63117, 62222, 61363, 60540, 59748, 58987, 58254, 57548, 56867, 56210, 55574, 54960, 54366, 53791,
    53233, 52693, 52169, 51660, 51165, 50685, 50218, 49763, 49321, 48890, 48470, 48061, 47663, 47273, 46894, 46523,
    46161, 45807, 45462, 45124, 44793, 44470, 44153, 43843, 43540, 43243, 42951, 42666, 42386, 42112, 41843, 41579,
    41320, 41065, 40816, 40571, 40330, 40093, 39861, 39632, 39408, 39187, 38970, 38756, 38546, 38340, 38136, 37936,
    37739, 37545, 37354, 37166, 36980, 36798, 36618, 36441, 36266, 36093, 35924, 35756, 35591, 35428, 35267, 35109,
    34953, 34798, 34646, 34496, 34347, 34201, 34056, 33913, 33772, 33633, 33496, 33360, 33225, 33093, 32962, 32832};

/* x - s^2 (Q32) for s (Q31) below sqrt(x), with s^2 rounded up (0 where that passes x): never above the true x - s^2,
 * so a Heron step from it stays below sqrt(x) */
RMC_FX_LEAF uint32_t residual(uint32_t n, uint32_t s)
{
    uint32_t sq = rmc_fx_umulhi(s << 1, s << 1) + 3u;
    return n > sq ? n - sq : 0u;
}

/* sqrt(x) in Q31 for x = n / 2^32, n in [2^30, 2^32). One Newton step on y ~ 1/sqrt(x), y' = y (3 - x y^2)/2, from
 * the seed (the factor (3 - x y^2)/2 positive, x y^2 rounded up: y' <= 1/sqrt(x), 1 - x y'^2 <= 2^-12.4), then
 * s = x y' and Heron steps s' = s + (x - s^2) y'/2: with s = sqrt(x) (1 - e) and y' = (1 - h)/sqrt(x) a step leaves
 * sqrt(x) (1 - e^2/2 - e h), below sqrt(x). Every product rounds down. hi: two Heron steps, lo: one. */
RMC_FX_SHARED uint32_t sqrt_unit(uint32_t n, int hi)
{
    uint32_t y = RSQRT_SEED[(n >> 25) - 32u], s;
    uint32_t v = rmc_fx_umulhi(n, y * y) + 3u;             /* x y^2, Q30, rounded up (y^2 < 2^32) */
    y = rmc_fx_umulh16(((3u << 30) - v) >> 1, y) << 1;       /* Q30, below 2^31 */
    s = rmc_fx_umulhi(n, y << 1);                           /* Q31 */
    s += rmc_fx_umulhi(residual(n, s), y);                  /* + (x - s^2) y'/2, Q31 */
    if (hi) s += rmc_fx_umulhi(residual(n, s), y);
    return s;
}

uint32_t rmc_fx_sqrt_unit_lo(uint32_t n) { return sqrt_unit(n, 0); }
uint32_t rmc_fx_sqrt_unit_hi(uint32_t n) { return sqrt_unit(n, 1); }

/* sqrt(a 2^s) as rmc_fx_sqrt (a < 0: 0, counted; beyond INT32_MAX: saturated, counted) from the unit root of a
 * moved into [2^30, 2^32) by an even shift (an odd one too when s is odd: exact, the bits only move left) */
RMC_FX_LEAF int32_t sqrt_scaled(int32_t a, int s, uint32_t *sat, int hi)
{
    uint32_t n = (uint32_t)a, r;
    int e = s, m;
    if (a <= 0) {
        if (a < 0) ++*sat;
        return 0;
    }
    if ((unsigned)s + 64u > 128u) e = s > 0 ? 64 : -64;  /* the same result (saturated; 0), no overflow below */
    e -= (int)rmc_fx_normalise_even(&n);
    if (e & 1) {  /* a 2^s = n 2^e with e even: n < 2^31 doubles; n >= 2^31 had two zero bits shifted in */
        if (n >> 31) { n >>= 1; ++e; } else { n <<= 1; --e; }
    }
    r = sqrt_unit(n, hi);        /* sqrt(a 2^s) = r 2^m, r in [2^30, 2^31) */
    m = e / 2 - 15;
    if (m > 0) return rmc_fx_saturate(0u, sat);
    if (m == 0) return (int32_t)r;
    if (m < -31) return 0;
    return (int32_t)((r + (1u << (-m - 1))) >> -m);
}

int32_t rmc_fx_sqrt_lo(int32_t a, int s, uint32_t *sat) { return sqrt_scaled(a, s, sat, 0); }
int32_t rmc_fx_sqrt_hi(int32_t a, int s, uint32_t *sat) { return sqrt_scaled(a, s, sat, 1); }
