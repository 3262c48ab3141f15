/* rmc fixed-point runtime: sine and cosine of a binary angle in 32-bit arithmetic, at three accuracy tiers
 * (stated bounds: codegen/kernels.py). Integer-only, see rmc_fx_runtime.h.
 *
 * Both tiers: the quadrant from the top two bits, the nearest of 65 table steps of pi/128 in the quadrant, and
 * the angle addition formulas for the remainder |d| <= pi/256 in sign-magnitude form (every product unsigned):
 *   sin(a +- d) = sin a (1 - e) +- cos a f,  cos(a +- d) = cos a (1 - e) -+ sin a f,
 * with f = sin d and e = 1 - cos d. lo: f = d, e = d^2/2 in 16x16 products (left out: d^3/6 < 3.1e-7).
 * hi: f = d - d^3/6, e = d^2/2 - d^4/24 in three-product 32x32 top words (left out: d^5/120 < 2.4e-12).
 * mid: f as in hi; e = d^2/2 and the products sin a e, cos a e in 16x16 products (left out: d^4/24 < 9.6e-10). */
#include "rmc_fx_runtime.h"

/* sin(i pi / 128) for i = 0..64, Q31 rounded (sin(pi/2) = 2^31); cos(i pi / 128) is entry 64 - i */
static const uint32_t QUADRANT_SIN[65] = {
    0, 52701887, 105372028, 157978697, 210490206, 262874923, 315101295, 367137861, 418953276, 470516330,
    521795963, 572761285, 623381598, 673626408, 723465451, 772868706, 821806413, 870249095, 918167572, 965532978,
    1012316784, 1058490808, 1104027237, 1148898640, 1193077991, 1236538675, 1279254516, 1321199781, 1362349204,
    1402678000, 1442161874, 1480777044, 1518500250, 1555308768, 1591180426, 1626093616, 1660027308, 1692961062,
    1724875040, 1755750017, 1785567396, 1814309216, 1841958164, 1868497586, 1893911494, 1918184581, 1941302225,
    1963250501, 1984016189, 2003586779, 2021950484, 2039096241, 2055013723, 2069693342, 2083126254, 2095304370,
    2106220352, 2115867626, 2124240380, 2131333572, 2137142927, 2141664948, 2144896910, 2146836866, 2147483648u};

/* sin and cos of bam, packed (rmc_fx_sin_of, rmc_fx_cos_of), from S = sin x and C = cos x (Q31, in [0, 2^31]) of
 * its angle x within the quadrant; Q30 rounded */
RMC_FX_SHARED uint64_t by_quadrant(uint32_t bam, uint32_t S, uint32_t C)
{
    uint32_t s30 = (S + 1u) >> 1, c30 = (C + 1u) >> 1, sw, cw;  /* sin and cos words */
    switch (bam >> 30) {
    case 0u: sw = s30; cw = c30; break;
    case 1u: sw = c30; cw = 0u - s30; break;
    case 2u: sw = 0u - s30; cw = 0u - c30; break;
    default: sw = 0u - c30; cw = s30; break;
    }
    return ((uint64_t)cw << 32) | sw;
}

uint64_t rmc_fx_sincos_lo(uint32_t bam)
{
    /* v: the angle within the quadrant, 2^23 per quarter turn (truncated: < 1.9e-7 rad); step i at i 2^17;
     * remainder |v - i 2^17| <= 2^16 */
    uint32_t v = (bam << 2) >> 9, i = (v + 0x10000u) >> 17, at = i << 17;
    uint32_t sa = QUADRANT_SIN[i], ca = QUADRANT_SIN[64u - i];
    uint32_t below = v < at, mag = below ? at - v : v - at;
    uint32_t d22 = (mag * 25736u + 0x4000u) >> 15;          /* d = mag 2 pi / 2^25 in Q22, <= 51472 */
    uint32_t h = (d22 * d22) >> 16;                         /* d^2/2 in Q29, <= 40425 */
    uint32_t sa16 = sa >> 15, ca16 = ca >> 15;              /* Q16, <= 2^16 */
    uint32_t S = sa - ((sa16 * h) >> 14), C = ca - ((ca16 * h) >> 14);
    uint32_t fs = (ca16 * d22) >> 7, fc = (sa16 * d22) >> 7;  /* cos a d, sin a d: Q31 */
    if (below) { S -= fs; C += fc; } else { S += fs; C -= fc; }
    return by_quadrant(bam, S, C);
}

