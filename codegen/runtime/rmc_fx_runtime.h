/* rmc fixed-point runtime: integer-only, no libm, only <stdint.h>. This header (inline arithmetic) and the
 * sources the generated step calls (rmc_fx_core.c always; rmc_fx_sqrt.c, rmc_fx_sincos.c, rmc_fx_atan2.c,
 * rmc_fx_limit.c as needed) are copied beside it by rmc codegen, which stamps RMC_FX_RUNTIME_VERSION with a digest
 * of the runtime; the generated step refuses to compile against another version.
 *
 * A value v is an int32_t x with v = x / 2^f; f (the node's fraction bits) is fixed at generation time, so
 * every shift count below is a compile-time constant after inlining. Arithmetic saturates symmetrically to
 * [-INT32_MAX, INT32_MAX] (INT32_MIN is never produced, so negation and abs are safe) and counts each
 * saturation in *sat. No signed shift of a negative value, no signed overflow, no division by zero:
 * right shifts of signed values are written as floor divisions through unsigned arithmetic.
 *
 * Accuracy (tested against a libm reference over the whole input range, see docs/fixed-point.md):
 *   rmc_fx_mul, rmc_fx_cvt, rmc_fx_add:  correctly rounded (<= 0.5 LSB of the result) unless saturated
 *   rmc_fx_div:   truncated toward zero, < 1 LSB of the result
 *   rmc_fx_sqrt:  rounded to nearest, <= 0.5 LSB for shifts s <= 32 (the generator's range)
 *   rmc_fx_sincos: Q30 results, |error| <= 4e-9 for any binary angle
 *   rmc_fx_atan2: Q29 radians in (-pi, pi], |error| <= 1e-7 rad for any (y, x) != (0, 0); atan2(0, 0) = 0
 *   rmc_fx_acos, rmc_fx_asin: Q30 argument, Q29 radians, |error| <= 1e-7 rad; |x| > 1 clamped (counted)
 *   rmc_fx_bam: radians -> binary angle (2^32 per turn), |error| <= 2^-30 turn + 2.4e-10 * |angle|
 * The 32-bit kernels (rmc_fx_*_lo, rmc_fx_*_hi: sin/cos, atan2, acos/asin, sqrt, division) state their formats and
 * bounds in codegen/kernels.py, the one description the generator and the tests read.
 */
#ifndef RMC_FX_RUNTIME_H
#define RMC_FX_RUNTIME_H

#include <stdint.h>

#define RMC_FX_RUNTIME_VERSION 0x00000000u /* stamped by rmc codegen */

#define RMC_FX_MAX INT32_MAX

/* The generated step calls these helpers with constant shift counts: inlined, every shift is a constant and
 * the branches on them fold away. GCC's heuristics give up inlining in a step of several hundred nodes and
 * the out-of-line copies shift by variable amounts, so speed builds force it; -Os builds leave GCC's choice. */
#if defined(__GNUC__) && !defined(__OPTIMIZE_SIZE__) && !defined(RMC_FX_NO_FORCE_INLINE)
#define RMC_FX_INLINE static inline __attribute__((always_inline))
#else
#define RMC_FX_INLINE static inline
#endif
/* the leaf helpers on bit patterns are a few instructions: inlined even at -Os (a call would cost more) */
#if defined(__GNUC__) && !defined(RMC_FX_NO_FORCE_INLINE)
#define RMC_FX_LEAF static inline __attribute__((always_inline))
#else
#define RMC_FX_LEAF static inline
#endif

/* helpers inlined in speed builds and kept as one copy at -Os: the parts of a kernel its tiers share (the tier an
 * argument, its branches folded when inlined) and the clamp of the inputs (one call per element at -Os) */
#if defined(__GNUC__) && defined(__OPTIMIZE_SIZE__) && !defined(__clang__)
#define RMC_FX_SHARED static __attribute__((noinline, noclone, unused))
#else
#define RMC_FX_SHARED RMC_FX_LEAF
#endif

/* Arithmetic is done on the two's-complement bit patterns as uint64_t (wrapping, defined) wherever the exact
 * result is known to fit, and converted back only for values in range: no signed overflow. The conversions back
 * and the floor shifts are written in portable C99 (no implementation-defined shift or conversion); with GCC
 * (and compilers that define __GNUC__) they are the plain conversion and the signed shift, which GCC documents
 * as modulo 2^N and sign-extending: the same integers (the portable build is tested against it, see
 * RMC_FX_PORTABLE_ARITH), and one ASRS where ARMv6-M code of the portable form takes five instructions. */
#if defined(__GNUC__) && !defined(RMC_FX_PORTABLE_ARITH)
#define RMC_FX_GNU_SHIFTS 1
#endif

