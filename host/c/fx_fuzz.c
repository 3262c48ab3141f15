/* Fuzz of the generated fixed-point step: in-domain, out-of-domain, integer extremes and bad states.
 * Built with -fsanitize=undefined,address -fno-sanitize-recover=all, so any UB or memory error aborts.
 * Checks: OUT_OF_DOMAIN set iff some input or state value is outside the declared domain; safe statuses
 * return xi = kappa = 0; INT32_MIN is never produced; +-INT32_MAX only with SATURATED; the stored state stays
 * in its domain. Usage: fx_fuzz N [seed]; prints one JSON object, exit status 1 on a failed check.
 * -DRMC_FUZZ_FD: the difference-feedforward law (rmc_resolved_fd_fx): its history is fuzzed too (ff_count outside
 * 0..2, extreme d_prev, chains of steps on the state the step wrote), and checked: a safe return with a state
 * sets ff_count = 0 and keeps the rest, a successful one writes a history in its domain, ff_count + 1 up to 2. */
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#ifdef RMC_FUZZ_FD
#include "rmc_resolved_fd_fx.h"
#define API(name) rmc_resolved_fd_fx_##name
#define UP(name) RMC_RESOLVED_FD_FX_##name
#define N_VICTIMS 49u
#else
#include "rmc_resolved_fx.h"
#define API(name) rmc_resolved_fx_##name
#define UP(name) RMC_RESOLVED_FX_##name
#define N_VICTIMS 30u
#endif

static uint64_t st;
static uint64_t rnd(void) { st ^= st << 13; st ^= st >> 7; st ^= st << 17; return st; }

static const int32_t EXTREMES[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX - 1, INT32_MAX};

static int32_t pick(int32_t lo, int32_t hi, int mode)
{
    uint64_t r = rnd();
    int64_t span = (int64_t)hi - lo + 1;
    switch (mode) {
    case 0: return (int32_t)(lo + (int64_t)(r % (uint64_t)span));                       /* in domain */
    case 1: return (int32_t)(uint32_t)(r >> 32);                                          /* any int32 */
    case 2: return EXTREMES[r % 7u];                                                       /* extremes */
    default: {                                                                             /* edges +-1 */
        int64_t v = (r & 1u ? (int64_t)lo : (int64_t)hi) + (int64_t)((r >> 8) % 3u) - 1;
        return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v;
    }
    }
}

static int outside(int32_t v, int32_t lo, int32_t hi) { return v < lo || v > hi; }

/* FNV-1a over every output, status and state word: equal across compilers and flags iff bit-exact */
static uint64_t digest = 0xcbf29ce484222325u;
static void mix(int32_t v)
{
    int i;
    for (i = 0; i < 4; ++i) { digest ^= ((uint32_t)v >> (8 * i)) & 0xFFu; digest *= 0x100000001b3u; }
}

