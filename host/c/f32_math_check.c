/* Check of the float kernels (rmc_f32_math.h) against double libm: each kernel over n inputs of its range
 * (random, plus the edges and the points near multiples of pi/4), or with "all" every float of the range.
 * Prints one JSON object per kernel (worst error, where, count, stated bound) and exits 1 if a bound or a
 * convention is broken. Test code: uses double and libm.
 * Also rmc_f32_batch(), the same kernels over arrays, compiled for the host and for the Cortex-M targets (with
 * -DRMC_F32_BATCH_ONLY) so both results can be compared bit for bit.
 * Usage: f32_math_check [n | all] */
#include <stdint.h>
#include "rmc_f32_math.h"

enum { K_SINCOS, K_WRAP, K_ATAN2, K_ACOS, K_ASIN, K_ISFINITE, K_FMIN, K_FMAX };

/* kernel k over n inputs (two per input for atan2, fmin, fmax: y then x), out: two per input for sincos */
void rmc_f32_batch(uint32_t k, const float *in, float *out, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++) {
        switch (k) {
        case K_SINCOS: {
            const rmc_f32_pair p = rmc_f32_sincos(in[i]);
            out[2 * i] = p.s;
            out[2 * i + 1] = p.c;
            break;
        }
        case K_WRAP: out[i] = rmc_f32_wrap(in[i]); break;
        case K_ATAN2: out[i] = rmc_f32_atan2(in[2 * i], in[2 * i + 1]); break;
        case K_ACOS: out[i] = rmc_f32_acos(in[i]); break;
        case K_ASIN: out[i] = rmc_f32_asin(in[i]); break;
        case K_ISFINITE: out[i] = rmc_f32_isfinite(in[i]) ? 1.0f : 0.0f; break;
        case K_FMIN: out[i] = rmc_f32_fmin(in[2 * i], in[2 * i + 1]); break;
        case K_FMAX: out[i] = rmc_f32_fmax(in[2 * i], in[2 * i + 1]); break;
        default: out[i] = 0.0f; break;
        }
    }
}

#ifndef RMC_F32_BATCH_ONLY
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

static uint64_t rng_state = 0x9E3779B97F4A7C15u;
static uint64_t next_u64(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return rng_state;
}
static double uniform(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }
static float bits(uint32_t u) { float f; memcpy(&f, &u, 4); return f; }
static uint32_t bits_of(float f) { uint32_t u; memcpy(&u, &f, 4); return u; }
static int signaling(float f) { return isnan(f) && !(bits_of(f) & 0x00400000u); }

/* the k-th input of a kernel over [-range, range]: random, a tenth of them next to a multiple of pi/4 (the
 * reduction and octant edges), a tenth small (log-uniform down to 2^-30) */
static float sample(long k, double range)
{
    uint64_t r = next_u64();
    if (r % 10u == 0u) {
        double m = floor((2 * uniform() - 1) * (range - 1) / (PI / 4));
        float f = (float)(m * PI / 4);
        int step = (int)((r >> 8) % 9u) - 4;
        for (; step > 0; step--) f = nextafterf(f, INFINITY);
        for (; step < 0; step++) f = nextafterf(f, -INFINITY);
        return f;
    }
    if (r % 10u == 1u) {
        double m = ldexp(1.0, -(int)((r >> 8) % 30u)) * (1 + uniform());
        return (float)((r & 0x100000u) ? -m : m) * (float)(range < 1.0 ? range : 1.0);
    }
    (void)k;
    return (float)((2 * uniform() - 1) * range);
}