/* the int64_t whose two's-complement bits are r */
RMC_FX_LEAF int64_t rmc_fx_i64(uint64_t r)
{
#ifdef RMC_FX_GNU_SHIFTS
    return (int64_t)r;
#else
    return (r >> 63) ? -(int64_t)~r - 1 : (int64_t)r;
#endif
}

/* floor(v / 2^s) of the value v with bits u: m is all ones for negative v, and ~(~u >> s) is the floor */
RMC_FX_LEAF uint64_t rmc_fx_asr_bits(uint64_t u, unsigned s)
{
#if defined(RMC_FX_GNU_SHIFTS) && defined(__ARM_ARCH_6M__)
    return (uint64_t)((int64_t)u >> (s >= 63u ? 63u : s));
#elif defined(__ARM_ARCH_6M__) || defined(RMC_FX_PORTABLE_ARITH)
    uint64_t m = (uint64_t)0 - (u >> 63);
    return ((u ^ m) >> (s >= 63u ? 63u : s)) ^ m;
#else
    /* the same floor with the sign bit flipped (v + 2^63 is in [0, 2^64) for every v): fewer instructions
     * where shifted operands are free (Thumb-2, x86) */
    const uint64_t top = (uint64_t)1 << 63;
    if (s >= 63u) s = 63u;
    return ((u ^ top) >> s) - (top >> s);
#endif
}

/* round(v / 2^s), halves up, 1 <= s <= 62: the floor plus bit s-1 of u (the remainder u mod 2^s is at least
 * 2^(s-1) exactly when that bit is set); never overflows */
RMC_FX_LEAF uint64_t rmc_fx_rshr_bits(uint64_t u, unsigned s)
{
    return rmc_fx_asr_bits(u, s) + ((u >> (s - 1u)) & 1u);
}

/* floor(x / 2^s) for 0 <= s; exact for any int64 x */
RMC_FX_INLINE int64_t rmc_fx_asr64(int64_t x, unsigned s)
{
    return rmc_fx_i64(rmc_fx_asr_bits((uint64_t)x, s));
}

/* x / 2^s rounded to nearest (halves up), any x, 1 <= s <= 62; s >= 63 gives 0 (exact for |x| < 2^62, which
 * every caller guarantees) */
RMC_FX_INLINE int64_t rmc_fx_rshr64(int64_t x, unsigned s)
{
    if (s == 0u) return x;
    if (s >= 63u) return 0;
    return rmc_fx_i64(rmc_fx_rshr_bits((uint64_t)x, s));
}

/* floor(x / 2^s) for int32, the same way */
RMC_FX_INLINE int32_t rmc_fx_asr32(int32_t x, unsigned s)
{
#ifdef RMC_FX_GNU_SHIFTS
    return x >> (s >= 31u ? 31u : s);
#else
    uint32_t u = (uint32_t)x, m = 0u - (u >> 31), r;
    r = ((u ^ m) >> (s >= 31u ? 31u : s)) ^ m;
    return (r >> 31) ? -(int32_t)~r - 1 : (int32_t)r;
#endif
}

/* the int32_t whose two's-complement bits are u */
RMC_FX_LEAF int32_t rmc_fx_i32(uint32_t u)
{
#ifdef RMC_FX_GNU_SHIFTS
    return (int32_t)u;
#else
    return (u >> 31) ? -(int32_t)~u - 1 : (int32_t)u;
#endif
}

/* the value with bits r (any int64) saturated to [-INT32_MAX, INT32_MAX], counting: in range exactly when
 * r + INT32_MAX, computed mod 2^64, is at most 2 INT32_MAX */
int32_t rmc_fx_saturate(uint32_t negative, uint32_t *sat);  /* out of line: rare, and small code at each node */

RMC_FX_LEAF int32_t rmc_fx_sat_bits(uint64_t r, uint32_t *sat)
{
    uint32_t lo = (uint32_t)r;
    if (r + UINT64_C(0x7FFFFFFF) > UINT64_C(0xFFFFFFFE)) return rmc_fx_saturate((uint32_t)(r >> 63), sat);
    return rmc_fx_i32(lo);
}

/* saturate to [-INT32_MAX, INT32_MAX], counting */
RMC_FX_INLINE int32_t rmc_fx_sat64(int64_t x, uint32_t *sat)
{
    return rmc_fx_sat_bits((uint64_t)x, sat);
}

/* round(v / 2^s) saturated, v given by its bits u (s = 0: v itself; s >= 63: 0) */
RMC_FX_INLINE int32_t rmc_fx_round_sat(uint64_t u, unsigned s, uint32_t *sat)
{
    if (s == 0u) return rmc_fx_sat_bits(u, sat);
    if (s >= 63u) return 0;
    return rmc_fx_sat_bits(rmc_fx_rshr_bits(u, s), sat);
}

