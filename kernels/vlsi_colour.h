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
