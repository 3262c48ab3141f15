/* rmc fixed-point runtime: the non-inline functions (square root, trigonometry). Integer-only, see the header. */
#include "rmc_fx_runtime.h"

/* a saturated result, counted: -INT32_MAX if negative, else INT32_MAX */
int32_t rmc_fx_saturate(uint32_t negative, uint32_t *sat)
{
    ++*sat;
    return negative ? -RMC_FX_MAX : RMC_FX_MAX;
}

/* floor(sqrt(n)), digit by digit (two bits of n per root bit). The root's top 16 bits are the root of the high
 * word, found in 32-bit arithmetic; the low word's 16 digit pairs follow (the remainder is at most twice the
 * root). Same integer as the plain 64-bit bitwise loop, in about half the steps of 64-bit work. */
uint32_t rmc_fx_isqrt64(uint64_t n)
{
    uint32_t hi = (uint32_t)(n >> 32), lo = (uint32_t)n, root = 0u, bit = UINT32_C(1) << 30;
    uint64_t rem;
    int i;
    while (bit > hi) bit >>= 2;
    while (bit != 0u) {  /* root = floor(sqrt(hi)), hi = the remainder */
        if (hi >= root + bit) {
            hi -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    /* next digit pair: root 2R + 1 fits when 4 rem + pair >= 4R + 1. Before pair j the root is below 2^(16+j)
     * and rem <= 2R, so 4 rem + 3 < 2^(19+j): 32 bits hold it for j <= 13, the last two pairs need 64 */
    for (i = 0; i < 14; ++i) {
        uint32_t trial = (root << 2) | 1u;
        hi = (hi << 2) | (lo >> 30);
        lo <<= 2;
        root <<= 1;
        if (hi >= trial) { hi -= trial; root |= 1u; }
    }
    rem = hi;
    for (i = 0; i < 2; ++i) {
        uint64_t trial = ((uint64_t)root << 2) | 1u;
        rem = (rem << 2) | (lo >> 30);
        lo <<= 2;
        root <<= 1;
        if (rem >= trial) { rem -= trial; root |= 1u; }
    }
    return root;
}

/* floor(n / d) for d < 2^31 and n < d 2^31 (so the quotient has 31 bits): restoring division, one quotient bit
 * per step. The partial remainder r stays below d, so 2 r + 1 fits 32 bits; the dividend's low 31 bits shift
 * out of the top of `low` while the quotient bits shift in at its bottom. */
uint32_t rmc_fx_udiv_q31(uint64_t n, uint32_t d)
{
    uint32_t r = (uint32_t)(n >> 31), low = (uint32_t)n << 1;
    int i;
#if defined(__GNUC__) && !defined(__clang__) && !defined(__OPTIMIZE_SIZE__)
#pragma GCC unroll 31
#endif
    for (i = 0; i < 31; ++i) {
        r = (r << 1) | (low >> 31);
        low <<= 1;
        if (r >= d) { r -= d; low |= 1u; }
    }
    return low;
}

int32_t rmc_fx_sqrt(int32_t a, int s, uint32_t *sat)
{
    uint64_t n, r;
    if (a < 0) { ++*sat; return 0; }
    if (s > 32) {  /* sqrt(a 2^s) = sqrt(a 2^(s - 2k)) 2^k: keeps the radicand in 64 bits (error <= 2^(k-1) LSB) */
        unsigned k = (unsigned)(s - 31) / 2u;
        int64_t r64 = (int64_t)rmc_fx_sqrt(a, s - 2 * (int)k, sat);
        if (k > 31u) return r64 == 0 ? 0 : rmc_fx_sat64(INT64_MAX, sat);
        return rmc_fx_sat64(r64 * ((int64_t)1 << k), sat);
    }
    if (s >= 0) n = (uint64_t)a << (unsigned)s;
    else if (s > -63) n = (uint64_t)a >> (unsigned)(-s);
    else n = 0u;
    r = rmc_fx_isqrt64(n);
    if (n - rmc_fx_umul64((uint32_t)r, (uint32_t)r) > r) ++r;  /* round to nearest: (r + 1/2)^2 = r^2 + r + 1/4 */
    if (r > (uint64_t)RMC_FX_MAX) { ++*sat; return RMC_FX_MAX; }
    return (int32_t)r;
}

/* sin and cos of i pi / 128, i = 0..32 (the first octant in 32 steps), Q31 rounded; cos 0 = 2^31 */
static const uint32_t SIN_TABLE[33] = {
    0, 52701887, 105372028, 157978697, 210490206, 262874923, 315101295, 367137861, 418953276, 470516330,
    521795963, 572761285, 623381598, 673626408, 723465451, 772868706, 821806413, 870249095, 918167572, 965532978,
    1012316784, 1058490808, 1104027237, 1148898640, 1193077991, 1236538675, 1279254516, 1321199781, 1362349204,
    1402678000, 1442161874, 1480777044, 1518500250};
static const uint32_t COS_TABLE[33] = {
    2147483648u, 2146836866, 2144896910, 2141664948, 2137142927, 2131333572, 2124240380, 2115867626, 2106220352,
    2095304370, 2083126254, 2069693342, 2055013723, 2039096241, 2021950484, 2003586779, 1984016189, 1963250501,
    1941302225, 1918184581, 1893911494, 1868497586, 1841958164, 1814309216, 1785567396, 1755750017, 1724875040,
    1692961062, 1660027308, 1626093616, 1591180426, 1555308768, 1518500250};

/* round(a b / 2^s) of unsigned operands, 1 <= s <= 32 */
RMC_FX_LEAF uint32_t umul_round(uint32_t a, uint32_t b, unsigned s)
{
    return (uint32_t)((rmc_fx_umul64(a, b) + (UINT64_C(1) << (s - 1u))) >> s);
}

/* sin and cos (Q31) of the first-octant binary angle r <= 2^29: the table at the nearest step below, then the
 * angle addition formulas with sin d = d - d^3/6 and 1 - cos d = d^2/2 - d^4/24 for the remainder d < pi/128
 * (left out: d^5/120 < 8e-11, d^6/720 < 4e-13). The small terms need few bits: 16x16 products. */
static void sincos_octant(uint32_t r, uint32_t *s, uint32_t *c)
{
    uint32_t i = r >> 24, delta = r & 0xFFFFFFu;
    uint32_t sa = SIN_TABLE[i], ca = COS_TABLE[i];
    uint32_t d = umul_round(delta, UINT32_C(1686629713), 29u);     /* delta pi: d in Q31, < 2^25.7 */
    uint32_t d2 = umul_round(d, d, 31u);                           /* d^2, Q31, < 2^20.3 */
    uint32_t h = d2 >> 5, d4 = (h * h) >> 21;                      /* d^4, Q31, < 2^10 */
    uint32_t d3 = (h * (d >> 10)) >> 16;                           /* d^3, Q31, < 2^15 */
    uint32_t e = d2 - ((d4 * 21846u) >> 18);                       /* 1 - cos d, Q32 (d^4/24 = d4/12 in Q32) */
    uint32_t f = d - ((d3 * 10923u) >> 16);                        /* sin d, Q31 */
    *s = sa + umul_round(ca, f, 31u) - umul_round(sa, e, 32u);
    *c = ca - umul_round(sa, f, 31u) - umul_round(ca, e, 32u);
}

void rmc_fx_sincos(uint32_t bam, int32_t *s, int32_t *c)
{
    uint32_t quadrant = bam >> 30, r = bam & 0x3FFFFFFFu, so, co;
    int swapped = r > 0x20000000u;
    int32_t s30, c30;
    if (swapped) r = 0x40000000u - r;
    sincos_octant(r, &so, &co);
    if (swapped) { uint32_t tmp = so; so = co; co = tmp; }
    s30 = (int32_t)((so >> 1) + (so & 1u));  /* Q30, in [0, 2^30] */
    c30 = (int32_t)((co >> 1) + (co & 1u));
    switch (quadrant) {
    case 0u: *s = s30; *c = c30; break;
    case 1u: *s = c30; *c = -s30; break;
    case 2u: *s = -s30; *c = -c30; break;
    default: *s = -c30; *c = s30; break;
    }
}

/* atan(2^-i) in Q31 radians */
static const uint32_t ATAN_TABLE[31] = {
    1686629713, 995675659, 526087673, 267050317, 134043374, 67087031, 33551702, 16776875, 8388565, 4194299,
    2097151, 1048576, 524288, 262144, 131072, 65536, 32768, 16384, 8192, 4096, 2048, 1024, 512, 256, 128,
    64, 32, 16, 8, 4, 2};

static uint32_t magnitude(int32_t a)
{
    return a < 0 ? (uint32_t)(-(a + 1)) + 1u : (uint32_t)a;
}

/* floor(n 2^24 / d) for n < d < 2^31 (so the quotient has 24 bits): restoring division, one bit per step */
static uint32_t udiv_24(uint32_t n, uint32_t d)
{
#if defined(__ARM_ARCH_6M__) || defined(RMC_FX_PORTABLE_ARITH)
    uint32_t r = n, q = 0u;
    int i;
    for (i = 0; i < 24; ++i) {
        r <<= 1;  /* r < d < 2^31: no overflow */
        q <<= 1;
        if (r >= d) { r -= d; q |= 1u; }
    }
    return q;
#else
    return (uint32_t)(((uint64_t)n << 24) / d);  /* the same floor; cheaper where a divide instruction helps */
#endif
}

/* CORDIC steps, then the residual angle is below atan(2^-7) and atan(q) = q - q^3/3 + q^5/5 - ... with
 * q^5/5 < 6e-12 rad left out */
#define ATAN_CORDIC_STEPS 8

int32_t rmc_fx_atan2(int32_t y, int32_t x)
{
    uint32_t ax = magnitude(x), ay = magnitude(y);
    int swapped = ay > ax;
    int32_t X, Y, theta, zi;
    uint32_t z = 0u;  /* the angle's bits: partial sums may pass 2^31, the final one is below pi/4 in Q31 */
    int i;
    if (ax == 0u && ay == 0u) return 0;
    if (swapped) { uint32_t tmp = ax; ax = ay; ay = tmp; }
    /* normalise ax into [2^28, 2^29): room for the CORDIC gain 1.65 times sqrt(2) */
    while (ax < 0x10000000u) { ax <<= 1; ay <<= 1; }
    while (ax >= 0x20000000u) { ax >>= 1; ay >>= 1; }
    X = (int32_t)ax;
    Y = (int32_t)ay;
    for (i = 0; i < ATAN_CORDIC_STEPS; ++i) {  /* vectoring: rotate (X, Y) towards the x axis, accumulate the angle */
        /* X only grows from its positive start: its floor shift is the unsigned one */
        int32_t dx = rmc_fx_asr32(Y, (unsigned)i), dy = (int32_t)((uint32_t)X >> i);
        if (Y > 0) { X += dx; Y -= dy; z += ATAN_TABLE[i]; }
        else if (Y < 0) { X -= dx; Y += dy; z -= ATAN_TABLE[i]; }
        else break;
    }
    if (Y != 0) {  /* the residual angle atan(Y / X), |Y / X| < 2^-7 */
        uint32_t ry = magnitude(Y), lim = (uint32_t)X >> 7;
        uint32_t q = udiv_24((ry < lim ? ry : lim - 1u) << 7, (uint32_t)X);  /* Y / X in Q31, < 2^24 (ry < lim) */
        uint32_t u = q >> 8, u2 = (u * u) >> 16, cube = (u2 * u) >> 22;      /* q^3 in Q31, < 2^11 */
        q -= (cube * 21846u) >> 16;                                          /* - q^3 / 3 */
        z = Y > 0 ? z + q : z - q;
    }
    zi = (z >> 31) ? -(int32_t)~z - 1 : (int32_t)z;
    theta = (int32_t)rmc_fx_rshr64(zi, 2u);                 /* Q29, in [0, pi/4] */
    if (swapped) theta = 843314857 - theta;                 /* pi/2 - theta */
    if (x < 0) theta = 1686629713 - theta;                  /* pi - theta */
    if (y < 0) theta = -theta;
    return theta;
}

static int32_t unit_clamp(int32_t x, uint32_t *sat)
{
    if (x > 0x40000000) { ++*sat; return 0x40000000; }
    if (x < -0x40000000) { ++*sat; return -0x40000000; }
    return x;
}

/* sqrt(1 - x^2) in Q30 for x in Q30, |x| <= 1 */
static int32_t cofactor(int32_t x)
{
    uint64_t n = (UINT64_C(1) << 60) - rmc_fx_mul_bits(x, x), r = rmc_fx_isqrt64(n);
    if (n - rmc_fx_umul64((uint32_t)r, (uint32_t)r) > r) ++r;
    return (int32_t)r;
}

int32_t rmc_fx_acos(int32_t x, uint32_t *sat)
{
    x = unit_clamp(x, sat);
    return rmc_fx_atan2(cofactor(x), x);
}

int32_t rmc_fx_asin(int32_t x, uint32_t *sat)
{
    x = unit_clamp(x, sat);
    return rmc_fx_atan2(x, cofactor(x));
}