#if defined(__ARM_ARCH_6M__) && defined(__GNUC__) && !defined(RMC_FX_PORTABLE_ARITH)
#define RMC_FX_V6M_ASM 1
/* ARMv6-M: the exact 32x32 -> 64 product in 18 Thumb instructions (GCC makes about 30 of the portable C):
 * a b = ah bh 2^32 + (al bh + ah bl) 2^16 + al bl with al, bl the unsigned low halves and ah, bh the high ones
 * (HIGH: asrs, arithmetic, for the signed product; lsrs for the unsigned one); each partial product is exact in
 * 32 bits and the two middle ones are added, extended the same way, with carry. The same integers as the
 * portable code (the host tests run that; the on-target bit-exact tests and PIL compare the two). */
#define RMC_FX_V6M_PRODUCT(HIGH)                                                                              \
    __asm__(".syntax unified\n\t"                                                                           \
            "uxth %[t1], %[a]\n\t" "uxth %[t2], %[b]\n\t"                                                   \
            HIGH " %[a], %[a], #16\n\t" HIGH " %[b], %[b], #16\n\t"                                         \
            "movs %[lo], %[t1]\n\t" "muls %[lo], %[t2]\n\t"    /* al bl */                                  \
            "muls %[t1], %[b]\n\t" "muls %[t2], %[a]\n\t"      /* al bh, ah bl */                           \
            "movs %[hi], %[a]\n\t" "muls %[hi], %[b]\n\t"      /* ah bh */                                  \
            HIGH " %[a], %[t1], #16\n\t" "lsls %[t1], %[t1], #16\n\t"                                      \
            "adds %[lo], %[lo], %[t1]\n\t" "adcs %[hi], %[a]\n\t"                                          \
            HIGH " %[a], %[t2], #16\n\t" "lsls %[t2], %[t2], #16\n\t"                                      \
            "adds %[lo], %[lo], %[t2]\n\t" "adcs %[hi], %[a]"                                                \
            : [lo] "=&l"(lo), [hi] "=&l"(hi), [t1] "=&l"(t1), [t2] "=&l"(t2), [a] "+l"(a), [b] "+l"(b)        \
            :                                                                                                 \
            : "cc")

/* one copy per file in size builds (RMC_FX_SHARED): each of its callers then costs a call instead of 18 instructions */
RMC_FX_SHARED uint64_t rmc_fx_mul_bits_v6m(int32_t a, int32_t b)
{
    uint32_t lo, hi, t1, t2;
    RMC_FX_V6M_PRODUCT("asrs");
    return ((uint64_t)hi << 32) | lo;
}

RMC_FX_LEAF uint64_t rmc_fx_umul64_v6m(uint32_t a, uint32_t b)
{
    uint32_t lo, hi, t1, t2;
    RMC_FX_V6M_PRODUCT("lsrs");
    return ((uint64_t)hi << 32) | lo;
}
#endif

/* a * b exactly, unsigned. ARMv6-M has no 32x32->64 multiply and GCC calls the generic 64x64 __aeabi_lmul for
 * it; four 16x16->32 products (unsigned: no overflow) give the same integer. */
RMC_FX_LEAF uint64_t rmc_fx_umul64(uint32_t a, uint32_t b)
{
#if defined(RMC_FX_V6M_ASM)
    return rmc_fx_umul64_v6m(a, b);
#elif defined(__ARM_ARCH_6M__) || defined(RMC_FX_PORTABLE_ARITH)
    uint32_t al = a & 0xFFFFu, ah = a >> 16, bl = b & 0xFFFFu, bh = b >> 16;
    uint32_t ll = al * bl, lh = al * bh, hl = ah * bl;
    uint32_t mid = (ll >> 16) + (lh & 0xFFFFu) + (hl & 0xFFFFu);  /* < 3 * 2^16 */
    uint32_t lo = (ll & 0xFFFFu) | (mid << 16);
    uint32_t hi = ah * bh + (lh >> 16) + (hl >> 16) + (mid >> 16);
    return ((uint64_t)hi << 32) | lo;
#else
    return (uint64_t)a * b;
#endif
}


/* bits of a * b, exact: the unsigned product of the two patterns differs from the signed one by 2^32 (b if
 * a < 0, plus a if b < 0), mod 2^64 */
RMC_FX_LEAF uint64_t rmc_fx_mul_bits(int32_t a, int32_t b)
{
#if defined(RMC_FX_V6M_ASM)
    return rmc_fx_mul_bits_v6m(a, b);
#elif defined(__ARM_ARCH_6M__) || defined(RMC_FX_PORTABLE_ARITH)
    uint32_t ua = (uint32_t)a, ub = (uint32_t)b, corr = 0u;
    if (a < 0) corr += ub;
    if (b < 0) corr += ua;
    return rmc_fx_umul64(ua, ub) - ((uint64_t)corr << 32);
#elif defined(__GNUC__) && (defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__))
    /* one SMULL: GCC 12 sometimes builds the product from UMULL and two corrections instead */
    uint32_t lo, hi;
    __asm__("smull %0, %1, %2, %3" : "=r"(lo), "=r"(hi) : "r"(a), "r"(b));
    return ((uint64_t)hi << 32) | lo;
#else
    return (uint64_t)((int64_t)a * (int64_t)b);
#endif
}

