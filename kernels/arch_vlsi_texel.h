/* vlsi-texel (docs/datapath.md): the light arrives per texel (quantised by the host to
 * light_fmt), so term generation, coefficient decode and the products sit in the datapath. */
#include "vlsi_colour.h"
typedef long lum_t;    /* the luminance wire as luminance() returns it */
typedef long colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 1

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

inline long colour_lum(long lum, int *ev) { return lum; }
#define LUMINANCE_AT(p) luminance((p), n, terms, fa, fb, fc, ev)
