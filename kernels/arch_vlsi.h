/* vlsi (docs/datapath.md): six u8 x weight products with PRODUCT_DROP LSBs dropped, their sum
 * minus the bias constant narrowed to ACC_BITS, the luminance wire, the shared colour stage. */
#include "vlsi_colour.h"
typedef long lum_t;    /* the luminance wire as luminance() returns it */
typedef long colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 0

inline long luminance(COEFS, FRAME_ARGS, int *ev) {
    int f = (int)fa.s7;
    long sum = rq_shift((long)C(0) * fa.s0, PRODUCT_DROP, PRODUCT_ROUND) + rq_shift((long)C(1) * fa.s1, PRODUCT_DROP, PRODUCT_ROUND)
             + rq_shift((long)C(2) * fa.s2, PRODUCT_DROP, PRODUCT_ROUND) + rq_shift((long)C(3) * fa.s3, PRODUCT_DROP, PRODUCT_ROUND)
             + rq_shift((long)C(4) * fa.s4, PRODUCT_DROP, PRODUCT_ROUND) + rq_shift((long)C(5) * fa.s5, PRODUCT_DROP, PRODUCT_ROUND);
    long acc = fit(sum - fa.s6, ACC_BITS, 1, ACC_OVF, ev, EV_ACC); /* the exact sum fits s(product bits + 4) */
    /* The shifter: F - drop - lum_frac, a right shift that rounds, or a left shift. */
    return fit(rq_shift(acc, f - PRODUCT_DROP - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}
inline long colour_lum(long lum, int *ev) { return lum; }
#define LUMINANCE_AT(p) luminance((p), n, fa, fb, fc, ev)