/* hi's and mid's table step: the nearest step a = i pi/128 (2^24 per step in the quadrant's 2^30) to bam's angle
 * within the quadrant, its sin and cos (*sa, *ca, Q31), whether the angle is below it (*below), and the remainder's
 * magnitude d in Q37 (< 2^31): mag 2^8 (2 pi 2^29) / 2^32 */
RMC_FX_SHARED uint32_t table_step(uint32_t bam, uint32_t *sa, uint32_t *ca, uint32_t *below)
{
    uint32_t r = bam & 0x3FFFFFFFu, i = (r + 0x800000u) >> 24, at = i << 24;
    *sa = QUADRANT_SIN[i];
    *ca = QUADRANT_SIN[64u - i];
    *below = r < at;
    return rmc_fx_umulhi((*below ? at - r : r - at) << 8, 3373259426u);
}

uint64_t rmc_fx_sincos_hi(uint32_t bam)
{
    uint32_t sa, ca, below, d = table_step(bam, &sa, &ca, &below);
    uint32_t e = rmc_fx_umulhi(d << 1, d);                  /* d^2/2 in Q44, < 1.33e9 */
    uint32_t e28 = e >> 16, d22 = d >> 15;           /* Q28 <= 20212, Q22 <= 51472: for the small terms */
    uint32_t f = d - ((((d22 * e28) >> 13) * 21846u) >> 16);      /* d - d e/3 = d - d^3/6, Q37 */
    uint32_t fs, fc, es, ec, S, C;
    e -= (((e28 * e28) >> 12) * 10923u) >> 16;       /* - e^2/6 = - d^4/24, Q44 */
    fs = rmc_fx_umulhi(ca, f << 1);                         /* cos a f, Q37 */
    fc = rmc_fx_umulhi(sa, f << 1);
    es = rmc_fx_umulhi(sa, e << 1);                         /* sin a e, Q44 */
    ec = rmc_fx_umulhi(ca, e << 1);
    S = sa - ((es + 0x1000u) >> 13);
    C = ca - ((ec + 0x1000u) >> 13);
    fs = (fs + 32u) >> 6;
    fc = (fc + 32u) >> 6;
    if (below) { S -= fs; C += fc; } else { S += fs; C -= fc; }
    return by_quadrant(bam, S, C);
}

uint64_t rmc_fx_sincos_mid(uint32_t bam)
{
    uint32_t sa, ca, below, d = table_step(bam, &sa, &ca, &below);
    uint32_t d22 = d >> 15;                                 /* Q22 <= 51472 */
    uint32_t e28 = (d22 * d22) >> 17;                       /* d^2/2 in Q28 <= 20212 */
    uint32_t f = d - ((((d22 * e28) >> 13) * 21846u) >> 16);      /* d - d e/3 = d - d^3/6, Q37 */
    uint32_t es = (sa >> 15) * e28, ec = (ca >> 15) * e28;  /* sin a e, cos a e: Q16 x Q28, Q44 */
    uint32_t fs = rmc_fx_umulhi(ca, f << 1), fc = rmc_fx_umulhi(sa, f << 1);  /* cos a f, sin a f: Q37 */
    uint32_t S = sa - ((es + 0x1000u) >> 13), C = ca - ((ec + 0x1000u) >> 13);
    fs = (fs + 32u) >> 6;
    fc = (fc + 32u) >> 6;
    if (below) { S -= fs; C += fc; } else { S += fs; C -= fc; }
    return by_quadrant(bam, S, C);
}
