/* Host check of the runtime kernels (codegen/kernels.py) against libm in double / long double, through their test
 * shims (rmc_kt_table, generated). Test code: uses floating point and libm, the runtime does not.
 *
 *   fx_kernel_check check N NAME ABS REL SLO SHI [NAME ABS REL SLO SHI ...]
 *     N inputs per kernel (the first ones edges, then sweeps and random ones for its family); prints one JSON line
 *     per kernel: the worst error (in the bound's unit), the worst excess over ABS relative to |exact|, the inputs
 *     beyond ABS + REL |exact| (violations, also for wrong saturation counts or a one-sided bound crossed) and the
 *     worst input. SLO..SHI: the shifts s tried (sqrt, div). Exit status 1 if any kernel has a violation.
 *   fx_kernel_check sweep STRIDE NAME ABS REL [...]
 *     one-argument kernels (sincos, acos, asin, recip, sqrt_unit) on every STRIDE-th argument of their whole domain
 *     (STRIDE 1: exhaustive; acos/asin: [-1 - 2^-20, 1 + 2^-20] in Q30), the same output
 *   fx_kernel_check run NAME   < words > words
 *     the kernel on every 3-word input of stdin, its 3-word outputs to stdout (bit-exactness against the target). */
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>

typedef void (*rmc_kt_fn)(const uint32_t *in, uint32_t *out, uint32_t n);
typedef struct { const char *name, *family; rmc_kt_fn fn; } rmc_kt_entry;
extern const rmc_kt_entry rmc_kt_table[];
extern const unsigned rmc_kt_count;

#define CHUNK 4096u
static uint32_t in_w[3 * CHUNK], out_w[3 * CHUNK];

static uint64_t rng = 0x9E3779B97F4A7C15u;
static uint64_t next_u64(void)
{
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return rng;
}
static uint32_t next_u32(void) { return (uint32_t)(next_u64() >> 32); }
static int32_t as_i32(uint32_t u) { return u >> 31 ? -(int32_t)~u - 1 : (int32_t)u; }
/* a random int32 of random magnitude (shifted right by 0..31), either sign */
static uint32_t any_scale(void)
{
    uint32_t r = next_u32() >> (next_u32() % 32u);
    return next_u32() & 1u ? 0u - r : r;
}

enum family { SINCOS, ATAN2, ACOS, ASIN, SQRT, DIV, RECIP, SQRT_UNIT };
static const char *const FAMILIES[] = {"sincos", "atan2", "acos", "asin", "sqrt", "div", "recip", "sqrt_unit"};

typedef struct {
    const char *name, *family;
    enum family f;
    double abs_bound, rel_bound, max_err, max_excess;
    long n, violations;
    int slo, shi;
    uint32_t worst[3];
} result;

static void account(result *r, double err, double exact, const uint32_t *w)
{
    double excess = err - r->abs_bound;
    if (err > r->max_err) { r->max_err = err; memcpy(r->worst, w, sizeof r->worst); }
    if (r->rel_bound > 0 && exact != 0 && excess / fabs(exact) > r->max_excess) r->max_excess = excess / fabs(exact);
    if (!(err <= r->abs_bound + r->rel_bound * fabs(exact) + 1e-12 * fabs(exact))) ++r->violations;
}

static void violation(result *r, const uint32_t *w)
{
    ++r->violations;
    memcpy(r->worst, w, sizeof r->worst);
    r->max_err = 1e9;
}

/* ---------------------------------------------------------------- inputs per family: input k of n */
static const uint32_t SPECIAL[] = {0x80000000u, 0x80000001u, 0xC0000000u, 0xFFFFFFFEu, 0xFFFFFFFFu, 0u, 1u, 2u, 3u,
                                   0x20000000u, 0x3FFFFFFFu, 0x40000000u, 0x40000001u, 0x7FFFFFFEu, 0x7FFFFFFFu};
#define N_SPECIAL (sizeof SPECIAL / sizeof SPECIAL[0])

static void input_sincos(long k, long n, uint32_t *w)
{
    if (k < 128) {           /* where the nearest table step switches (i 2^24 + 2^23), both sides */
        w[0] = (uint32_t)(k / 2) * 0x1000000u + 0x800000u - (uint32_t)(k & 1);
    } else if (k < 256) {    /* around every octant boundary j 2^29 */
        w[0] = (uint32_t)((k - 128) / 16) * 0x20000000u + (uint32_t)((k - 128) % 16) - 8u;
    } else if (k < n / 2) {  /* every (2^32 / (n/2))-th binary angle of the circle, offset within the stride */
        uint64_t stride = ((uint64_t)1 << 32) / (uint64_t)(n / 2 > 1 ? n / 2 : 1);
        w[0] = (uint32_t)((uint64_t)(k - 256) * stride + (uint64_t)(k % 7) * (stride / 7));
    } else {
        w[0] = next_u32();
    }
}