int main(int argc, char **argv)
{
    static const int32_t ETA_LO[9] = UP(ETA_MIN), ETA_HI[9] = UP(ETA_MAX);
    static const int32_t RHO_LO[6] = UP(RHO_D_MIN), RHO_HI[6] = UP(RHO_D_MAX);
    static const int32_t RD_LO[6] = UP(RHO_DOT_D_MIN), RD_HI[6] = UP(RHO_DOT_D_MAX);
    static const int32_t RDD_LO[6] = UP(RHO_DDOT_D_MIN), RDD_HI[6] = UP(RHO_DDOT_D_MAX);
    static const int32_t PSI_LO[1] = UP(PSI_HOLD_MIN), PSI_HI[1] = UP(PSI_HOLD_MAX);
    static const int32_t Q6_LO[1] = UP(Q6_SEED_MIN), Q6_HI[1] = UP(Q6_SEED_MAX);
    static const int32_t K1_LO[1] = UP(K1_MIN), K1_HI[1] = UP(K1_MAX);
#ifdef RMC_FUZZ_FD
    static const int32_t EP_LO[9] = UP(ETA_D_PREV_MIN), EP_HI[9] = UP(ETA_D_PREV_MAX);
    static const int32_t DP_LO[9] = UP(D_PREV_MIN), DP_HI[9] = UP(D_PREV_MAX);
    static const int32_t FF_LO[1] = UP(FF_COUNT_MIN), FF_HI[1] = UP(FF_COUNT_MAX);
    long chained = 0, history_reset = 0;
    API(state) before;
#endif
    long n = argc > 1 ? atol(argv[1]) : 100000, k, bad = 0, ood_steps = 0, in_domain = 0, sat_in_domain = 0;
    long unreachable = 0, bad_state = 0, normal = 0;
    API(input) in;
    API(state) s;
    API(output) out;
    st = argc > 2 ? strtoull(argv[2], NULL, 10) | 1u : 0x2545F4914F6CDD1Du;

    API(init)(&s);
    if (API(step)(NULL, &s, &out) != RMC_STATUS_BAD_STATE) bad++;
    if (API(step)(&in, NULL, &out) != RMC_STATUS_BAD_STATE) bad++;
#ifdef RMC_FUZZ_FD
    s.ff_count = 2;
    if (API(step)(NULL, &s, &out) != RMC_STATUS_BAD_STATE || s.ff_count != 0) bad++;
    s.ff_count = 1;
#endif
    if (API(step)(&in, &s, NULL) != RMC_STATUS_BAD_STATE) bad++;
#ifdef RMC_FUZZ_FD
    bad += s.ff_count != 0;
#endif
    API(init)(NULL);

    for (k = 0; k < n; ++k) {
        int mode = (int)(rnd() % 8u), i, expect_ood = 0, bad_st = 0;
        uint32_t status;
        /* mode 0-4: in domain; 5: any int32 in one random field element; 6: extremes; 7: edges */
        int m = mode <= 4 ? 0 : mode == 5 ? 1 : mode == 6 ? 2 : 3;
        int victim = (int)(rnd() % N_VICTIMS);
#ifdef RMC_FUZZ_FD
        /* a chain: in-domain inputs on the state the last step left (its history, possibly reset) */
        int chain = k > 0 && mode <= 4 && (rnd() % 2u) == 0u;
        if (!chain) API(init)(&s);
        chained += chain;
#else
        const int chain = 0;
        API(init)(&s);
#endif
        for (i = 0; i < 9; ++i) in.eta[i] = pick(ETA_LO[i], ETA_HI[i], victim == i || m >= 2 ? m : 0);
        for (i = 0; i < 6; ++i) in.rho_d[i] = pick(RHO_LO[i], RHO_HI[i], victim == 9 + i || m >= 2 ? m : 0);
        for (i = 0; i < 6; ++i) in.rho_dot_d[i] = pick(RD_LO[i], RD_HI[i], victim == 15 + i || m >= 2 ? m : 0);
        for (i = 0; i < 6; ++i) in.rho_ddot_d[i] = pick(RDD_LO[i], RDD_HI[i], victim == 21 + i || m >= 2 ? m : 0);
        if (!chain) {
            s.psi_hold = pick(PSI_LO[0], PSI_HI[0], victim == 27 || m >= 2 ? m : 0);
            s.q6_seed = pick(Q6_LO[0], Q6_HI[0], victim == 28 || m >= 2 ? m : 0);
            s.k1 = pick(K1_LO[0], K1_HI[0], victim == 29 || m >= 2 ? m : 0);
            for (i = 0; i < 3; ++i) s.branch[i] = (int8_t)((rnd() & 1u) ? 1 : -1);
            if (m >= 2 && (rnd() % 4u) == 0u) s.branch[rnd() % 3u] = (int8_t)(rnd() & 0xFFu);
#ifdef RMC_FUZZ_FD
            for (i = 0; i < 9; ++i) s.eta_d_prev[i] = pick(EP_LO[i], EP_HI[i], victim == 30 + i || m >= 2 ? m : 0);
            for (i = 0; i < 9; ++i) s.d_prev[i] = pick(DP_LO[i], DP_HI[i], victim == 39 + i || m >= 2 ? m : 0);
            s.ff_count = pick(FF_LO[0], FF_HI[0], victim == 48 || m >= 2 ? m : 0);
#endif
        }
        if (mode <= 1 && (rnd() % 4u) == 0u) {  /* a slow, tracking-like sample: speed near the hold threshold */
            in.rho_dot_d[0] = (int32_t)(rnd() % 400000u) - 200000;
            in.rho_dot_d[1] = (int32_t)(rnd() % 400000u) - 200000;
        }
        for (i = 0; i < 9; ++i) expect_ood |= outside(in.eta[i], ETA_LO[i], ETA_HI[i]);
        for (i = 0; i < 6; ++i) expect_ood |= outside(in.rho_d[i], RHO_LO[i], RHO_HI[i]);
        for (i = 0; i < 6; ++i) expect_ood |= outside(in.rho_dot_d[i], RD_LO[i], RD_HI[i]);
        for (i = 0; i < 6; ++i) expect_ood |= outside(in.rho_ddot_d[i], RDD_LO[i], RDD_HI[i]);
        expect_ood |= outside(s.psi_hold, PSI_LO[0], PSI_HI[0]) | outside(s.q6_seed, Q6_LO[0], Q6_HI[0]) |
                      outside(s.k1, K1_LO[0], K1_HI[0]);
#ifdef RMC_FUZZ_FD
        for (i = 0; i < 9; ++i) expect_ood |= outside(s.eta_d_prev[i], EP_LO[i], EP_HI[i]);
        for (i = 0; i < 9; ++i) expect_ood |= outside(s.d_prev[i], DP_LO[i], DP_HI[i]);
        expect_ood |= outside(s.ff_count, FF_LO[0], FF_HI[0]);
        before = s;
#endif
        for (i = 0; i < 3; ++i) bad_st |= s.branch[i] != 1 && s.branch[i] != -1;
        bad_st |= s.k1 <= 0;

        status = API(step)(&in, &s, &out);
        mix((int32_t)status);
        for (i = 0; i < 9; ++i) { mix(out.xi[i]); mix(out.eta_d[i]); }
        for (i = 0; i < 10; ++i) mix(out.kappa[i]);
        mix(s.psi_hold);
        mix(s.q6_seed);
#ifdef RMC_FUZZ_FD
        for (i = 0; i < 9; ++i) { mix(s.eta_d_prev[i]); mix(s.d_prev[i]); }
        mix(s.ff_count);
        if (status & (RMC_STATUS_OUT_OF_DOMAIN | RMC_STATUS_BAD_STATE | RMC_STATUS_UNREACHABLE)) {
            /* safe command: history restarts, everything else kept */
            history_reset++;
            bad += s.ff_count != 0 || s.psi_hold != before.psi_hold || s.q6_seed != before.q6_seed ||
                   s.k1 != before.k1;
            for (i = 0; i < 3; ++i) bad += s.branch[i] != before.branch[i];
            for (i = 0; i < 9; ++i) bad += s.eta_d_prev[i] != before.eta_d_prev[i] || s.d_prev[i] != before.d_prev[i];
        } else {
            for (i = 0; i < 9; ++i) bad += outside(s.eta_d_prev[i], EP_LO[i], EP_HI[i]) + outside(s.d_prev[i], DP_LO[i], DP_HI[i]);
            bad += s.ff_count != (before.ff_count < 2 ? before.ff_count + 1 : 2);
#if UP(ETA_D_FRAC_BITS) == UP(ETA_D_PREV_FRAC_BITS)
            for (i = 0; i < 9; ++i) bad += s.eta_d_prev[i] != out.eta_d[i];  /* eta_d is what is stored */
#endif
        }
#endif

        if (((status & RMC_STATUS_OUT_OF_DOMAIN) != 0u) != (expect_ood != 0)) bad++;
        if (((status & RMC_STATUS_BAD_STATE) != 0u) != (bad_st != 0)) bad++;
        if (status & (RMC_STATUS_OUT_OF_DOMAIN | RMC_STATUS_BAD_STATE | RMC_STATUS_UNREACHABLE)) {
            for (i = 0; i < 9; ++i) bad += out.xi[i] != 0;
            for (i = 0; i < 10; ++i) bad += out.kappa[i] != 0;
        } else {
            if (outside(s.psi_hold, PSI_LO[0], PSI_HI[0]) || outside(s.q6_seed, Q6_LO[0], Q6_HI[0])) bad++;
        }
        for (i = 0; i < 9; ++i) bad += out.xi[i] == INT32_MIN || out.eta_d[i] == INT32_MIN;
        for (i = 0; i < 10; ++i) bad += out.kappa[i] == INT32_MIN;
        if (!(status & RMC_STATUS_SATURATED)) {
            for (i = 0; i < 9; ++i) bad += out.xi[i] == INT32_MAX || out.xi[i] == -INT32_MAX;
            for (i = 0; i < 10; ++i) bad += out.kappa[i] == INT32_MAX || out.kappa[i] == -INT32_MAX;
        }
        ood_steps += (status & RMC_STATUS_OUT_OF_DOMAIN) != 0u;
        bad_state += (status & RMC_STATUS_BAD_STATE) != 0u;
        if (!expect_ood && !bad_st) {
            in_domain++;
            sat_in_domain += (status & RMC_STATUS_SATURATED) != 0u;
            unreachable += (status & RMC_STATUS_UNREACHABLE) != 0u;
            normal += (status & (RMC_STATUS_UNREACHABLE | RMC_STATUS_SATURATED)) == 0u;
        }
    }
#ifdef RMC_FUZZ_FD
    printf("{\"chained\": %ld, \"history_reset\": %ld, ", chained, history_reset);
#else
    printf("{");
#endif
    printf("\"inputs\": %ld, \"failed_checks\": %ld, \"out_of_domain\": %ld, \"bad_state\": %ld, "
           "\"in_domain\": %ld, \"in_domain_unreachable\": %ld, \"in_domain_saturated\": %ld, "
           "\"in_domain_normal\": %ld, \"digest\": \"%016llx\"}\n", n, bad, ood_steps, bad_state, in_domain,
           unreachable, sat_in_domain, normal, (unsigned long long)digest);
    return bad != 0;
}