/* a * b exactly */
RMC_FX_INLINE int64_t rmc_fx_mul64(int32_t a, int32_t b)
{
    return rmc_fx_i64(rmc_fx_mul_bits(a, b));
}

/* bits of a * 2^d (d >= 0: exact, for d <= 31; d < 0: rounded) */
RMC_FX_INLINE uint64_t rmc_fx_align_bits(int32_t a, int d)
{
    if (d >= 0) return (uint64_t)(int64_t)a << (unsigned)d;
    return (uint64_t)rmc_fx_rshr64((int64_t)a, (unsigned)(-d));
}

/* a * 2^d in 64 bits (d > 0: exact, for d <= 31; d < 0: rounded) */
RMC_FX_INLINE int64_t rmc_fx_align(int32_t a, int d)
{
    return rmc_fx_i64(rmc_fx_align_bits(a, d));
}

/* change of format by d bits, saturating; in 32 bits: a 2^d is in range exactly when |a| <= INT32_MAX >> d,
 * and a right shift by k rounds as floor(a / 2^k) plus bit k-1 of a (never out of range) */
RMC_FX_INLINE int32_t rmc_fx_cvt(int32_t a, int d, uint32_t *sat)
{
    if (d >= 0) {
        const int32_t lim = (int32_t)(RMC_FX_MAX >> (d > 31 ? 31 : d));
        uint32_t u;
        if (a > lim || a < -lim) return rmc_fx_saturate((uint32_t)a >> 31, sat);
        u = (uint32_t)a << (unsigned)d;
        return rmc_fx_i32(u);
    }
    if (d <= -32) return 0;  /* |a| / 2^32 < 1/2, and -1/2 rounds up */
    {   /* floor(a / 2^k + 1/2) = floor((b + 1) / 2) with b = floor(a / 2^(k-1)), and that is b - floor(b / 2):
         * a shift and a subtraction more (one instruction on ARMv7-M), never out of range */
        const int32_t b = rmc_fx_asr32(a, (unsigned)(-d - 1));
        return b - rmc_fx_asr32(b, 1u);
    }
}

/* (a*2^da + b*2^db) / 2^s, rounded once: da, db <= 31 (the exact sum fits: |sum| < 2^63) */
RMC_FX_INLINE int32_t rmc_fx_add(int32_t a, int da, int32_t b, int db, unsigned s, uint32_t *sat)
{
    return rmc_fx_round_sat(rmc_fx_align_bits(a, da) + rmc_fx_align_bits(b, db), s, sat);
}

RMC_FX_INLINE int32_t rmc_fx_sub(int32_t a, int da, int32_t b, int db, unsigned s, uint32_t *sat)
{
    return rmc_fx_round_sat(rmc_fx_align_bits(a, da) - rmc_fx_align_bits(b, db), s, sat);
}

/* a*b / 2^s rounded (32x32 -> 64 product) */
RMC_FX_INLINE int32_t rmc_fx_mul(int32_t a, int32_t b, unsigned s, uint32_t *sat)
{
    /* |a b| <= 2^62, so a b + 2^(s-1) cannot leave int64 and round(a b / 2^s) = floor((a b + 2^(s-1)) / 2^s) */
    if (s == 0u) return rmc_fx_sat_bits(rmc_fx_mul_bits(a, b), sat);
    if (s >= 63u) return 0;
#if defined(RMC_FX_PORTABLE_ARITH) || (defined(__ARM_ARCH_6M__) && !defined(RMC_FX_V6M_ASM))
    if (s >= 17u && s <= 32u) {
        /* a b = hh 2^32 + (lh + hl) 2^16 + ll from 16-bit halves (ah, bh signed: every partial fits 32 bits).
         * The bias 2^(s-1) is 2^(s-17) 2^16 and ll's low half cannot carry past a floor by 2^s, so
         * floor((a b + 2^(s-1)) / 2^s) = hh 2^(32-s) + floor(mid / 2^(s-16)): the same integer, with only the
         * 33-bit middle sum in 64 bits */
        uint32_t al = (uint32_t)a & 0xFFFFu, bl = (uint32_t)b & 0xFFFFu;
        int32_t ah = (int32_t)(((uint32_t)a >> 16) ^ 0x8000u) - 0x8000, bh = (int32_t)(((uint32_t)b >> 16) ^ 0x8000u) - 0x8000;
        int64_t mid = (int64_t)((int32_t)al * bh) + (int64_t)(ah * (int32_t)bl) + (int64_t)((al * bl) >> 16)
                      + ((int64_t)1 << (s - 17u));
        return rmc_fx_sat_bits(((uint64_t)(int64_t)(ah * bh) << (32u - s)) + rmc_fx_asr_bits((uint64_t)mid, s - 16u),
                               sat);
    }
    return rmc_fx_sat_bits(rmc_fx_asr_bits(rmc_fx_mul_bits(a, b) + ((uint64_t)1 << (s - 1u)), s), sat);
#else
    {   /* v = a b + 2^(s-1) + 2^63 is in [0, 2^64) exactly (the offset makes the unsigned order the signed one),
         * and floor(v / 2^s) - 2^(63-s) is the same floor: a logical shift, no sign mask (-1,300 cycles on the
         * M3; on the M0+ with the assembly product 200 cycles per step fewer than the sign mask, with the C
         * product 500 more, so portable ARMv6-M code keeps the form above) */
        uint64_t v = rmc_fx_mul_bits(a, b) + (((uint64_t)1 << 63) | ((uint64_t)1 << (s - 1u)));
        return rmc_fx_sat_bits((v >> s) - ((uint64_t)1 << (63u - s)), sat);
    }
#endif
}