static void input_pair(long k, uint32_t *w)
{
    uint32_t r;
    if (k < (long)(N_SPECIAL * N_SPECIAL)) {
        w[0] = SPECIAL[k % N_SPECIAL];
        w[1] = SPECIAL[k / N_SPECIAL];
        return;
    }
    switch (k % 4) {
    case 0: w[0] = next_u32(); w[1] = next_u32(); break;
    case 1: w[0] = any_scale(); w[1] = any_scale(); break;
    case 2:  /* near the octant diagonal and the pi/8 split (ay/ax = 32/77), and the axes */
        r = next_u32() >> (1u + next_u32() % 31u);
        w[1] = next_u32() & 1u ? 0u - r : r;
        r = (k / 4) % 3 == 0 ? r : (k / 4) % 3 == 1 ? (uint32_t)(((uint64_t)r * 32u) / 77u) : next_u32() % 4u;
        r += next_u32() % 5u;
        w[0] = next_u32() & 1u ? 0u - r : r;
        if (next_u32() & 1u) { uint32_t t = w[0]; w[0] = w[1]; w[1] = t; }
        break;
    default: w[0] = next_u32() % 64u - 32u; w[1] = next_u32() % 64u - 32u; break;
    }
}

static void input_unit(long k, long n, uint32_t *w)
{
    static const int32_t EDGE[] = {0, 1, -1, 0x20000000, 0x1FFFFFFF, 0x20000001, 0x3FFFFFFF, 0x40000000, 0x40000001,
                                   INT32_MAX, -0x20000000, -0x1FFFFFFF, -0x20000001, -0x3FFFFFFF, -0x40000000,
                                   -0x40000001, INT32_MIN, 0x3FFFFFFE, -0x3FFFFFFE, 0x20000002, -0x20000002};
    const long ne = (long)(sizeof EDGE / sizeof EDGE[0]);
    if (k < ne) w[0] = (uint32_t)EDGE[k];
    else if (k < n * 7 / 8) {  /* a sweep of [-1 - 2^-24, 1 + 2^-24] in Q30 */
        int64_t span = ((int64_t)1 << 31) + 128, step = span / (n * 7 / 8 - ne) + 1;
        w[0] = (uint32_t)(int32_t)(-((int64_t)1 << 30) - 64 + (k - ne) * step + (k % 5));
    } else if (k % 2) w[0] = next_u32();
    else w[0] = (uint32_t)(int32_t)((int32_t)(next_u32() % 0x40000u) + (next_u32() & 1u ? 0x3FFE0000 : -0x40020000));
}

static void input_sqrt(long k, const result *r, uint32_t *w)
{
    int span = r->shi - r->slo + 1;
    w[0] = k < 64 ? SPECIAL[k % N_SPECIAL] : k % 8 == 0 ? next_u32() : any_scale() & 0x7FFFFFFFu;
    w[1] = (uint32_t)(r->slo + (int)(next_u32() % (uint32_t)span));
}

static void input_div(long k, const result *r, uint32_t *w)
{
    int span = r->shi - r->slo + 1;
    if (k < (long)(N_SPECIAL * N_SPECIAL)) { w[0] = SPECIAL[k % N_SPECIAL]; w[1] = SPECIAL[k / N_SPECIAL]; }
    else if (k % 3 == 0) { w[0] = next_u32(); w[1] = next_u32(); }
    else { w[0] = any_scale(); w[1] = any_scale(); }
    w[2] = (uint32_t)(r->slo + (int)(next_u32() % (uint32_t)span));
}

static void input_helper(long k, long n, uint32_t lo, uint32_t *w)
{
    uint64_t width = ((uint64_t)1 << 32) - lo;
    if (k < 256) w[0] = lo + (uint32_t)((uint64_t)(k / 2) * (width / 128)) - (uint32_t)(k % 2);
    else if (k < n / 2) w[0] = lo + (uint32_t)((uint64_t)(k - 256) * (width / (uint64_t)(n / 2)));
    else w[0] = lo + (uint32_t)(next_u64() % width);
    if (w[0] < lo) w[0] = lo;
}

