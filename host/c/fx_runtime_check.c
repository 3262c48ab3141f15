/* Host check of the fixed-point runtime against double over each function's whole input range, edges
 * included. Prints one JSON object per function (worst error, count, stated bound) and exits 1 if a bound is
 * exceeded. Test code: uses double and libm, the runtime does not. Usage: fx_runtime_check [n] */
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include "rmc_fx_runtime.h"

__extension__ typedef __int128 i128;

static uint64_t rng_state = 0x9E3779B97F4A7C15u;
static uint64_t next_u64(void)
{
    rng_state ^= rng_state << 13; rng_state ^= rng_state >> 7; rng_state ^= rng_state << 17;
    return rng_state;
}
static const int32_t EDGES[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX - 1, INT32_MAX,
                                0x40000000, -0x40000000, 0x3FFFFFFF, -0x3FFFFFFF, 0x40000001, -0x40000001};
#define N_EDGES ((long)(sizeof EDGES / sizeof EDGES[0]))
static int32_t any_i32(long k)
{
    uint64_t r = next_u64();
    if (k < N_EDGES * N_EDGES) return EDGES[k % N_EDGES];
    if ((r & 7u) == 0u) { int64_t v = (int64_t)EDGES[(r >> 8) % (uint64_t)N_EDGES] + (int64_t)((r >> 20) & 3u) - 1; return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v; }
    if ((r & 7u) == 1u) return (int32_t)((r >> 40) & 0xFFFFFFu) - (1 << 23);      /* small magnitudes */
    return (int32_t)(int64_t)(int32_t)(uint32_t)(r >> 32);
}
static int32_t second_i32(long k)
{
    if (k < N_EDGES * N_EDGES) return EDGES[(k / N_EDGES) % N_EDGES];
    return any_i32(k);
}

static int failed = 0;
static void report(const char *name, double err, const char *unit, long n, double bound)
{
    printf("{\"name\": \"%s\", \"max_err\": %.6g, \"unit\": \"%s\", \"n\": %ld, \"bound\": %.6g}\n",
           name, err, unit, n, bound);
    if (!(err <= bound)) failed = 1;
}

static double wrapd(double a) { return a - 2 * M_PI * ceil((a - M_PI) / (2 * M_PI)); }

