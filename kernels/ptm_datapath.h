/* The PTM datapaths of docs/datapath.md in OpenCL C, bit-exact with rtl_model.
 *
 * Shared by every kernel source. A datapath is chosen and sized at build
 * time by -D options that kernels/_build.py derives from a DatapathConfig:
 *   ARCH            ARCH_MMX, ARCH_MMX16, ARCH_VLSI or ARCH_TEXEL
 *   PTM_RGB         1 for RGB PTMs (three polynomials, no colour multiply)
 *   *_ROUND         TRN, TRN_ZERO, RND, RND_CONV;  *_OVF  WRAP, SAT
 *   widths and fraction bits of each wire (see _build.py)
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

#define TRN 0
#define TRN_ZERO 1
#define RND 2
#define RND_CONV 3
#define WRAP 0
#define SAT 1

#define ARCH_MMX 0
#define ARCH_MMX16 1
#define ARCH_VLSI 2
#define ARCH_TEXEL 3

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

/* Overflow event counters, one per stage, as rtl_model names them. */
#define EV_ACC 0
#define EV_LUM16 1
#define EV_LUM8 2
#define EV_LUM 3
#define EV_OUT 4
#define EV_TERMS 5
#define EV_COEFFS 6
#define EV_PRODUCTS 7
#define EV_LEN 8

#if COUNT_EVENTS
#define EVENT(stage, count) (ev[stage] += (count))
#else
#define EVENT(stage, count) ((void)0)
#endif
#define CLAMP(x, lo, hi) ((x) < (lo) ? (lo) : ((x) > (hi) ? (hi) : (x)))

/* x / 2^s rounded by mode; s <= 0 is an exact left shift. Fit x into a
 * bits-wide wire, wrapping or saturating, and count an overflow. Defined for
 * long (rq_shift, fit) and for int (rq_shift32, fit32): AVX2 has no 64-bit
 * arithmetic shift or multiply, so 32-bit wires are used where widths allow
 * (the colour stage, COLOR_INT). */
#define DEFINE_WIRE_OPS(T, ONE, RQ, FIT)                                                   \
    inline T RQ(T x, int s, int mode) {                                                   \
        if (s <= 0) return x << (-s); /* s and mode are build-time constants */           \
        T q = x >> s; /* arithmetic: floor */                                             \
        T r = x - (q << s);                                                               \
        T halfway = ONE << (s - 1);                                                       \
        T up = mode == TRN ? 0 : mode == TRN_ZERO ? (x < 0 && r != 0)                     \
             : mode == RND ? (r >= halfway) : (r > halfway || (r == halfway && (q & 1)));   \
        return q + up;                                                                    \
    }                                                                                     \
    /* Branch-free (selects only): PoCL stops vectorising once a kernel has many         \
     * early returns (measured 10x slower for vlsi-texel). */                             \
    inline T FIT(T x, int bits, int is_signed, int ovf, int *ev, int stage) {            \
        T lo = is_signed ? -(ONE << (bits - 1)) : 0;                                      \
        T hi = is_signed ? (ONE << (bits - 1)) - 1 : (ONE << bits) - 1;                   \
        T m = x & ((ONE << bits) - 1);                                                    \
        T wrapped = (is_signed && m > hi) ? m - (ONE << bits) : m;                        \
        T sat = x < lo ? lo : (x > hi ? hi : x);                                          \
        T y = ovf == SAT ? sat : wrapped;                                                 \
        EVENT(stage, y != x);                                                             \
        return y;                                                                         \
    }
DEFINE_WIRE_OPS(long, 1L, rq_shift, fit)
DEFINE_WIRE_OPS(int, 1, rq_shift32, fit32)

inline int sat16(int x) { return CLAMP(x, -32768, 32767); }

