/* The current runtime against main's at 8d007a2 (host/c/fx_runtime_ref.c): every function must return the same
 * integers and count the same saturations, over random and edge inputs at every shift count the generator can
 * emit. Except the functions rewritten on purpose, whose results may differ by what their stated accuracies
 * allow (fx_runtime_check compares them with libm), and which must saturate alike: atan2 (and acos, asin
 * through it; 8 CORDIC steps and a division instead of 31 steps), each within 1e-7 rad, so 2e-7 rad = 107 LSB
 * of Q29 apart; sincos (a table and a short series instead of Taylor to t^13), each within 4e-9, so 9 LSB of Q30.
 * Prints one JSON object; exit status 1 on any difference. Usage: fx_runtime_same [n] */
#include <stdio.h>
#include <stdlib.h>
#include "rmc_fx_runtime.h"
#include "fx_runtime_ref.h"

static uint64_t st = 0x2545F4914F6CDD1Du;
static uint64_t rnd(void) { st ^= st << 13; st ^= st >> 7; st ^= st << 17; return st; }
static const int32_t EDGES[] = {INT32_MIN, INT32_MIN + 1, INT32_MIN + 2, -0x40000001, -0x40000000, -0x3FFFFFFF,
                                -65537, -65536, -65535, -2, -1, 0, 1, 2, 65535, 65536, 65537, 0x3FFFFFFF,
                                0x40000000, 0x40000001, INT32_MAX - 1, INT32_MAX};
#define N_EDGES (sizeof EDGES / sizeof EDGES[0])
static int32_t any(void)
{
    uint64_t r = rnd();
    switch (r & 3u) {
    case 0: return EDGES[(r >> 8) % N_EDGES];
    case 1: return (int32_t)((r >> 16) & 0x3FFFFu) - 0x20000;      /* small */
    case 2: return (int32_t)(uint32_t)(r >> 32) >> (int)((r >> 4) % 31u);  /* spread magnitudes */
    default: return (int32_t)(uint32_t)(r >> 32);
    }
}
static int64_t any64(void)
{
    uint64_t r = rnd();
    int64_t v = (int64_t)(r >> 2) >> (int)((r & 3u) * 20u);       /* |v| < 2^62 */
    return (r & 2u) ? -v : v;
}

static long diffs = 0, checks = 0;
#define ANGLE_APART 107  /* LSB of Q29: two results each within 1e-7 rad */
#define TRIG_APART 9     /* LSB of Q30: two results each within 4e-9 */
static void same(const char *what, int64_t got, int64_t want, uint32_t sg, uint32_t sw, long k)
{
    ++checks;
    if (got != want || sg != sw) {
        if (diffs < 10) fprintf(stderr, "%s differs at %ld: %lld vs %lld (sat %u vs %u)\n", what, k,
                                (long long)got, (long long)want, sg, sw);
        ++diffs;
    }
}

static void near(const char *what, int64_t got, int64_t want, uint32_t sg, uint32_t sw, long k, int64_t apart)
{
    int64_t d = got - want;
    ++checks;
    if (d > apart || d < -apart || sg != sw) {
        if (diffs < 10) fprintf(stderr, "%s too far apart at %ld: %lld vs %lld (sat %u vs %u)\n", what, k,
                                (long long)got, (long long)want, sg, sw);
        ++diffs;
    }
}

/* NEW and REF each count into their own zeroed counter */
#define CHECK(what, NEW, REF) do { int64_t got_, want_; g = w = 0u; got_ = (NEW); want_ = (REF); \
                                   same(what, got_, want_, g, w, k); } while (0)