/* round(a b / 2^s) for 1 <= s <= 32 where the generator proved the result fits int32: no saturation check. v holds
 * the bits of a b + 2^(s-1) (|a b| <= 2^62: no overflow); for a negative value they read as it plus 2^64, which the
 * shift makes 2^(64-s), a multiple of 2^32 for s <= 32: the low word of v >> s is the rounded result's */
RMC_FX_INLINE int32_t rmc_fx_mul_fit(int32_t a, int32_t b, unsigned s)
{
    const uint64_t v = rmc_fx_mul_bits(a, b) + ((uint64_t)1 << (s - 1u));
    return rmc_fx_i32((uint32_t)(v >> s));
}

/* a 2^d for 0 <= d <= 30 where the generator has proven |a 2^d| <= INT32_MAX (no check) */
RMC_FX_LEAF int32_t rmc_fx_shl(int32_t a, unsigned d)
{
    return rmc_fx_i32((uint32_t)a << d);
}

/* a + b, a - b where the generator has proven the result within +-INT32_MAX: wrapping uint32 arithmetic gives the
 * exact sum then (no check) */
RMC_FX_LEAF int32_t rmc_fx_add32(int32_t a, int32_t b)
{
    return rmc_fx_i32((uint32_t)a + (uint32_t)b);
}

RMC_FX_LEAF int32_t rmc_fx_sub32(int32_t a, int32_t b)
{
    return rmc_fx_i32((uint32_t)a - (uint32_t)b);
}

/* a + b, a - b saturated to +-INT32_MAX, counting: the wrapped sum overflowed exactly when it has the other sign than
 * both operands (the difference: than a and -b), and then the true sum has a's sign; a wrapped INT32_MIN that did
 * not overflow is the exact sum INT32_MIN (out of the symmetric range: -INT32_MAX) */
RMC_FX_INLINE int32_t rmc_fx_add32s(int32_t a, int32_t b, uint32_t *sat)
{
    const uint32_t r = (uint32_t)a + (uint32_t)b, over = (((uint32_t)a ^ r) & ((uint32_t)b ^ r)) >> 31;
    if (over || r == 0x80000000u) return rmc_fx_saturate(over ? (uint32_t)a >> 31 : 1u, sat);
    return rmc_fx_i32(r);
}

RMC_FX_INLINE int32_t rmc_fx_sub32s(int32_t a, int32_t b, uint32_t *sat)
{
    const uint32_t r = (uint32_t)a - (uint32_t)b, over = (((uint32_t)a ^ (uint32_t)b) & ((uint32_t)a ^ r)) >> 31;
    if (over || r == 0x80000000u) return rmc_fx_saturate(over ? (uint32_t)a >> 31 : 1u, sat);
    return rmc_fx_i32(r);
}

/* round(a b / 2^s) for 32 <= s <= 62 from three 16x16 products, all in 32 bits: with a = ah 2^16 + al,
 * b = bh 2^16 + bl (ah, bh signed, al, bl unsigned, each partial product fits int32),
 * top = ah bh + floor(ah bl / 2^16) + floor(al bh / 2^16) satisfies top <= a b / 2^32 < top + 3 (the two floors and
 * al bl dropped), so top + 1 is within 2 of a b / 2^32: the result is within 2^(33-s) + 1/2 LSB of the exact
 * rounding (2 LSB at s = 32). |top| < 2^30 + 2^16: never saturates. On ARMv6-M the halves are kept opaque so that a
 * constant operand is loaded and multiplied (GCC would expand it into shifts and adds). */
