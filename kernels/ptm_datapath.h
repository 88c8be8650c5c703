/* The PTM datapaths of docs/datapath.md in OpenCL C, bit-exact with rtl_model.
 *
 * Shared by every kernel source. A datapath is chosen and sized at build
 * time by -D options that kernels/_build.py derives from a DatapathConfig:
 *   ARCH            ARCH_MMX, ARCH_MMX16, ARCH_VLSI or ARCH_TEXEL
 *   PTM_RGB         1 for RGB PTMs (three polynomials, no colour multiply)
 *   *_ROUND         TRN, TRN_ZERO, RND, RND_CONV;  *_OVF  WRAP, SAT
 *   widths and fraction bits of each wire (see _build.py)
 * Frame constants (weights, shift, bias constant) arrive per launch in a
 * __constant long array, laid out by the FP_* indices below.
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

/* Frame-constant layout (a __constant long array). */
#define FP_W 0          /* W0..W5 */
#define FP_K 6          /* bias constant (mmx: with the folded rounding offset; vlsi: in product units) */
#define FP_F 7          /* weight shift F */
#define FP_BIAS 8       /* bias0..bias5 */
#define FP_HALF 14      /* mmx16 rounding constant */
#define FP_SCALE 16     /* texel: scale register scale_q0..5 */
#define FP_LEN 24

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

/* x / 2^s rounded by mode; s <= 0 is an exact left shift. */
inline long rq_shift(long x, int s, int mode) {
    if (s <= 0) return x << (-s);
    long q = x >> s; /* arithmetic: floor */
    if (mode == TRN) return q;
    long r = x - (q << s);
    long halfway = 1L << (s - 1);
    if (mode == TRN_ZERO) return q + ((x < 0 && r != 0) ? 1 : 0);
    if (mode == RND) return q + (r >= halfway ? 1 : 0);
    return q + ((r > halfway || (r == halfway && (q & 1))) ? 1 : 0);
}

/* Fit x into a bits-wide wire, wrapping or saturating; count an overflow. */
inline long fit(long x, int bits, int is_signed, int ovf, __global int *ev, int stage) {
    long lo = is_signed ? -(1L << (bits - 1)) : 0;
    long hi = is_signed ? (1L << (bits - 1)) - 1 : (1L << bits) - 1;
    if (x >= lo && x <= hi) return x;
    atomic_inc(ev + stage);
    if (ovf == SAT) return x < lo ? lo : hi;
    long m = x & ((1L << bits) - 1);
    return (is_signed && m > hi) ? m - (1L << bits) : m;
}

inline int sat16(int x) { return clamp(x, -32768, 32767); }

