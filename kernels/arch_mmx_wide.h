/* mmx-wide (docs/datapath.md): L kept as s16; PMAXSW 0, PSLLW 1, then per channel
 * PMULHUW(R x 257, 2L), PAVGW with 0 and PACKUSWB: RND(R L / 255) up to 2^-16. */
#include "mmx_pmaddwd.h"
typedef int lum_t;    /* the luminance wire as luminance() returns it */
typedef uint colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 0

inline int luminance(COEFS, FRAME_ARGS, int *ev) { return mmx_lum16(p, n, fa, fb, fc, ev); }
/* PMAXSW with 0 and PSLLW 1, once per texel: 2L in 0..65534. */
inline uint colour_lum(int lum16, int *ev) {
    EVENT(EV_LUM_POS, lum16 < 0);
    return (uint)(lum16 < 0 ? 0 : lum16) << 1;
}
inline uchar colour(uint lum_x2, uchar r, int *ev) {
    uint prod = ((uint)r * 257u * lum_x2) >> 16; /* PMULHUW: the product is below 2^32 */
    uint rounded = (prod + 1u) >> 1;              /* PAVGW with 0 */
    EVENT(EV_OUT, rounded > 255u);
    return (uchar)(rounded > 255u ? 255u : rounded); /* PACKUSWB */
}
inline uchar channel_out(int lum16, int *ev) {
    int out = CLAMP(lum16, 0, 255); /* PACKUSWB */
    EVENT(EV_OUT, out != lum16);
    return (uchar)out;
}
#define LUMINANCE_AT(p) luminance((p), n, fa, fb, fc, ev)