/* exact reference: round(x / 2^s) halves up, then symmetric saturation */
static i128 round_shift(i128 x, int s)
{
    i128 q;
    if (s <= 0) return x * ((i128)1 << -s);
    x += (i128)1 << (s - 1);
    q = x / ((i128)1 << s);
    if (q * ((i128)1 << s) > x) q -= 1;  /* floor */
    return q;
}
static i128 sat_ref(i128 v) { return v > INT32_MAX ? INT32_MAX : v < -INT32_MAX ? -INT32_MAX : v; }

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 1000000, k;
    double e;
    uint32_t sat = 0;

    /* mul: every shift 0..62, exact reference, error in LSB */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), b = second_i32(k);
        unsigned s = (unsigned)(k % 63);
        i128 ref = sat_ref(round_shift((i128)a * b, (int)s));
        double d = fabs((double)(rmc_fx_mul(a, b, s, &sat) - ref));
        if (d > e) e = d;
    }
    report("rmc_fx_mul", e, "LSB vs correctly rounded", n, 0);

    /* mul_fit: shifts 1..32 where the rounded product fits (b scaled down so that most do), exact reference */
    {
        long fitting = 0;
        e = 0;
        for (k = 0; k < n; ++k) {
            unsigned s = 1u + (unsigned)(k % 32);
            int32_t a = any_i32(k), b = rmc_fx_asr32(second_i32(k), (unsigned)(k / 32 % 33));
            i128 ref = round_shift((i128)a * b, (int)s);
            if (ref < -INT32_MAX || ref > INT32_MAX) continue;
            ++fitting;
            if (rmc_fx_mul_fit(a, b, s) != ref) e = 1;
        }
        report("rmc_fx_mul_fit", e, "LSB vs correctly rounded", fitting, 0);
    }

    /* add / sub with alignment: exact reference */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), b = second_i32(k);
        int da = (int)(k % 63) - 31, db = (int)((k / 63) % 63) - 31;
        unsigned s = (unsigned)((k / 7) % 40);
        i128 x = da >= 0 ? (i128)a * ((i128)1 << da) : round_shift(a, -da);
        i128 y = db >= 0 ? (i128)b * ((i128)1 << db) : round_shift(b, -db);
        double d1 = fabs((double)(rmc_fx_add(a, da, b, db, s, &sat) - sat_ref(round_shift(x + y, (int)s))));
        double d2 = fabs((double)(rmc_fx_sub(a, da, b, db, s, &sat) - sat_ref(round_shift(x - y, (int)s))));
        if (d1 > e) e = d1;
        if (d2 > e) e = d2;
    }
    report("rmc_fx_add/sub", e, "LSB vs correctly rounded", n, 0);

    /* 32-bit sums: checked ones against the exact saturated sum; unchecked ones where the sum is in range */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), b = second_i32(k);
        i128 sum = (i128)a + b, dif = (i128)a - b;
        double d1 = fabs((double)(rmc_fx_add32s(a, b, &sat) - sat_ref(sum)));
        double d2 = fabs((double)(rmc_fx_sub32s(a, b, &sat) - sat_ref(dif)));
        if (sum >= -INT32_MAX && sum <= INT32_MAX && rmc_fx_add32(a, b) != sum) d1 = 1;
        if (dif >= -INT32_MAX && dif <= INT32_MAX && rmc_fx_sub32(a, b) != dif) d2 = 1;
        if (d1 > e) e = d1;
        if (d2 > e) e = d2;
    }
    report("rmc_fx_add32/sub32", e, "LSB vs exact", n, 0);

    /* unchecked left shift where the result is in range */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k);
        unsigned d = (unsigned)(k % 31);
        i128 ref = (i128)a * ((i128)1 << d);
        if (ref >= -INT32_MAX && ref <= INT32_MAX && rmc_fx_shl(a, d) != ref) e = 1;
    }
    report("rmc_fx_shl", e, "LSB vs exact", n, 0);

    /* 3-MULS product, shifts 32..62: error / (2 at s = 32, else 2^(33-s) + 1/2) */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), b = second_i32(k);
        unsigned s = 32u + (unsigned)(k % 31);
        double exact = (double)((i128)a * b) / ldexp(1.0, (int)s);
        double bound = s == 32u ? 2.0 : ldexp(1.0, 33 - (int)s) + 0.5;
        double d = fabs((double)rmc_fx_mul3(a, b, s) - exact) / bound;
        if (d > e) e = d;
    }
    report("rmc_fx_mul3", e, "of its stated bound", n, 1.0);

    /* 3-MULS product: its one-shift rounding gives the two-shift form's integers (the bound above is of those) */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), b = second_i32(k);
        unsigned s = 33u + (unsigned)(k % 30);
        int64_t ah = a >> 16, bh = b >> 16, al = a & 0xFFFF, bl = b & 0xFFFF;
        int64_t top = ah * bh + ((ah * bl) >> 16) + ((al * bh) >> 16) + 1;
        int64_t two_shifts = ((top >> (s - 33u)) + 1) >> 1;
        if (rmc_fx_mul3(a, b, s) != two_shifts) e = 1;
    }
    report("rmc_fx_mul3 rounding", e, "differences from the two-shift form", n, 0);

    /* clamp, lo <= hi: the value and the flag against two comparisons */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), lo = second_i32(k), hi = any_i32(k), t, ref;
        uint32_t flag = 0u;
        if (lo > hi) { t = lo; lo = hi; hi = t; }
        ref = a < lo ? lo : a > hi ? hi : a;
        if (rmc_fx_clamp(a, lo, hi, &flag) != ref || flag != (uint32_t)(ref != a)) e = 1;
    }
    report("rmc_fx_clamp", e, "differences from two comparisons", n, 0);

    /* cvt */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k);
        int d = (int)(k % 63) - 31;
        i128 ref = sat_ref(round_shift(a, -d));
        double dd = fabs((double)(rmc_fx_cvt(a, d, &sat) - ref));
        if (dd > e) e = dd;
    }
    report("rmc_fx_cvt", e, "LSB vs correctly rounded", n, 0);

    /* div: truncated quotient, b == 0 saturates */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k), b = second_i32(k);
        int s = (int)(k % 94) - 31;
        i128 num = s >= 0 ? (i128)a * ((i128)1 << s) : (i128)a, den = s >= 0 ? (i128)b : (i128)b * ((i128)1 << -s), ref;
        int32_t got = rmc_fx_div(a, b, s, &sat);
        if (b == 0) ref = a > 0 ? INT32_MAX : a < 0 ? -INT32_MAX : 0;
        else ref = sat_ref(num / den);
        if (fabs((double)(got - ref)) > e) e = fabs((double)(got - ref));
    }
    report("rmc_fx_div", e, "LSB vs truncated quotient", n, 0);

    /* sqrt: value error in LSB of the result for shifts -70..32; shifts 33..40 checked for safety and range */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k);
        int s = (int)(k % 111) - 70;
        uint32_t sat1 = 0;
        int32_t got = rmc_fx_sqrt(a, s, &sat1);
        double ref, d;
        if (a < 0) { if (got != 0 || sat1 != 1u) e = 1e9; continue; }
        {   /* saturates iff a*2^s > MAX^2 + MAX, i.e. sqrt >= MAX + 1/2 (exact, not in double) */
            i128 nn = s >= 0 ? (i128)a * ((i128)1 << s) : (i128)a / ((i128)1 << -s);
            int should = nn > (i128)INT32_MAX * INT32_MAX + INT32_MAX;
            if (s <= 32 && (should != (sat1 != 0u) || (should && got != INT32_MAX))) e = 1e9;
            if (should) { if (got != INT32_MAX) e = 1e9; continue; }
        }
        ref = sqrt(s >= 0 ? ldexp((double)a, s) : floor(ldexp((double)a, s)));
        d = fabs(got - ref);
        if (s > 32) d = d > ldexp(1.0, (s - 31) / 2) ? 1e9 : 0;  /* reduced radicand: coarser, still bounded */
        if (d > e) e = d;
    }
    report("rmc_fx_sqrt", e, "LSB", n, 0.5 + 1e-6);

    /* sincos over the whole binary-angle circle: stride plus every octant edge */
    e = 0;
    for (k = 0; k < n + 64; ++k) {
        uint32_t bam = k < 64 ? (uint32_t)((k / 4) * 0x20000000u) + (uint32_t)(k % 4) - 2u
                               : (uint32_t)(next_u64() >> 32);
        double a = ldexp((double)bam, -32) * 2 * M_PI;
        int32_t s30, c30;
        double d1, d2;
        rmc_fx_sincos(bam, &s30, &c30);
        d1 = fabs(ldexp((double)s30, -30) - sin(a));
        d2 = fabs(ldexp((double)c30, -30) - cos(a));
        if (d1 > e) e = d1;
        if (d2 > e) e = d2;
    }
    report("rmc_fx_sincos", e, "absolute", n + 64, 4e-9);

    /* wrap: any int32 at fa = 24..28 bits to (-pi, pi] at fo = 24..29 bits: at most half an LSB (fa) per turn
     * taken (floor((|a| - pi) / 2 pi) + 1 from pi on, codegen/arith.py wrap_turns) and the output's rounding;
     * error in LSB of the coarser format beyond that */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k);
        int fa = 24 + (int)(k % 5), fo = 24 + (int)((k / 5) % 6), fc = fa < fo ? fa : fo;
        uint32_t sat = 0u;
        double v = ldexp((double)a, -fa), m = fabs(v);
        double turns = m < M_PI - 1e-6 ? 0 : floor((m - M_PI) / (2 * M_PI) + 1e-6) + 1;
        double allowed = 0.5 * turns * ldexp(1, -fa) + (fo < fa ? 0.5 * ldexp(1, -fo) : 0);
        double got = ldexp((double)rmc_fx_wrap(a, fa, fo, &sat), -fo);
        double d = ldexp(fabs(wrapd(got - wrapd(v))) - allowed, fc);
        if (sat) d = 1e9;
        if (got <= -M_PI - ldexp(1, -fc) || got > M_PI + ldexp(1, -fc)) d = 1e9;
        if (d > e) e = d;
    }
    report("rmc_fx_wrap", e, "LSB beyond 0.5 LSB per turn taken and the output rounding", n, 1e-6);

    /* bam conversion: radians at f fraction bits, f = 0..31, any int32 */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t a = any_i32(k);
        int f = (int)(k % 32);
        double ang = ldexp((double)a, -f), turns = ang / (2 * M_PI), ref = turns - floor(turns);
        double got = ldexp((double)rmc_fx_bam(a, f), -32), d = fabs(got - ref);
        if (d > 0.5) d = 1 - d;
        d = d * 2 * M_PI - 2.4e-10 * fabs(ang);  /* error beyond the stated scale-dependent part */
        if (d > e) e = d;
    }
    report("rmc_fx_bam", e, "rad beyond 2.4e-10*|angle|", n, 2 * M_PI * ldexp(1, -30));

    /* atan2: any (y, x) incl. INT32_MIN and zeros */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t y = any_i32(k), x = second_i32(k);
        double ref = (x == 0 && y == 0) ? 0 : atan2((double)y, (double)x);
        double d = fabs(wrapd(ldexp((double)rmc_fx_atan2(y, x), -29) - ref));
        if (d > e) e = d;
    }
    report("rmc_fx_atan2", e, "rad", n, 1e-7);

    /* acos / asin over [-1, 1] in Q30 and beyond (clamped) */
    e = 0;
    for (k = 0; k < n; ++k) {
        int32_t x = k < 4096 ? 0x40000000 - (int32_t)k : k < 8192 ? -0x40000000 + (int32_t)(k - 4096) : any_i32(k);
        double xd = ldexp((double)x, -30), d1, d2;
        if (xd > 1) xd = 1;
        if (xd < -1) xd = -1;
        d1 = fabs(ldexp((double)rmc_fx_acos(x, &sat), -29) - acos(xd));
        d2 = fabs(ldexp((double)rmc_fx_asin(x, &sat), -29) - asin(xd));
        if (d1 > e) e = d1;
        if (d2 > e) e = d2;
    }
    report("rmc_fx_acos/asin", e, "rad", n, 1e-7);
    return failed;
}
