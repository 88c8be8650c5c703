/* vlsi (docs/datapath.md): six u8 x weight products with PRODUCT_DROP LSBs dropped, their sum
 * minus the bias constant narrowed to ACC_BITS, the luminance wire, the shared colour stage. */
#include "vlsi_colour.h"
/* The luminance path in 32-bit lanes when this frame's values fit (LUM_INT, chosen by the host
 * per frame from the wire widths and the weight shift: rtl_model.arch.vlsi), else 64-bit. */
#if LUM_INT
typedef int lw;
#define LRQ rq_shift32
#define LRQ_ADD rq_add_shift32
#define LFIT fit32
#else
typedef long lw;
#define LRQ rq_shift
#define LRQ_ADD rq_add_shift
#define LFIT fit
#endif
typedef lw lum_t;    /* the luminance wire as luminance() returns it */
typedef lw colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 0

#if LUM_INT && WEIGHT16
/* s16 weights written as shorts: LLVM then knows each product is 16 x 16 bits (vpmaddwd). */
#define VLSI_WEIGHT(w) ((lw)(short)(w))
#else
#define VLSI_WEIGHT(w) ((lw)(w))
#endif
#define VLSI_PRODUCT(k, w) LRQ((lw)C(k) * VLSI_WEIGHT(w), PRODUCT_DROP, PRODUCT_ROUND)
inline lw luminance(COEFS, FRAME_ARGS, int *ev) {
    int f = (int)fa.s7;
    lw sum = VLSI_PRODUCT(0, fa.s0) + VLSI_PRODUCT(1, fa.s1) + VLSI_PRODUCT(2, fa.s2) + VLSI_PRODUCT(3, fa.s3)
           + VLSI_PRODUCT(4, fa.s4) + VLSI_PRODUCT(5, fa.s5);
    lw acc = LFIT(sum - (lw)fa.s6, ACC_BITS, 1, ACC_OVF, ev, EV_ACC); /* the exact sum fits s(product bits + 4) */
    /* The shifter: F - drop - lum_frac, a right shift that rounds, or a left shift. F is a frame
     * register, so the add-and-shift form. Its precondition: acc fits ACC_BITS, so under LUM_INT
     * (acc_bits <= 30 and s <= 30 there) |acc| + 2^(s-1) < 2^29 + 2^29; in 64-bit lanes
     * (acc_bits + drop + lum_frac <= 62 and F <= 40, the config's validation) < 2^61 + 2^39. */
    return LFIT(LRQ_ADD(acc, f - PRODUCT_DROP - LUM_FRAC, LUM_ROUND), LUM_BITS, 0, LUM_OVF, ev, EV_LUM);
}
inline lw colour_lum(lw lum, int *ev) { return lum; }
#define LUMINANCE_AT(p) luminance((p), n, fa, fb, fc, ev)