static int failed = 0, failures_shown = 0;
struct worst { double err; float x, y; long n; };
static void fail(const char *what, float x, float y, double got);
static void note(struct worst *w, double err, float x, float y)
{
    w->n++;
    if (err != err) fail("NaN inside the range", x, y, err);
    if (!(err <= w->err)) { w->err = err; w->x = x; w->y = y; }
}
static void report(const char *name, const struct worst *w, double bound)
{
    printf("{\"name\": \"%s\", \"max_err\": %.6g, \"at\": [%.9g, %.9g], \"n\": %ld, \"bound\": %.6g}\n", name,
           w->err, (double)w->x, (double)w->y, w->n, bound);
    if (!(w->err <= bound)) failed = 1;
}
static void fail(const char *what, float x, float y, double got)
{
    failed = 1;
    if (++failures_shown > 20) return;
    printf("{\"name\": \"convention\", \"failed\": \"%s\", \"at\": [%.9g, %.9g], \"got\": %.9g}\n", what, (double)x,
           (double)y, got);
}

static double circle(double d)  /* |d| as an angle difference */
{
    d = fmod(fabs(d), 2 * PI);
    return d > PI ? 2 * PI - d : d;
}

static void check_sincos(float x, struct worst *w)
{
    const rmc_f32_pair p = rmc_f32_sincos(x);
    double e = fabs((double)p.s - sin((double)x)), ec = fabs((double)p.c - cos((double)x));
    note(w, e > ec ? e : ec, x, 0.0f);
}

static void check_wrap(float x, struct worst *w)
{
    const float r = rmc_f32_wrap(x);
    const double exact = (double)x - 2 * PI * ceil(((double)x - PI) / (2 * PI));
    if (!(r > -RMC_F32_PI_HI && r <= RMC_F32_PI_HI)) fail("wrap outside (-pi, pi]", x, 0.0f, r);
    note(w, circle((double)r - exact), x, 0.0f);  /* either end within an ulp of +-pi */
}

static void check_atan2(float y, float x, struct worst *w)
{
    const float a = rmc_f32_atan2(y, x);
    const double want = atan2((double)y, (double)x);
    if ((a < 0) != (want < 0) || (a == 0 && (bits_of(a) >> 31) != (signbit(want) != 0)))
        fail("atan2 sign", y, x, a);
    note(w, fabs((double)a - want), y, x);
}

static void check_acos(float x, struct worst *w) { note(w, fabs((double)rmc_f32_acos(x) - acos((double)x)), x, 0.0f); }
static void check_asin(float x, struct worst *w) { note(w, fabs((double)rmc_f32_asin(x) - asin((double)x)), x, 0.0f); }

/* every float of [lo, hi] (lo <= 0 <= hi), both signs */
static void all_floats(float hi, void (*check)(float, struct worst *), struct worst *w)
{
    uint32_t u, top = bits_of(hi);
    for (u = 0; u <= top; u++) {
        check(bits(u), w);
        check(bits(u | 0x80000000u), w);
    }
}

static float any_finite(void)
{
    uint64_t r = next_u64();
    int e = (int)((r >> 40) % 80u) - 40;  /* magnitudes 2^-40 .. 2^40 */
    double m = ldexp(1 + uniform(), e);
    if ((r & 63u) == 0u) return (r & 64u) ? -0.0f : 0.0f;
    return (float)((r & 128u) ? -m : m);
}

