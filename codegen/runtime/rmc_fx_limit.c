/* rmc fixed-point runtime: the command limit. Integer-only, see rmc_fx_runtime.h. */
#include "rmc_fx_runtime.h"

static uint32_t magnitude32(int32_t a)
{
    return a < 0 ? (uint32_t)(-(a + 1)) + 1u : (uint32_t)a;
}

/* the exact product (one copy in size builds) */
RMC_FX_SHARED uint64_t product(uint32_t a, uint32_t b)
{
    return rmc_fx_umul64(a, b);
}

/* x s / 2^31 truncated toward zero, s < 2^31 */
static int32_t scale_toward_zero(int32_t x, uint32_t s)
{
    uint32_t m = (uint32_t)(product(magnitude32(x), s) >> 31);  /* < |x|: fits */
    return x < 0 ? -(int32_t)m : (int32_t)m;
}

/* When some |cmd[i]| > lim[i] (lim[i] > 0): the element j with the largest |cmd[j]| / lim[j] (compared exactly
 * as |cmd[j]| lim[b] > |cmd[b]| lim[j] in 64 bits) sets the factor s = floor(lim[j] 2^31 / |cmd[j]|) < 2^31,
 * and every element of cmd and with[] becomes x s / 2^31 truncated toward zero. Then |cmd[i]| <= lim[i] for every
 * i: |cmd[i]| s / 2^31 <= |cmd[i]| lim[j] / |cmd[j]| <= lim[i]. Returns 1 when it scaled, else 0 (then nothing
 * is changed). */
int rmc_fx_limit(int32_t *cmd, const int32_t *lim, uint32_t n, int32_t *with, uint32_t n_with)
{
    uint32_t i, best = 0u, s;
    for (i = 0u; i < n && magnitude32(cmd[i]) <= (uint32_t)lim[i]; ++i) {
    }
    if (i == n) return 0;  /* within every limit: the common case, 32-bit compares only */
    for (i = 1u; i < n; ++i) {
        if (product(magnitude32(cmd[i]), (uint32_t)lim[best]) > product(magnitude32(cmd[best]), (uint32_t)lim[i])) {
            best = i;
        }
    }
    s = rmc_fx_udiv_q31((uint64_t)(uint32_t)lim[best] << 31, magnitude32(cmd[best]));
    for (i = 0u; i < n; ++i) cmd[i] = scale_toward_zero(cmd[i], s);
    for (i = 0u; i < n_with; ++i) with[i] = scale_toward_zero(with[i], s);
    return 1;
}