RMC_FX_INLINE int32_t rmc_fx_mul3(int32_t a, int32_t b, unsigned s)
{
    int32_t ah = rmc_fx_asr32(a, 16u), bh = rmc_fx_asr32(b, 16u);
    int32_t al = (int32_t)((uint32_t)a & 0xFFFFu), bl = (int32_t)((uint32_t)b & 0xFFFFu);
    int32_t top;
#if defined(__ARM_ARCH_6M__) && defined(__GNUC__)
    __asm__("" : "+l"(bh), "+l"(bl));
#endif
    top = ah * bh + rmc_fx_asr32(ah * bl, 16u) + rmc_fx_asr32(al * bh, 16u);
    if (s == 32u) return top + 1;
    /* rounded as in rmc_fx_cvt, floor((floor((top + 1) / 2^k) + 1) / 2) with k = s - 33, in one shift: it is
     * floor((top + 1 + 2^k) / 2^(k+1)), and top + 1 + 2^k < 2^31. ARMv6-M keeps the two shifts where 1 + 2^k is
     * no 8-bit immediate (its load would cost more than the shift it saves) */
#if defined(__ARM_ARCH_6M__)
    if ((1u << (s - 33u)) + 1u > 255u) return rmc_fx_asr32(rmc_fx_asr32(top + 1, s - 33u) + 1, 1u);
#endif
    return rmc_fx_asr32(top + (int32_t)(1u + (1u << (s - 33u))), s - 32u);
}

/* *a (0 < *a < 2^(32-s), s = 0 or 1) and *b shifted left together until *a's top bit is bit 31 - s, or with even
 * (s = 0, for square roots) by the even shift that brings *a into [2^30, 2^32); returns the shift. One CLZ where
 * the CPU has it, a binary search on ARMv6-M (and in portable C): the same integers */
RMC_FX_LEAF unsigned rmc_fx_normalise(uint32_t *a, uint32_t *b, unsigned s, int even)
{
#if defined(__GNUC__) && defined(__ARM_FEATURE_CLZ) && !defined(RMC_FX_PORTABLE_ARITH)
    const unsigned k = ((unsigned)__builtin_clz(*a) - s) & (even ? ~1u : ~0u);
    *a <<= k;
    *b <<= k;
    return k;
#else
    unsigned k = 0u;
    if ((*a >> (16u - s)) == 0u) { *a <<= 16; *b <<= 16; k += 16u; }
    if ((*a >> (24u - s)) == 0u) { *a <<= 8; *b <<= 8; k += 8u; }
    if ((*a >> (28u - s)) == 0u) { *a <<= 4; *b <<= 4; k += 4u; }
    if ((*a >> (30u - s)) == 0u) { *a <<= 2; *b <<= 2; k += 2u; }
    if (!even && (*a >> (31u - s)) == 0u) { *a <<= 1; *b <<= 1; k += 1u; }
    return k;
#endif
}

/* *a != 0 shifted left by the even amount that brings it into [2^30, 2^32); returns the shift */
RMC_FX_LEAF unsigned rmc_fx_normalise_even(uint32_t *a)
{
    uint32_t unused = 0u;
    return rmc_fx_normalise(a, &unused, 0u, 1);
}

/* Unsigned top words in 32-bit arithmetic, for the kernels (bounds in codegen/kernels.py). ARMv6-M has no long
 * multiply: these are two or three MULS, the same integers on every target. */

/* the constant k, hidden from the optimiser on ARMv6-M: GCC turns a product by a constant into up to nine shifts
 * and adds there, where a load and a one-cycle MULS is cheaper */
RMC_FX_LEAF uint32_t rmc_fx_opaque(uint32_t k)
{
#if defined(__GNUC__) && defined(__ARM_ARCH_6M__)
    __asm__("" : "+l"(k));
#endif
    return k;
}

/* a b / 2^32 from three 16x16 products (al bl and two floors dropped): in (a b / 2^32 - 3, a b / 2^32] */
RMC_FX_LEAF uint32_t rmc_fx_umulhi(uint32_t a, uint32_t b)
{
    const uint32_t ah = a >> 16, al = a & 0xFFFFu, bh = b >> 16, bl = b & 0xFFFFu;
    return ah * bh + ((ah * bl) >> 16) + ((al * bh) >> 16);
}

/* a b / 2^16 for b <= 2^16 where the result is below 2^32, from two products: in (a b / 2^16 - 1, a b / 2^16] */
RMC_FX_LEAF uint32_t rmc_fx_umulh16(uint32_t a, uint32_t b)
{
    return (a >> 16) * b + (((a & 0xFFFFu) * b) >> 16);
}

uint32_t rmc_fx_udiv_q31(uint64_t n, uint32_t d);  /* floor(n / d) for n < d 2^31, d < 2^31 (ARMv6-M) */

