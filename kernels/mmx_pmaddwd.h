/* The PMADDWD luminance that mmx and mmx-wide share (docs/datapath.md, "mmx"). */

/* PMADDWD / PADDD / PSUBD / PSRAD on one texel: lum32. The six products are exact in int
 * (|acc| < 2^26); PSUBD wraps, and a wrap is counted. */
inline int mmx_lum32(COEFS, FRAME_ARGS, int *ev) {
    /* The weights are s16 registers: written as shorts so that LLVM knows each product is a
     * 16 x 16-bit one and uses vpmaddwd (one uop) rather than vpmulld (two, ten cycles). */
    int acc = C(0) * (int)(short)fa.s0 + C(1) * (int)(short)fa.s1 + C(2) * (int)(short)fa.s2
            + C(3) * (int)(short)fa.s3 + C(4) * (int)(short)fa.s4 + C(5) * (int)(short)fa.s5;
    int lum_acc = as_int(as_uint(acc) - as_uint((int)fa.s6));
    EVENT(EV_LUM_ACC, (long)acc - fa.s6 != (long)lum_acc);
    return lum_acc >> (int)fa.s7;
}

/* ... then PACKSSDW: the s16 luminance. */
inline int mmx_lum16(COEFS, FRAME_ARGS, int *ev) {
    int lum32 = mmx_lum32(p, n, fa, fb, fc, ev);
    int lum16 = sat16(lum32);
    EVENT(EV_LUM16, lum16 != lum32);
    return lum16;
}