#if ARCH == ARCH_MMX
/* PMADDWD / PADDD / PSUBD / PSRAD / PACKSSDW / PACKUSWB on one texel: L as u8. */
inline int luminance(COEFS, FRAME_ARGS, int *ev) {
    int acc = C(0) * (int)fa.s0 + C(1) * (int)fa.s1 + C(2) * (int)fa.s2 + C(3) * (int)fa.s3
            + C(4) * (int)fa.s4 + C(5) * (int)fa.s5;      /* exact: below 2^26 */
    int lum_acc = as_int(as_uint(acc) - as_uint((int)fa.s6));       /* PSUBD wraps */
    int lum32 = lum_acc >> (int)fa.s7;
#if COUNT_EVENTS
    int lum16 = sat16(lum32);
    EVENT(EV_LUM16, lum16 != lum32);
    int lum8 = CLAMP(lum16, 0, 255);
    EVENT(EV_LUM8, lum8 != lum16);
    return lum8;
#else
    return CLAMP(lum32, 0, 255); /* PACKSSDW then PACKUSWB: the same value in one clamp */
#endif
}
#elif ARCH == ARCH_MMX16
/* PSUBW bias, PSLLW 7: the centred coefficient times 128 as an s16 lane. */
#define MMX16_LANE(cb, b) ((int)(short)(ushort)(((uint)(ushort)((int)(cb) - (int)(b))) << 7))
/* PSUBW, PSLLW 7, PMULHW, then PADDSW in MMX register order, PSRAW. */
inline int luminance(COEFS, FRAME_ARGS, int *ev) {
    int t0 = (MMX16_LANE(C(0), fb.s0) * (int)fa.s0) >> 16, t1 = (MMX16_LANE(C(1), fb.s1) * (int)fa.s1) >> 16;
    int t2 = (MMX16_LANE(C(2), fb.s2) * (int)fa.s2) >> 16, t3 = (MMX16_LANE(C(3), fb.s3) * (int)fa.s3) >> 16;
    int t4 = (MMX16_LANE(C(4), fb.s4) * (int)fa.s4) >> 16, t5 = (MMX16_LANE(C(5), fb.s5) * (int)fa.s5) >> 16;
    int a0 = sat16(t0 + t4), a1 = sat16(t1 + t5);
    int b0 = sat16(a0 + t2), b1 = sat16(a1 + t3);
    int s = sat16(b0 + b1);
    int acc = sat16(s + (int)fb.s6);
    EVENT(EV_ACC, (a0 != t0 + t4) + (a1 != t1 + t5) + (b0 != a0 + t2) + (b1 != a1 + t3) + (s != b0 + b1)
                  + (acc != s + (int)fb.s6));
    int lum16 = acc >> ((int)fa.s7 - 9);
    int lum8 = CLAMP(lum16, 0, 255);
    EVENT(EV_LUM8, lum8 != lum16);
    return lum8;
}
#elif ARCH == ARCH_VLSI
inline long luminance(COEFS, FRAME_ARGS, int *ev) {
    int f = (int)fa.s7;
    long sum = rq_shift((long)C(0) * fa.s0, PRODUCT_DROP, PRODUCT_ROUND) + rq_shift((long)C(1) * fa.s1, PRODUCT_DROP, PRODUCT_ROUND)
             + rq_shift((long)C(2) * fa.s2, PRODUCT_DROP, PRODUCT_ROUND) + rq_shift((long)C(3) * fa.s3, PRODUCT_DROP, PRODUCT_ROUND)
             + rq_shift((long)C(4) * fa.s4, PRODUCT_DROP, PRODUCT_ROUND) + rq_shift((long)C(5) * fa.s5, PRODUCT_DROP, PRODUCT_ROUND);
    long acc = fit(sum - fa.s6, ACC_BITS, 1, ACC_OVF, ev, EV_ACC);
    return fit(rq_shift(acc, f - PRODUCT_DROP - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}
#elif ARCH == ARCH_TEXEL
typedef long tw;
typedef long8 tw8;
#define RQ rq_shift
#define FIT fit
inline long product_wire(long a, long t, int *ev) {
    return fit(rq_shift(a * t, COEF_FRAC + TERM_FRAC - PROD_FRAC, PRODUCT_ROUND), PROD_BITS, 1, SAT, ev, EV_PRODUCTS);
}

/* (c - bias) x scale_q requantised to the coefficient wire, times the term, requantised to the product wire. */
inline tw texel_product(int cb, long bias, long scale_q, tw term, int *ev) {
    tw a = FIT(RQ(((tw)cb - (tw)bias) * (tw)scale_q, SCALE_FRAC - COEF_FRAC, COEF_ROUND), COEF_BITS, 1, SAT, ev,
               EV_COEFFS);
    return product_wire(a, term, ev);
}

inline long luminance(COEFS, tw8 t, FRAME_ARGS, int *ev) {
    tw sum = texel_product(C(0), fb.s0, fc.s0, (tw)t.s0, ev) + texel_product(C(1), fb.s1, fc.s1, (tw)t.s1, ev)
           + texel_product(C(2), fb.s2, fc.s2, (tw)t.s2, ev) + texel_product(C(3), fb.s3, fc.s3, (tw)t.s3, ev)
           + texel_product(C(4), fb.s4, fc.s4, (tw)t.s4, ev) + texel_product(C(5), fb.s5, fc.s5, (tw)t.s5, ev);
    tw acc = FIT(sum, ACC_BITS, 1, ACC_OVF, ev, EV_ACC);
    return FIT(RQ(acc, PROD_FRAC - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}

/* lu^2, lv^2, lu*lv, lu, lv, 1 from the quantised light, each requantised to the term wire. */
inline tw term_wire(tw x, int frac, int *ev) {
    return FIT(RQ(x, frac - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
}

inline tw8 texel_terms(long lq_l, long vq_l, int *ev) {
    tw lq = (tw)lq_l, vq = (tw)vq_l;
    tw8 t = (tw8)(0);
    t.s0 = term_wire(lq * lq, 2 * LIGHT_FRAC, ev);
    t.s1 = term_wire(vq * vq, 2 * LIGHT_FRAC, ev);
    t.s2 = term_wire(lq * vq, 2 * LIGHT_FRAC, ev);
    t.s3 = term_wire(lq, LIGHT_FRAC, ev);
    t.s4 = term_wire(vq, LIGHT_FRAC, ev);
    t.s5 = (tw)1 << TERM_FRAC;
    return t;
}
#endif

#if ARCH == ARCH_MMX || ARCH == ARCH_MMX16
/* PMULLW + PSRLW 8 + PACKUSWB: exact below 2^16, never saturates; 16-bit lanes as in MMX. */
inline uchar colour(int lum8, uchar r, int *ev) { return (uchar)(((ushort)r * (ushort)lum8) >> 8); }
inline uchar channel_out(int lum8, int *ev) { return (uchar)lum8; }
#else
/* The colour product and its /255 in 32 bits when they fit (COLOR_INT, set by the host):
 * a division by the constant 255 << LUM_FRAC then compiles to a vector multiply, where
 * a 64-bit division runs scalar (measured 12x slower for vlsi-texel). */
#if COLOR_INT
typedef int cw;
#define CRQ rq_shift32
#define CFIT fit32
#else
typedef long cw;
#define CRQ rq_shift
#define CFIT fit
#endif
inline uchar colour(long lum, uchar r, int *ev) {
    cw p = (cw)r * (cw)lum;
#if COLOR_DIV255
    const cw d = (cw)255 << LUM_FRAC;
    cw q = p / d, rem = p - q * d;
#if COLOR_ROUND == RND
    q += (2 * rem >= d);
#elif COLOR_ROUND == RND_CONV
    q += (2 * rem > d || (2 * rem == d && (q & 1)));
#endif
    EVENT(EV_OUT, q > 255);
    q = q > 255 ? 255 : q;
    return (uchar)q;
#else
    return (uchar)CFIT(CRQ(p, LUM_FRAC + 8, COLOR_ROUND), 8, 0, SAT, ev, EV_OUT);
#endif
}
inline uchar channel_out(long lum, int *ev) {
    return (uchar)fit(rq_shift(lum, LUM_FRAC, COLOR_ROUND), 8, 0, SAT, ev, EV_OUT);
}
#endif

/* The luminance wire of the texel whose planes start at p, for the datapath built. Expects
 * the kernel's n, fa, fb, fc, ev (and, for the texel datapath, terms) in scope. */
#if ARCH == ARCH_TEXEL
#define LUMINANCE_AT(p) luminance((p), n, terms, fa, fb, fc, ev)
#else
#define LUMINANCE_AT(p) luminance((p), n, fa, fb, fc, ev)
#endif