/* a*2^s / b truncated, -31 <= s <= 62; b == 0 saturates to the sign of a (0 for a == 0), counted */
RMC_FX_INLINE int32_t rmc_fx_div(int32_t a, int32_t b, int s, uint32_t *sat)
{
    int64_t n = (int64_t)a, d = (int64_t)b;
    uint64_t un, ud;
    uint32_t q;
    if (b == 0) {
        if (a == 0) return 0;
        ++*sat;
        return a > 0 ? RMC_FX_MAX : -RMC_FX_MAX;
    }
    if (s > 31 && (n >= ((int64_t)1 << (62 - s)) || n <= -((int64_t)1 << (62 - s)))) {
        ++*sat;  /* |a| 2^s >= 2^62 and |b| < 2^31: the quotient does not fit */
        return (a > 0) == (b > 0) ? RMC_FX_MAX : -RMC_FX_MAX;
    }
    if (s >= 0) n = rmc_fx_i64((uint64_t)n << (unsigned)s);         /* |n| 2^s < 2^62 */
    else d = rmc_fx_i64((uint64_t)d << (unsigned)(-s));             /* |d| 2^-s < 2^62 */
    /* truncation toward zero: the quotient of the magnitudes, with the sign of a b */
    un = n < 0 ? (uint64_t)(-n) : (uint64_t)n;
    ud = d < 0 ? (uint64_t)(-d) : (uint64_t)d;
    if ((un >> 31) >= ud) {  /* |quotient| >= 2^31: saturated, as main's sat64(n / d) */
        ++*sat;
        return (a < 0) != (b < 0) ? -RMC_FX_MAX : RMC_FX_MAX;
    }
#if defined(__ARM_ARCH_6M__) || defined(RMC_FX_PORTABLE_ARITH)
    /* no divide instruction: a 31-step shift-subtract division in 32 bits beats the generic 64/64 __divdi3 */
    q = ud < 0x80000000u ? rmc_fx_udiv_q31(un, (uint32_t)ud) : (uint32_t)(un / ud);
#else
    q = (uint32_t)(un / ud);
#endif
    return (a < 0) != (b < 0) ? -(int32_t)q : (int32_t)q;
}

RMC_FX_INLINE int32_t rmc_fx_neg(int32_t a, uint32_t *sat)
{
    if (a < -RMC_FX_MAX) { ++*sat; return RMC_FX_MAX; }
    return -a;
}

RMC_FX_INLINE int32_t rmc_fx_abs(int32_t a, uint32_t *sat)
{
    if (a < -RMC_FX_MAX) { ++*sat; return RMC_FX_MAX; }
    return a < 0 ? -a : a;
}

/* ceil(a / 2^f) as an integer, f >= 0 */
RMC_FX_INLINE int32_t rmc_fx_ceil_int(int32_t a, unsigned f)
{
    return (int32_t)rmc_fx_asr64((int64_t)a + (((int64_t)1 << f) - 1), f);
}

/* clamp to [lo, hi] (lo <= hi), flagging. In range is one unsigned compare: a - lo, wrapped, exceeds hi - lo
 * exactly when a is outside */
RMC_FX_SHARED int32_t rmc_fx_clamp(int32_t a, int32_t lo, int32_t hi, uint32_t *flag)
{
    if ((uint32_t)a - (uint32_t)lo > (uint32_t)hi - (uint32_t)lo) {
        *flag = 1u;
        return a < lo ? lo : hi;
    }
    return a;
}

/* size builds run a generated step's node statements from a byte table (the same runtime calls on the same values:
 * the same integers); speed builds, and instrumented ones, run them as straight-line code. -DRMC_FX_TABLE_STEP=0
 * or =1 chooses either way. */
#ifndef RMC_FX_TABLE_STEP
#if defined(__OPTIMIZE_SIZE__) && !defined(RMC_FX_INSTRUMENT)
#define RMC_FX_TABLE_STEP 1
#else
#define RMC_FX_TABLE_STEP 0
#endif
#endif

/* before a loop over a field's elements: unrolled in speed builds (the bounds become constants), kept at -Os */
#if defined(__GNUC__) && !defined(__clang__) && !defined(__OPTIMIZE_SIZE__)
#define RMC_FX_UNROLLED _Pragma("GCC unroll 16")
#else
#define RMC_FX_UNROLLED
#endif

/* radians at f fraction bits (f <= 31) -> binary angle, 2^32 per turn (wraps, defined: unsigned) */
RMC_FX_INLINE uint32_t rmc_fx_bam(int32_t a, int f)
{
    /* 1367130551 = round(2^33 / (2 pi)) */
    uint64_t p = (uint64_t)rmc_fx_mul64(a, INT32_C(1367130551));
    int n = f + 1;
    if (n >= 0) return (uint32_t)(p >> (unsigned)n);
    return (uint32_t)(p << (unsigned)(-n));
}

/* round(pi 2^f) and round(2 pi 2^f) for 0 <= f <= 28, rounded from pi in Q61 (7244019458077122842) in 32 bits: its
 * top words floor(pi 2^29) and floor(2 pi 2^29) give the same floors, as the rounding bias 2^(60-f) and 2^(59-f) are
 * whole multiples of 2^32 there */
