/* The colour stage vlsi and vlsi-texel share: RGB x L, then /255 exactly (or >> 8), rounded
 * and saturated to a byte; for RGB PTMs, L itself rounded to a byte. */

/* The colour product and its /255 in 32 bits when they fit (COLOR_INT, set by the host):
 * a division by the constant 255 << LUM_FRAC then compiles to a vector multiply, where
 * a 64-bit division runs scalar (measured 12x slower for vlsi-texel). */
#if COLOR_INT
typedef int cw;
typedef uint ucw;
#define CRQ rq_shift32
#define CFIT fit32
#else
typedef long cw;
typedef ulong ucw;
#define CRQ rq_shift
#define CFIT fit
#endif
#if COLOR_DIV255 && COLOR_INT && COLOR_ROUND != RND_CONV
/* /255 rounded and saturated with one add, one min, one shift and one 16-bit multiply-high,
 * exact for every product (checked against the model's colour stage in
 * tests/test_kernels_eval.py for LUM_FRAC 0..12 and every mode: every (L, R) pair while L has at
 * most 13 bits, the saturation and tie edges of every R and a random sample above). With
 * d = 255 << LUM_FRAC and p = R L >= 0, the rounded quotient is floor((2p + c) / 2d) for
 * c = d (RND, RND_INF: ties up), d - 1 (RND_ZERO, RND_MIN_INF: ties down) or 0 (TRN, TRN_ZERO);
 * clamping 2p + c to 256 2d - 1 saturates it to 255 (the SAT event); then floor(n / 2d) =
 * floor(y / 255) for y = n >> (LUM_FRAC + 1) <= 65279, and floor(y / 255) = ((y + 1) 257) >> 16
 * there (the + 1 folded into the add before the shift as 2^(LUM_FRAC+1)), a vpmulhuw. The
 * general division below took 13 instructions per 16 lanes, two of them port-5 shuffles; this
 * takes 7. No overflow in 32 bits: COLOR_INT gives p < 2^30 and LUM_FRAC <= 21, so
 * 2p + d + 2^(LUM_FRAC+1) < 2^31 + 2^29 + 2^22. */
#if COLOR_ROUND == RND || COLOR_ROUND == RND_INF
#define DIV255_C (255u << LUM_FRAC)
#elif COLOR_ROUND == RND_ZERO || COLOR_ROUND == RND_MIN_INF
#define DIV255_C ((255u << LUM_FRAC) - 1u)
#else
#define DIV255_C 0u
#endif
#define DIV255_CAP (256u * (510u << LUM_FRAC) - 1u)
inline uchar colour(long lum, uchar r, int *ev) {
    uint n = (uint)r * ((uint)lum << 1) + DIV255_C;
    EVENT(EV_OUT, n > DIV255_CAP);
    n = n > DIV255_CAP ? DIV255_CAP : n;
    ushort z = (ushort)((n + (2u << LUM_FRAC)) >> (LUM_FRAC + 1)); /* y + 1 <= 65280 */
    return (uchar)(((uint)z * 257u) >> 16);
}
#else
inline uchar colour(long lum, uchar r, int *ev) {
    cw p = (cw)r * (cw)lum;
#if COLOR_DIV255
    /* The luminance wire is unsigned (lum_fmt), so p >= 0: dividing it as unsigned lets LLVM
     * divide by the constant with one high multiply and a shift, where the signed division
     * added a sign correction and a second vpmuldq per lane pair (vlsi-lut's LUT loop: 57 -> 51
     * instructions per 8 texels; vlsi's LRGB frame 66-69% -> 73% of its probe at 4096^2, two runs
     * each, this machine). */
    const ucw d = (ucw)255 << LUM_FRAC;
    ucw q = (ucw)p / d, rem = (ucw)p - q * d;
    /* p >= 0: TRN and TRN_ZERO floor; ties (2 rem == d) go up for RND and RND_INF (away from
     * zero is up here), stay for RND_ZERO and RND_MIN_INF, go to even for RND_CONV. */
#if COLOR_ROUND == RND || COLOR_ROUND == RND_INF
    q += (2 * rem >= d);
#elif COLOR_ROUND == RND_ZERO || COLOR_ROUND == RND_MIN_INF
    q += (2 * rem > d);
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
#endif
inline uchar channel_out(long lum, int *ev) {
#if COLOR_INT
    /* L has at most 22 bits here (COLOR_INT: 8 + its bits + 1 <= 31), so its rounding to a byte
     * fits 32-bit lanes: in 64-bit ones vlsi's RGB-PTM loop spent 60 of its 252 instructions per
     * 32 texels widening and narrowing (vpmovzxdq, vpsrlq, vpaddq, vpandq). */
    /* |L| + 2^(LUM_FRAC-1) < 2^22 + 2^21 (RND as an add: rq_add_shift32's precondition). */
    return (uchar)fit32(rq_add_shift32((int)lum, LUM_FRAC, COLOR_ROUND), 8, 0, SAT, ev, EV_OUT);
#else
    return (uchar)fit(rq_add_shift(lum, LUM_FRAC, COLOR_ROUND), 8, 0, SAT, ev, EV_OUT); /* L < 2^48 */
#endif
}
