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