#define RMC_FX_PI_Q29_FLOOR 1686629713u
#define RMC_FX_TWO_PI_Q29_FLOOR 3373259426u
RMC_FX_INLINE int32_t rmc_fx_pi(int f) { return (int32_t)((RMC_FX_PI_Q29_FLOOR + (1u << (28 - f))) >> (29 - f)); }
RMC_FX_INLINE int32_t rmc_fx_two_pi(int f) { return (int32_t)((RMC_FX_TWO_PI_Q29_FLOOR + (1u << (28 - f))) >> (29 - f)); }

/* an angle at fa fraction bits (fa in 24..28, so |a| < 2^31 is at most 21 turns) wrapped to (-pi, pi] by
 * whole turns of the rounded 2 pi, then put at fo bits: the model's a - 2 pi ceil((a - pi) / 2 pi) without its
 * two products. No overflow: a turn is taken off only beyond pi, added only at or below -pi. */
RMC_FX_INLINE int32_t rmc_fx_wrap(int32_t a, int fa, int fo, uint32_t *sat)
{
    const int32_t pi = rmc_fx_pi(fa), turn = rmc_fx_two_pi(fa);
    while (a > pi) a -= turn;
    while (a <= -pi) a += turn;
    return rmc_fx_cvt(a, fo - fa, sat);
}

RMC_FX_INLINE int32_t rmc_fx_min(int32_t a, int32_t b) { return a < b ? a : b; }
RMC_FX_INLINE int32_t rmc_fx_max(int32_t a, int32_t b) { return a > b ? a : b; }

uint32_t rmc_fx_isqrt64(uint64_t n);                         /* floor(sqrt(n)) */
int32_t  rmc_fx_sqrt(int32_t a, int s, uint32_t *sat);       /* sqrt(a * 2^s) rounded; a < 0: 0, counted */
void     rmc_fx_sincos(uint32_t bam, int32_t *s, int32_t *c); /* Q30 */
int32_t  rmc_fx_atan2(int32_t y, int32_t x);                  /* same scale for y and x; Q29 radians */
int32_t  rmc_fx_acos(int32_t x, uint32_t *sat);               /* Q30 -> Q29 radians */
int32_t  rmc_fx_asin(int32_t x, uint32_t *sat);               /* Q30 -> Q29 radians */
/* The 32-bit kernels (codegen/kernels.py states each one's formats and error bound). sincos_lo/_mid/_hi return sin in
 * the low word and cos in the high word, Q30 each: read them with rmc_fx_sin_of and rmc_fx_cos_of. */
uint64_t rmc_fx_sincos_lo(uint32_t bam);
uint64_t rmc_fx_sincos_mid(uint32_t bam);
uint64_t rmc_fx_sincos_hi(uint32_t bam);
RMC_FX_LEAF int32_t rmc_fx_sin_of(uint64_t sc) { return rmc_fx_i32((uint32_t)sc); }
RMC_FX_LEAF int32_t rmc_fx_cos_of(uint64_t sc) { return rmc_fx_i32((uint32_t)(sc >> 32)); }
uint32_t rmc_fx_recip(uint32_t d);                  /* 2^62 / d for d in [2^31, 2^32), rounded down */
int32_t  rmc_fx_atan2_lo(int32_t y, int32_t x);     /* same scale for y and x; Q29 radians */
int32_t  rmc_fx_atan2_hi(int32_t y, int32_t x);
uint32_t rmc_fx_sqrt_unit_lo(uint32_t n);           /* sqrt(n / 2^32) in Q31 for n in [2^30, 2^32) */
uint32_t rmc_fx_sqrt_unit_hi(uint32_t n);
int32_t  rmc_fx_sqrt_lo(int32_t a, int s, uint32_t *sat);   /* sqrt(a * 2^s); a < 0: 0, counted */
int32_t  rmc_fx_sqrt_hi(int32_t a, int s, uint32_t *sat);
int32_t  rmc_fx_acos_lo(int32_t x, uint32_t *sat);  /* Q30 -> Q29 radians; |x| > 1 clamped, counted */
int32_t  rmc_fx_acos_hi(int32_t x, uint32_t *sat);
int32_t  rmc_fx_asin_lo(int32_t x, uint32_t *sat);
int32_t  rmc_fx_asin_hi(int32_t x, uint32_t *sat);
int32_t  rmc_fx_div_lo(int32_t a, int32_t b, int s, uint32_t *sat);  /* a * 2^s / b rounded; b == 0 as rmc_fx_div */
/* the command limit: see rmc_fx_limit.c; returns 1 when it scaled cmd and with */
int      rmc_fx_limit(int32_t *cmd, const int32_t *lim, uint32_t n, int32_t *with, uint32_t n_with);

#endif