int main(int argc, char **argv)
{
    const int all = argc > 1 && strcmp(argv[1], "all") == 0;
    const long n = argc > 1 && !all ? atol(argv[1]) : 1000000L;
    const float zeros[] = {0.0f, -0.0f};
    const float specials[] = {0.0f, -0.0f, 1.0f, -1.0f, FLT_MAX, -FLT_MAX, FLT_MIN, 1.4e-45f, INFINITY, -INFINITY,
                              NAN};
    struct worst w;
    long k;
    int i, j;

    memset(&w, 0, sizeof w);
    if (all) all_floats(RMC_F32_TRIG_RANGE, check_sincos, &w);
    else for (k = 0; k < n; k++) check_sincos(sample(k, RMC_F32_TRIG_RANGE), &w);
    report("sincos", &w, RMC_F32_SINCOS_MAX_ERR);

    memset(&w, 0, sizeof w);
    if (all) all_floats(RMC_F32_TRIG_RANGE, check_wrap, &w);
    else for (k = 0; k < n; k++) check_wrap(sample(k, RMC_F32_TRIG_RANGE), &w);
    for (k = -81; k <= 81; k += 2) {  /* around every odd multiple of pi in range */
        float x = (float)((double)k * PI);
        for (i = 0; i < 3; i++) x = nextafterf(x, -INFINITY);
        for (i = 0; i < 7; i++, x = nextafterf(x, INFINITY)) check_wrap(x, &w);
    }
    report("wrap", &w, RMC_F32_WRAP_MAX_ERR);

    memset(&w, 0, sizeof w);
    for (k = 0; k < n; k++) {
        const float x = any_finite();
        uint64_t r = next_u64();
        float y = any_finite();
        if ((r & 7u) == 0u) y = (float)((double)x * tan(PI / 8)) * ((r & 8u) ? -1.0f : 1.0f);  /* octant edges */
        if ((r & 7u) == 1u) y = (r & 8u) ? -x : x;
        check_atan2(y, x, &w);
    }
    for (i = 0; i < 2; i++)
        for (j = 0; j < 2; j++) check_atan2(zeros[i], zeros[j], &w);
    check_atan2(0.0f, -0.0f, &w);
    check_atan2(-0.0f, -0.0f, &w);
    check_atan2(-0.0f, -1.0f, &w);
    check_atan2(0.0f, -1.0f, &w);
    report("atan2", &w, RMC_F32_ATAN2_MAX_ERR);

    memset(&w, 0, sizeof w);
    if (all) all_floats(1.0f, check_acos, &w);
    else for (k = 0; k < n; k++) check_acos(k % 4 == 0 ? (float)(1 - ldexp(uniform(), -(int)(k % 24))) * ((k & 8) ? -1.0f : 1.0f)
                                                       : (float)(2 * uniform() - 1), &w);
    report("acos", &w, RMC_F32_ACOS_MAX_ERR);

    memset(&w, 0, sizeof w);
    if (all) all_floats(1.0f, check_asin, &w);
    else for (k = 0; k < n; k++) check_asin(k % 4 == 0 ? (float)(1 - ldexp(uniform(), -(int)(k % 24))) * ((k & 8) ? -1.0f : 1.0f)
                                                       : (float)(2 * uniform() - 1), &w);
    report("asin", &w, RMC_F32_ASIN_MAX_ERR);

    /* NaN and infinities give NaN; the exact kernels exactly as C99 */
    if (!isnan(rmc_f32_sincos(INFINITY).s) || !isnan(rmc_f32_wrap(-INFINITY)) || !isnan(rmc_f32_wrap(NAN))
        || !isnan(rmc_f32_acos(1.0000001f)) || !isnan(rmc_f32_asin(-2.0f)) || !isnan(rmc_f32_atan2(NAN, 1.0f)))
        fail("NaN or inf in, NaN out", 0.0f, 0.0f, 0.0);
    memset(&w, 0, sizeof w);
    for (k = 0; w.n < n; k++) {
        const float x = k < 121 ? specials[k % 11] : bits((uint32_t)next_u64());
        const float y = k < 121 ? specials[k / 11] : bits((uint32_t)next_u64());
        if (signaling(x) || signaling(y)) continue;  /* never the result of arithmetic; libm's fminf differs */
        if (rmc_f32_isfinite(x) != (isfinite(x) != 0)) fail("isfinite", x, y, 0.0);
        if (bits_of(rmc_f32_fmin(x, y)) != bits_of(fminf(x, y)) && !(x == y) && !(isnan(x) && isnan(y)))
            fail("fmin", x, y, rmc_f32_fmin(x, y));
        if (bits_of(rmc_f32_fmax(x, y)) != bits_of(fmaxf(x, y)) && !(x == y) && !(isnan(x) && isnan(y)))
            fail("fmax", x, y, rmc_f32_fmax(x, y));
        w.n++;
    }
    report("isfinite_fmin_fmax", &w, 0.0);
    return failed;
}
#endif