#define CHECK_NEAR(what, NEW, REF, APART) do { int64_t got_, want_; g = w = 0u; got_ = (NEW); want_ = (REF); \
                                               near(what, got_, want_, g, w, k, APART); } while (0)

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 100000, k;
    for (k = 0; k < n; ++k) {
        int32_t a = any(), b = any(), s1, c1, s2, c2;
        int64_t x = any64();
        uint32_t g = 0u, w = 0u;
        unsigned s = (unsigned)(k % 64), t = (unsigned)(k % 32);
        int d = (int)(k % 95) - 63;                                 /* -63..31 */
        int da = (int)(k % 32), db = (int)((k / 32) % 63) - 31;     /* operand alignments */
        int ds = (int)(k % 94) - 31;                                /* -31..62 */
        CHECK("mul", rmc_fx_mul(a, b, s, &g), ref_mul(a, b, s, &w));
        CHECK("mul64", rmc_fx_mul64(a, b), (int64_t)a * b);
        CHECK("add", rmc_fx_add(a, da, b, db, s, &g), ref_add(a, da, b, db, s, &w));
        CHECK("sub", rmc_fx_sub(b, db, a, da, s, &g), ref_sub(b, db, a, da, s, &w));
        CHECK("cvt", rmc_fx_cvt(a, d, &g), ref_cvt(a, d, &w));
        CHECK("div", rmc_fx_div(a, b, ds, &g), ref_div(a, b, ds, &w));
        CHECK("div0", rmc_fx_div(a, 0, ds, &g), ref_div(a, 0, ds, &w));
        CHECK("align", rmc_fx_align(a, d), ref_align(a, d));
        CHECK("rshr64", rmc_fx_rshr64(x, s), ref_rshr64(x, s));
        CHECK("asr64", rmc_fx_asr64(x, s), ref_asr64(x, s));
        CHECK("asr32", rmc_fx_asr32(a, t), ref_asr32(a, t));
        CHECK("sat64", rmc_fx_sat64(x >> (k % 40), &g), ref_sat64(x >> (k % 40), &w));
        CHECK("ceil_int", rmc_fx_ceil_int(a, t), ref_ceil_int(a, t));
        CHECK("bam", rmc_fx_bam(a, d % 32), ref_bam(a, d % 32));
        CHECK("isqrt64", rmc_fx_isqrt64((uint64_t)x * 2u + (uint64_t)(k & 1)), ref_isqrt64((uint64_t)x * 2u + (uint64_t)(k & 1)));
        {   /* perfect squares and their neighbours, where a root algorithm goes wrong first */
            uint64_t r = (uint64_t)(uint32_t)a >> (k % 17), q = r * r;
            CHECK("isqrt64_sq", rmc_fx_isqrt64(q), ref_isqrt64(q));
            CHECK("isqrt64_sq-1", rmc_fx_isqrt64(q - 1u), ref_isqrt64(q - 1u));
            CHECK("isqrt64_sq+2r", rmc_fx_isqrt64(q + 2u * r), ref_isqrt64(q + 2u * r));
            CHECK("isqrt64_top", rmc_fx_isqrt64(~(uint64_t)0 - (uint64_t)(k & 0xFF)), ref_isqrt64(~(uint64_t)0 - (uint64_t)(k & 0xFF)));
        }
        CHECK("sqrt", rmc_fx_sqrt(a, ds % 33, &g), ref_sqrt(a, ds % 33, &w));
        rmc_fx_sincos((uint32_t)a, &s1, &c1);
        ref_sincos((uint32_t)a, &s2, &c2);
        CHECK_NEAR("sin", s1, s2, TRIG_APART);
        CHECK_NEAR("cos", c1, c2, TRIG_APART);
        CHECK_NEAR("atan2", rmc_fx_atan2(a, b), ref_atan2(a, b), ANGLE_APART);
        CHECK_NEAR("acos", rmc_fx_acos(a >> (k & 1), &g), ref_acos(a >> (k & 1), &w), ANGLE_APART);
        CHECK_NEAR("asin", rmc_fx_asin(b >> (k & 1), &g), ref_asin(b >> (k & 1), &w), ANGLE_APART);
    }
    printf("{\"checks\": %ld, \"differences\": %ld}\n", checks, diffs);
    return diffs != 0;
}
