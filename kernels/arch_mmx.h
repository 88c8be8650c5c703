/* mmx (docs/datapath.md): L clamped to a byte by PACKUSWB, then PMULLW and PSRLW 8. */
#include "mmx_pmaddwd.h"
#include "mmx_colour.h"
typedef int lum_t;    /* the luminance wire as luminance() returns it */
typedef int colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 0

inline int luminance(COEFS, FRAME_ARGS, int *ev) {
#if COUNT_EVENTS
    int lum16 = mmx_lum16(p, n, fa, fb, fc, ev);
    int lum8 = CLAMP(lum16, 0, 255); /* PACKUSWB */
    EVENT(EV_LUM8, lum8 != lum16);
    return lum8;
#else
    /* PACKSSDW then PACKUSWB give the same value as one clamp (measured faster than two). */
    return CLAMP(mmx_lum32(p, n, fa, fb, fc, ev), 0, 255);
#endif
}
inline int colour_lum(int lum8, int *ev) { return lum8; }
inline uchar colour(int lum8, uchar r, int *ev) { return mmx_colour(lum8, r); }
inline uchar channel_out(int lum8, int *ev) { return (uchar)lum8; }
#define LUMINANCE_AT(p) luminance((p), n, fa, fb, fc, ev)
