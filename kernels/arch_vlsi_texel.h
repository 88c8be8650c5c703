/* vlsi-texel (docs/datapath.md): the light arrives per texel (quantised by the host to
 * light_fmt), so term generation, coefficient decode and the products sit in the datapath. */
#include "vlsi_colour.h"
typedef long lum_t;    /* the luminance wire as luminance() returns it */
typedef long colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 1

typedef long tw;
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

/* The five light terms arrive as scalars (TEXEL_TERMS), the sixth is 1: a long8 of terms
 * is a vector value the work-item loop vectoriser cannot widen, and the whole kernel
 * then ran scalar (PoCL remark: "instruction return type cannot be vectorized"). */
inline long luminance(COEFS, tw t0, tw t1, tw t2, tw t3, tw t4, FRAME_ARGS, int *ev) {
    tw sum = texel_product(C(0), fb.s0, fc.s0, t0, ev) + texel_product(C(1), fb.s1, fc.s1, t1, ev)
           + texel_product(C(2), fb.s2, fc.s2, t2, ev) + texel_product(C(3), fb.s3, fc.s3, t3, ev)
           + texel_product(C(4), fb.s4, fc.s4, t4, ev) + texel_product(C(5), fb.s5, fc.s5, (tw)1 << TERM_FRAC, ev);
    tw acc = FIT(sum, ACC_BITS, 1, ACC_OVF, ev, EV_ACC);
    return FIT(RQ(acc, PROD_FRAC - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}

/* lu^2, lv^2, lu*lv, lu, lv, 1 from the quantised light, each requantised to the term wire. */
inline tw term_wire(tw x, int frac, int *ev) {
    return FIT(RQ(x, frac - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, ev, EV_TERMS);
}

/* Declares term0..term4 (lu^2, lv^2, lu*lv, lu, lv; the sixth term is the constant 1) from the
 * quantised light, each requantised to the term wire; ev must be in scope. */
#define TEXEL_TERMS(lq_l, vq_l)                                        \
    const tw term_lq = (tw)(lq_l), term_vq = (tw)(vq_l);              \
    const tw term0 = term_wire(term_lq * term_lq, 2 * LIGHT_FRAC, ev); \
    const tw term1 = term_wire(term_vq * term_vq, 2 * LIGHT_FRAC, ev); \
    const tw term2 = term_wire(term_lq * term_vq, 2 * LIGHT_FRAC, ev); \
    const tw term3 = term_wire(term_lq, LIGHT_FRAC, ev);               \
    const tw term4 = term_wire(term_vq, LIGHT_FRAC, ev);

inline long colour_lum(long lum, int *ev) { return lum; }
#define LUMINANCE_AT(p) luminance((p), n, term0, term1, term2, term3, term4, fa, fb, fc, ev)

#if VECTOR_TEXELS == 8
/* The image-only LRGB build (the host passes -DVECTOR_TEXELS=8: rtl_model.arch's
 * image_vector_texels) evaluates 8 texels per work-item in long8 values: the scalar
 * kernel's work-item loop was never vectorised (its luminance was too costly to inline, and
 * inlined by force, SLP packed four products into <4 x i64> values the loop vectoriser does
 * not widen; docs/kernels.md), so the vectors are written here. The same operations as the
 * scalar functions above, lane by lane; the host launches n / 8 work-items, and the last one
 * takes a partial vector through the scalar path. */
typedef long8 tv;
#define RQV rq_shift_v8
#define FITV fit_v8

/* The product of two long8 whose lanes fit int32 (known from their wire formats: LIGHT32 etc.,
 * from the host): written as
 * 32 x 32 -> 64-bit multiplies, vpmuldq, one uop, where a 64 x 64-bit one is vpmullq, three. */
#define MUL32(a, b) (convert_long8(convert_int8(a)) * convert_long8(convert_int8(b)))
#if LIGHT32
#define LIGHT_MUL MUL32
#else
#define LIGHT_MUL(a, b) ((a) * (b))
#endif
#if SCALE32 && BIAS32
#define DECODE_MUL MUL32
#else
#define DECODE_MUL(a, b) ((a) * (b))
#endif
#if COEF32 && TERM32
#define PRODUCT_MUL MUL32
#else
#define PRODUCT_MUL(a, b) ((a) * (b))
#endif

inline tv term_wire_v(tv x, int frac) { return FITV(RQV(x, frac - TERM_FRAC, TERM_ROUND), TERM_BITS, 1, SAT, 0, 0); }

inline tv texel_product_v(tv cb, long bias, long scale_q, tv term) {
    tv a = FITV(RQV(DECODE_MUL(cb - bias, (tv)scale_q), SCALE_FRAC - COEF_FRAC, COEF_ROUND), COEF_BITS, 1, SAT, 0, 0);
    return FITV(RQV(PRODUCT_MUL(a, term), COEF_FRAC + TERM_FRAC - PROD_FRAC, PRODUCT_ROUND), PROD_BITS, 1, SAT, 0, 0);
}

/* Eight consecutive elements, gathered from scalars (LLVM merges them into one vector load or
 * store): PoCL's vload8 and vstore8 are library calls it does not inline. */
#define LOAD8(q) ((q)[0], (q)[1], (q)[2], (q)[3], (q)[4], (q)[5], (q)[6], (q)[7])
#define UCHAR8_AT(q) ((uchar8)LOAD8(q))
#define INT8_AT(q) ((int8)LOAD8(q))
/* Stores are not merged that way (LLVM made eight vpextrb of each vector): a uchar8 with
 * alignment 1 is stored whole, wherever the plane starts. */
typedef uchar8 __attribute__((aligned(1))) uchar8_unaligned;
#define STORE8(q, v) (*(__global uchar8_unaligned *)(q) = (v))
#define PLANE_V(p, k) convert_long8(UCHAR8_AT((p) + (k) * n))
/* The colour stage of vlsi_colour.h on 8 lanes. */
#if COLOR_INT
typedef int8 cwv;
#define CONVERT_CW convert_int8
#define CRQV rq_shift32_v8
#define CFITV fit32_v8
#else
typedef long8 cwv;
#define CONVERT_CW convert_long8
#define CRQV rq_shift_v8
#define CFITV fit_v8
#endif
#if COLOR_DIV255 && COLOR_INT && COLOR_ROUND != RND_CONV
/* vlsi_colour.h's add, min, shift and multiply-high /255 (its derivation and bounds), on 8 lanes. */
inline uchar8 colour_v(tv lum, uchar8 r) {
    uint8 n = convert_uint8(r) * (convert_uint8(lum) << 1) + (uint8)(DIV255_C);
    n = n > (uint8)(DIV255_CAP) ? (uint8)(DIV255_CAP) : n;
    const ushort8 z = convert_ushort8((n + (uint8)(2u << LUM_FRAC)) >> (LUM_FRAC + 1));
    return convert_uchar8((convert_uint8(z) * (uint8)(257u)) >> 16);
}
#else
inline uchar8 colour_v(tv lum, uchar8 r) {
    cwv p = CONVERT_CW(r) * CONVERT_CW(lum);
#if COLOR_DIV255
    const cwv d = (cwv)((cwv)255 << LUM_FRAC);
    cwv q = p / d, rem = p - q * d;
#if COLOR_ROUND == RND || COLOR_ROUND == RND_INF
    q += (2 * rem >= d) ? (cwv)1 : (cwv)0;
#elif COLOR_ROUND == RND_ZERO || COLOR_ROUND == RND_MIN_INF
    q += (2 * rem > d) ? (cwv)1 : (cwv)0;
#elif COLOR_ROUND == RND_CONV
    q += (2 * rem > d || (2 * rem == d && (q & 1) != 0)) ? (cwv)1 : (cwv)0;
#endif
    q = q > 255 ? (cwv)255 : q;
    return convert_uchar8(q);
#else
    return convert_uchar8(CFITV(CRQV(p, LUM_FRAC + 8, COLOR_ROUND), 8, 0, SAT, 0, 0));
#endif
}
#endif

/* Texels i0 .. i0 + 7 (all below n). */
__attribute__((always_inline)) inline void eval_vector(__global const uchar *coef, __global const uchar *rgb, __global const int *light,
                        __global uchar *out, FRAME_ARGS, const int n, const int i0) {
    const tv lq = convert_long8(INT8_AT(light + i0)), vq = convert_long8(INT8_AT(light + n + i0));
    const tv t0 = term_wire_v(LIGHT_MUL(lq, lq), 2 * LIGHT_FRAC), t1 = term_wire_v(LIGHT_MUL(vq, vq), 2 * LIGHT_FRAC);
    const tv t2 = term_wire_v(LIGHT_MUL(lq, vq), 2 * LIGHT_FRAC), t3 = term_wire_v(lq, LIGHT_FRAC);
    const tv t4 = term_wire_v(vq, LIGHT_FRAC);
    __global const uchar *p = coef + i0;
    tv sum = texel_product_v(PLANE_V(p, 0), fb.s0, fc.s0, t0) + texel_product_v(PLANE_V(p, 1), fb.s1, fc.s1, t1)
           + texel_product_v(PLANE_V(p, 2), fb.s2, fc.s2, t2) + texel_product_v(PLANE_V(p, 3), fb.s3, fc.s3, t3)
           + texel_product_v(PLANE_V(p, 4), fb.s4, fc.s4, t4)
           + texel_product_v(PLANE_V(p, 5), fb.s5, fc.s5, (tv)((long)1 << TERM_FRAC));
    tv acc = FITV(sum, ACC_BITS, 1, ACC_OVF, 0, 0);
    tv lum = FITV(RQV(acc, PROD_FRAC - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, 0, 0);
    const uchar8 r = colour_v(lum, UCHAR8_AT(rgb + i0)), g = colour_v(lum, UCHAR8_AT(rgb + n + i0));
    const uchar8 b = colour_v(lum, UCHAR8_AT(rgb + 2 * n + i0));
    STORE8(out + i0, r);
    STORE8(out + n + i0, g);
    STORE8(out + 2 * n + i0, b);
}
#endif