static void make_input(result *r, long k, long n, uint32_t *w)
{
    w[0] = w[1] = w[2] = 0u;
    switch (r->f) {
    case SINCOS: input_sincos(k, n, w); break;
    case ATAN2: input_pair(k, w); break;
    case ACOS: case ASIN: input_unit(k, n, w); break;
    case SQRT: input_sqrt(k, r, w); break;
    case DIV: input_div(k, r, w); break;
    case RECIP: input_helper(k, n, 0x80000000u, w); break;
    default: input_helper(k, n, 0x40000000u, w); break;
    }
}

/* ---------------------------------------------------------------- errors per family */
static double q(uint32_t u, int f) { return ldexp((double)as_i32(u), -f); }

static void judge(result *r, const uint32_t *w, const uint32_t *o)
{
    const enum family f = r->f;
    if (f == SINCOS) {
        double a = ldexp((double)w[0], -32) * 2 * M_PI;
        account(r, fabs(q(o[0], 30) - sin(a)), sin(a), w);
        account(r, fabs(q(o[1], 30) - cos(a)), cos(a), w);
    } else if (f == ATAN2) {
        int32_t y = as_i32(w[0]), x = as_i32(w[1]);
        double ref = (x == 0 && y == 0) ? 0.0 : atan2((double)y, (double)x);
        account(r, fabs(q(o[0], 29) - ref), ref, w);
    } else if (f == ACOS || f == ASIN) {
        double x = ldexp((double)as_i32(w[0]), -30), ref;
        uint32_t clamped = fabs(x) > 1.0;
        x = x > 1 ? 1 : x < -1 ? -1 : x;
        ref = f == ACOS ? acos(x) : asin(x);
        if (o[2] != clamped) violation(r, w);
        else account(r, fabs(q(o[0], 29) - ref), ref, w);
    } else if (f == SQRT) {
        int32_t a = as_i32(w[0]), got = as_i32(o[0]);
        long double ref;
        double slack;
        if (a < 0) { if (got != 0 || o[2] != 1u) violation(r, w); return; }
        ref = sqrtl(ldexpl((long double)a, as_i32(w[1])));
        slack = r->abs_bound + r->rel_bound * (double)ref + 0.5;
        if (ref > (long double)INT32_MAX + slack) { if (got != INT32_MAX || o[2] != 1u) violation(r, w); return; }
        if (o[2] != 0u && ref < (long double)INT32_MAX - slack) { violation(r, w); return; }
        if (o[2] == 0u) account(r, (double)fabsl((long double)got - ref), (double)ref, w);
    } else if (f == DIV) {
        int32_t a = as_i32(w[0]), b = as_i32(w[1]), got = as_i32(o[0]);
        long double ref;
        double slack;
        if (b == 0) {
            if (got != (a > 0 ? INT32_MAX : a < 0 ? -INT32_MAX : 0) || o[2] != (a != 0)) violation(r, w);
            return;
        }
        ref = ldexpl((long double)a, as_i32(w[2])) / (long double)b;
        slack = r->abs_bound + r->rel_bound * fabs((double)ref) + 0.5;
        if (fabsl(ref) > (long double)INT32_MAX + slack) {
            if (got != (ref > 0 ? INT32_MAX : -INT32_MAX) || o[2] != 1u) violation(r, w);
            return;
        }
        if (o[2] != 0u && fabsl(ref) < (long double)INT32_MAX - slack) { violation(r, w); return; }
        if (o[2] == 0u) account(r, (double)fabsl((long double)got - ref), (double)ref, w);
    } else {  /* recip, sqrt_unit: unsigned results, never above the exact value */
        double ref = f == RECIP ? ldexp(1.0, 62) / (double)w[0] : sqrt(ldexp((double)w[0], 32)) / 2;
        if ((double)o[0] > ref + 1e-6) violation(r, w);
        else account(r, ref - (double)o[0], ref, w);
    }
}

static enum family family_of(const char *name)
{
    unsigned i;
    for (i = 0; i < sizeof FAMILIES / sizeof FAMILIES[0]; ++i)
        if (!strcmp(FAMILIES[i], name)) return (enum family)i;
    fprintf(stderr, "no family %s\n", name);
    exit(2);
}

static void print_result(const result *r)
{
    printf("{\"name\": \"%s\", \"family\": \"%s\", \"n\": %ld, \"max_err\": %.6g, \"max_rel_excess\": %.6g, "
           "\"violations\": %ld, \"worst_input\": [%u, %u, %u]}\n", r->name, r->family, r->n, r->max_err,
           r->max_excess, r->violations, r->worst[0], r->worst[1], r->worst[2]);
    fflush(stdout);
}