#if ARCH == ARCH_MMX
/* PMADDWD / PADDD / PSUBD / PSRAD / PACKSSDW / PACKUSWB on one texel: L as u8. */
inline int luminance(const uchar *c, __constant long *fp, __global int *ev) {
    int acc = c[0] * (int)fp[0] + c[1] * (int)fp[1] + c[2] * (int)fp[2] + c[3] * (int)fp[3]
            + c[4] * (int)fp[4] + c[5] * (int)fp[5];               /* exact: below 2^26 */
    int lum_acc = as_int(as_uint(acc) - as_uint((int)fp[FP_K]));   /* PSUBD wraps */
    int lum32 = lum_acc >> (int)fp[FP_F];
    int lum16 = sat16(lum32);
    if (lum16 != lum32) atomic_inc(ev + EV_LUM16);
    int lum8 = clamp(lum16, 0, 255);
    if (lum8 != lum16) atomic_inc(ev + EV_LUM8);
    return lum8;
}
#elif ARCH == ARCH_MMX16
/* PSUBW bias, PSLLW 7, PMULHW, PADDSW in MMX register order, PSRAW. */
inline int luminance(const uchar *c, __constant long *fp, __global int *ev) {
    int t[6];
    for (int k = 0; k < 6; k++) {
        int d = (int)(short)(ushort)(c[k] - (int)fp[FP_BIAS + k]);   /* PSUBW */
        int s = (int)(short)(ushort)(((uint)(ushort)d) << 7);        /* PSLLW 7 */
        t[k] = (s * (int)fp[k]) >> 16;                               /* PMULHW */
    }
    int sat = 0, a0, a1, b0, b1, s, acc;
    a0 = sat16(t[0] + t[4]); sat += a0 != t[0] + t[4];
    a1 = sat16(t[1] + t[5]); sat += a1 != t[1] + t[5];
    b0 = sat16(a0 + t[2]); sat += b0 != a0 + t[2];
    b1 = sat16(a1 + t[3]); sat += b1 != a1 + t[3];
    s = sat16(b0 + b1); sat += s != b0 + b1;
    acc = sat16(s + (int)fp[FP_HALF]); sat += acc != s + (int)fp[FP_HALF];
    if (sat) atomic_add(ev + EV_ACC, sat);
    int lum16 = acc >> ((int)fp[FP_F] - 9);
    int lum8 = clamp(lum16, 0, 255);
    if (lum8 != lum16) atomic_inc(ev + EV_LUM8);
    return lum8;
}
#elif ARCH == ARCH_VLSI
inline long luminance(const uchar *c, __constant long *fp, __global int *ev) {
    int f = (int)fp[FP_F];
    long sum = 0;
    for (int k = 0; k < 6; k++) sum += rq_shift((long)c[k] * fp[k], PRODUCT_DROP, PRODUCT_ROUND);
    long acc = fit(sum - fp[FP_K], ACC_BITS, 1, ACC_OVF, ev, EV_ACC);
    return fit(rq_shift(acc, f - PRODUCT_DROP - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}
#elif ARCH == ARCH_TEXEL
inline long luminance(const uchar *c, const long *terms, __constant long *fp, __global int *ev) {
    long sum = 0;
    for (int k = 0; k < 6; k++) {
        long centred = (long)c[k] - fp[FP_BIAS + k];
        long a = fit(rq_shift(centred * fp[FP_SCALE + k], SCALE_FRAC - COEF_FRAC, COEF_ROUND), COEF_BITS, 1, SAT,
                     ev, EV_COEFFS);
        sum += fit(rq_shift(a * terms[k], COEF_FRAC + TERM_FRAC - PROD_FRAC, PRODUCT_ROUND), PROD_BITS, 1, SAT, ev,
                   EV_PRODUCTS);
    }
    long acc = fit(sum, ACC_BITS, 1, ACC_OVF, ev, EV_ACC);
    return fit(rq_shift(acc, PROD_FRAC - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}

/* lu^2, lv^2, lu*lv, lu, lv, 1 from the quantised light, each requantised to the term wire. */
inline void texel_terms(long lq, long vq, long *t, __global int *ev) {
    t[0] = fit(rq_shift(lq * lq, 2 * LIGHT_FRAC - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
    t[1] = fit(rq_shift(vq * vq, 2 * LIGHT_FRAC - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
    t[2] = fit(rq_shift(lq * vq, 2 * LIGHT_FRAC - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
    t[3] = fit(rq_shift(lq, LIGHT_FRAC - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
    t[4] = fit(rq_shift(vq, LIGHT_FRAC - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
    t[5] = 1L << TERM_FRAC;
}
#endif

#if ARCH == ARCH_MMX || ARCH == ARCH_MMX16
/* PMULLW + PSRLW 8 + PACKUSWB: exact below 2^16, never saturates. */
inline uchar colour(int lum8, uchar r, __global int *ev) { return (uchar)((r * lum8) >> 8); }
inline uchar channel_out(int lum8, __global int *ev) { return (uchar)lum8; }
#else
inline uchar colour(long lum, uchar r, __global int *ev) {
    long p = (long)r * lum;
#if COLOR_DIV255
    long d = 255L << LUM_FRAC;
    long q = p / d, rem = p - q * d;
#if COLOR_ROUND == RND
    q += (2 * rem >= d);
#elif COLOR_ROUND == RND_CONV
    q += (2 * rem > d || (2 * rem == d && (q & 1)));
#endif
    if (q > 255) { atomic_inc(ev + EV_OUT); q = 255; }
    return (uchar)q;
#else
    return (uchar)fit(rq_shift(p, LUM_FRAC + 8, COLOR_ROUND), 8, 0, SAT, ev, EV_OUT);
#endif
}
inline uchar channel_out(long lum, __global int *ev) {
    return (uchar)fit(rq_shift(lum, LUM_FRAC, COLOR_ROUND), 8, 0, SAT, ev, EV_OUT);
}
#endif
