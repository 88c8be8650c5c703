/* What every PTM datapath kernel shares: rounding and overflow codes, the frame
 * arguments, event counting, and the wire operations (requantise and fit).
 *
 * A datapath is chosen and sized at build time by -D options that kernels/_build.py
 * derives from a DatapathConfig through its architecture module (rtl_model.arch):
 *   ARCH_HEADER     the architecture's header (arch_mmx.h, ...), included by ptm_datapath.h
 *   PTM_RGB         1 for RGB PTMs (three polynomials, no colour multiply)
 *   EV_<STAGE>, EV_LEN  overflow event counters
 *   widths, fraction bits, *_ROUND and *_OVF of each wire (the architecture's kernel_defines)
 * Frame constants (weights, shift, bias constant) arrive per launch as three
 * long8 arguments (FRAME_ARGS below).
 *
 * Overflow events: built with -DCOUNT_EVENTS=1, each work-item counts its
 * texel's events privately (EVENT), the work-group adds them in local memory
 * and one work-item adds the group's total to the global counters. Without
 * it EVENT expands to nothing: the image path pays nothing for counting.
 *
 * clamp(), min() and max() are avoided: PoCL does not inline or vectorise
 * them, which measured 5x slower than the ternary CLAMP below.
 *
 * Shifts: OpenCL takes a shift count modulo the width, so every count here
 * is kept in 0..62 by the config validation; rq_shift handles s <= 0.
 */
#pragma OPENCL FP_CONTRACT OFF
#ifdef cl_khr_fp64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif

/* Mode codes: rtl_model.arch._base.ROUND_CODE and OVERFLOW_CODE give the host the same numbers. */
#define TRN 0
#define TRN_ZERO 1
#define RND 2
#define RND_CONV 3
#define RND_ZERO 4
#define RND_INF 5
#define RND_MIN_INF 6
#define WRAP 0
#define SAT 1
#define SAT_SYM 2

/* Frame constants arrive as three long8 kernel arguments (measured: reading them
 * from a __constant array per work-item ran 4x slower):
 *   fa = W0..W5, K (bias constant), F (weight shift)
 *   fb = bias0..bias5, mmx16's rounding constant, 0
 *   fc = the texel datapath's scale register scale_q0..5, 0, 0
 * A texel's coefficients are read in place, c(k) = p[k * n] (the PTM's planes
 * at this texel): private arrays defeat PoCL's vectoriser (measured 4x
 * slower), and so does gathering them into a uchar8. */
#define COEFS __global const uchar *p, const int n
#define C(k) ((int)p[(k) * n])
#define FRAME_ARGS const long8 fa, const long8 fb, const long8 fc

/* Overflow event counters: EV_<STAGE> (one per stage the architecture counts on the
 * device, named as rtl_model names the stage) and EV_LEN come from the host as -D
 * options, from the architecture's event_stages. */

#if COUNT_EVENTS
#define EVENT(stage, count) (ev[stage] += (count))
#else
#define EVENT(stage, count) ((void)0)
#endif
#define CLAMP(x, lo, hi) ((x) < (lo) ? (lo) : ((x) > (hi) ? (hi) : (x)))

/* x / 2^s rounded by mode; s <= 0 is an exact left shift. Fit x into a
 * bits-wide wire, wrapping or saturating, and count an overflow. Defined for
 * long (rq_shift, fit) and for int (rq_shift32, fit32): 32-bit lanes put 16
 * values in an AVX-512 vector instead of 8 and multiply with vpmulld instead of
 * the slower vpmullq, so the headers use them where the widths allow (the colour
 * stage, COLOR_INT; vlsi's luminance path, LUM_INT). */