static const rmc_kt_entry *find(const char *name)
{
    unsigned i;
    for (i = 0; i < rmc_kt_count; ++i)
        if (!strcmp(rmc_kt_table[i].name, name)) return &rmc_kt_table[i];
    fprintf(stderr, "no kernel %s\n", name);
    exit(2);
}

/* a result with no inputs seen yet, for kernel e at the stated absolute and relative bounds */
static result started(const rmc_kt_entry *e, const char *abs_bound, const char *rel_bound)
{
    result r;
    memset(&r, 0, sizeof r);
    r.name = e->name;
    r.family = e->family;
    r.f = family_of(e->family);
    r.abs_bound = atof(abs_bound);
    r.rel_bound = atof(rel_bound);
    return r;
}

static void check(const rmc_kt_entry *e, result *r, long n)
{
    long k = 0;
    while (k < n) {
        uint32_t m = n - k < (long)CHUNK ? (uint32_t)(n - k) : CHUNK, i;
        for (i = 0; i < m; ++i) make_input(r, k + (long)i, n, &in_w[3 * i]);
        e->fn(in_w, out_w, m);
        for (i = 0; i < m; ++i) judge(r, &in_w[3 * i], &out_w[3 * i]);
        k += m;
    }
    r->n = n;
}

/* every stride-th argument of a one-argument kernel's domain */
static int sweep(const rmc_kt_entry *e, result *r, uint64_t stride)
{
    uint64_t lo, hi, x;
    uint32_t m = 0u, i;
    switch (r->f) {
    case SINCOS: lo = 0u; hi = UINT64_C(0xFFFFFFFF); break;
    case ACOS: case ASIN: lo = UINT64_C(0xBFFFFC00); hi = UINT64_C(0x140000400); break;
    case RECIP: lo = UINT64_C(0x80000000); hi = UINT64_C(0xFFFFFFFF); break;
    case SQRT_UNIT: lo = UINT64_C(0x40000000); hi = UINT64_C(0xFFFFFFFF); break;
    default: return 0;
    }
    for (x = lo; x <= hi; x += stride) {
        in_w[3 * m] = (uint32_t)x;  /* acos/asin: the range wraps through 0 as uint32 */
        in_w[3 * m + 1] = in_w[3 * m + 2] = 0u;
        if (++m == CHUNK || x + stride > hi) {
            e->fn(in_w, out_w, m);
            for (i = 0; i < m; ++i) judge(r, &in_w[3 * i], &out_w[3 * i]);
            r->n += (long)m;
            m = 0u;
        }
    }
    return 1;
}

int main(int argc, char **argv)
{
    int failed = 0, a;
    if (argc == 3 && !strcmp(argv[1], "run")) {
        const rmc_kt_entry *e = find(argv[2]);
        size_t m;
        while ((m = fread(in_w, 3 * sizeof(uint32_t), CHUNK, stdin)) > 0) {
            e->fn(in_w, out_w, (uint32_t)m);
            if (fwrite(out_w, 3 * sizeof(uint32_t), m, stdout) != m) return 2;
        }
        return 0;
    }
    if (argc >= 3 && !strcmp(argv[1], "sweep") && (argc - 3) % 3 == 0) {
        for (a = 3; a < argc; a += 3) {
            const rmc_kt_entry *e = find(argv[a]);
            result r = started(e, argv[a + 1], argv[a + 2]);
            if (!sweep(e, &r, (uint64_t)atol(argv[2]))) { fprintf(stderr, "%s takes two arguments\n", e->name); return 2; }
            print_result(&r);
            failed |= r.violations != 0;
        }
        return failed;
    }
    if (argc < 3 || strcmp(argv[1], "check") || (argc - 3) % 5) {
        fprintf(stderr, "usage: fx_kernel_check check N NAME ABS REL SLO SHI ... | sweep STRIDE NAME ABS REL ... | "
                        "run NAME\n");
        return 2;
    }
    for (a = 3; a < argc; a += 5) {
        const rmc_kt_entry *e = find(argv[a]);
        result r = started(e, argv[a + 1], argv[a + 2]);
        r.slo = atoi(argv[a + 3]);
        r.shi = atoi(argv[a + 4]);
        rng = 0x9E3779B97F4A7C15u;
        check(e, &r, atol(argv[2]));
        print_result(&r);
        failed |= r.violations != 0;
    }
    return failed;
}
