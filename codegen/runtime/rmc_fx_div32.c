/* rmc fixed-point runtime: division in 32-bit arithmetic by the reciprocal (rmc_fx_recip.c); stated bound:
 * codegen/kernels.py. Integer-only, see rmc_fx_runtime.h. */
#include "rmc_fx_runtime.h"

/* |a| moved into [2^31, 2^32) (a != 0); *k += the left shift */
RMC_FX_LEAF uint32_t normalised(uint32_t a, int *k)
{
    uint32_t unused = 0u;
    *k += (int)rmc_fx_normalise(&a, &unused, 0u, 0);
    return a;
}

/* a 2^s / b rounded to nearest from the normalised quotient: |a|, |b| moved into [2^31, 2^32) give q = |a| / |b|
 * in Q30 (in [2^29, 2^31), below the exact ratio by at most 2^-26.5 relative + 4 LSB), and the quotient is
 * q 2^(s + kb - ka - 30). b == 0 saturates to the sign of a (0 for a == 0); a quotient that rounds to 2^31 or more
 * saturates; both counted. */
int32_t rmc_fx_div_lo(int32_t a, int32_t b, int s, uint32_t *sat)
{
    uint32_t ua = a < 0 ? 0u - (uint32_t)a : (uint32_t)a, ub = b < 0 ? 0u - (uint32_t)b : (uint32_t)b, q;
    uint32_t negative = (a < 0) != (b < 0);
    int ka = 0, kb = 0, p;
    if (ub == 0u) return a == 0 ? 0 : rmc_fx_saturate((uint32_t)a >> 31, sat);
    if (ua == 0u) return 0;
    if ((unsigned)s + 94u > 188u) s = s > 0 ? 94 : -94;  /* the same result (saturated; 0), no overflow below */
    ua = normalised(ua, &ka);
    ub = normalised(ub, &kb);
    q = rmc_fx_umulhi(ua, rmc_fx_recip(ub));
    p = s + kb - ka - 30;  /* quotient = q 2^p */
    if (p > 0) {
        if (p > 1 || (q >> 30)) return rmc_fx_saturate(negative, sat);
        q <<= 1;
    } else if (p < 0) {
        if (p < -31) return 0;  /* q / 2^32 < 1/2 */
        q = (q + (1u << (-p - 1))) >> -p;
        if (q >> 31) return rmc_fx_saturate(negative, sat);
    }
    return negative ? -(int32_t)q : (int32_t)q;
}