#define DEFINE_WIRE_OPS(T, ONE, RQ, FIT)                                                   \
    inline T RQ(T x, int s, int mode) {                                                   \
        if (s <= 0) return x << (-s); /* s and mode are build-time constants */           \
        T q = x >> s; /* arithmetic: floor */                                             \
        T r = x - (q << s);                                                               \
        T halfway = ONE << (s - 1);                                                       \
        T tie = r == halfway;                                                             \
        T up = mode == TRN ? 0 : mode == TRN_ZERO ? (x < 0 && r != 0)                     \
             : mode == RND ? (r >= halfway)                                               \
             : mode == RND_ZERO ? (r > halfway || (tie && x < 0))                         \
             : mode == RND_INF ? (r > halfway || (tie && x >= 0))                         \
             : mode == RND_MIN_INF ? (r > halfway)                                        \
             : (r > halfway || (tie && (q & 1))); /* RND_CONV */                          \
        return q + (up ? (T)1 : (T)0); /* 0/1 from a scalar test, 0/-1 from a vector one */ \
    }                                                                                     \
    /* Branch-free (selects only): PoCL stops vectorising once a kernel has many         \
     * early returns (measured 10x slower for vlsi-texel). */                             \
    inline T FIT(T x, int bits, int is_signed, int ovf, int *ev, int stage) {            \
        /* SAT_SYM: a signed wire saturates to -max..max, its most negative value too */  \
        T lo = is_signed ? -(ONE << (bits - 1)) + (ovf == SAT_SYM) : 0;                   \
        T hi = is_signed ? (ONE << (bits - 1)) - 1 : (ONE << bits) - 1;                   \
        T m = x & ((ONE << bits) - 1);                                                    \
        T wrapped = (is_signed && m > hi) ? m - (ONE << bits) : m;                        \
        T sat = x < lo ? lo : (x > hi ? hi : x);                                          \
        T y = ovf == WRAP ? wrapped : sat;                                                \
        EVENT(stage, y != x);                                                             \
        return y;                                                                         \
    }
DEFINE_WIRE_OPS(long, 1L, rq_shift, fit)
DEFINE_WIRE_OPS(int, 1, rq_shift32, fit32)

/* The same rounding shift for TRN and RND as one add and two shifts, ((x + half) >> sr) << sl
 * with sr = max(s, 0), sl = max(-s, 0), half = 2^(sr-1) for RND and 0 for TRN: floor((x +
 * 2^(s-1)) / 2^s) = q + (r >= 2^(s-1)) is RND's round half up. For a shift known only at run
 * time (a frame register) the general form above costs both shifts, the remainder, a compare
 * and a select per lane: vlsi's shifter took 14 instructions per 32 texels and takes 6 this way.
 * PRECONDITION (the caller's, said where it is used): |x| + 2^(s-1) fits T. Other modes: RQ. */
#define DEFINE_ADD_SHIFT(T, ONE, RQ, NAME)                                                 \
    inline T NAME(T x, int s, int mode) {                                                 \
        if (mode != TRN && mode != RND) return RQ(x, s, mode);                            \
        int sr = s > 0 ? s : 0, sl = s < 0 ? -s : 0; /* uniform: hoisted out of the loop */ \
        T halfway = (mode == RND && sr > 0) ? (ONE << (sr - 1)) : (T)0;                   \
        return ((x + halfway) >> sr) << sl;                                               \
    }
DEFINE_ADD_SHIFT(long, 1L, rq_shift, rq_add_shift)
DEFINE_ADD_SHIFT(int, 1, rq_shift32, rq_add_shift32)
#if VECTOR_TEXELS > 1
/* The same operations on 8 lanes, for a header that evaluates several texels per work-item
 * (VECTOR_TEXELS, only in image-only builds, where EVENT is empty). */
DEFINE_WIRE_OPS(long8, (long8)(1L), rq_shift_v8, fit_v8)
DEFINE_WIRE_OPS(int8, (int8)(1), rq_shift32_v8, fit32_v8)
#endif

inline int sat16(int x) { return CLAMP(x, -32768, 32767); }

