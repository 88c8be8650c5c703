/* mmx16 (docs/datapath.md): PSUBW bias, PSLLW 7, PMULHW, PADDSW in MMX register order,
 * PSRAW; then mmx's clamp and colour stage. */
#include "mmx_colour.h"
typedef int lum_t;    /* the luminance wire as luminance() returns it */
typedef int colour_t; /* what colour() multiplies by */
#define TEXEL_LIGHT 0

/* PSUBW bias, PSLLW 7: the centred coefficient times 128 as an s16 lane. */
#define MMX16_LANE(cb, b) ((short)(ushort)(((uint)(ushort)((int)(cb) - (int)(b))) << 7))
/* PMULHW: the high half of the s16 x s16 product. Both factors are written as shorts
 * sign-extended to int (the weight too: it is an s16 register), so that LLVM sees the
 * 16-bit multiply-high and emits vpmulhw, 32 lanes to a vector; from an int weight it made
 * a 32-bit vpmulld and a shift (the loop measured 177 instructions per 32 texels, now 120). */
#define MMX16_PMULHW(cb, b, w) ((int)(short)(((int)MMX16_LANE(cb, b) * (int)(short)(w)) >> 16))
inline int luminance(COEFS, FRAME_ARGS, int *ev) {
    int t0 = MMX16_PMULHW(C(0), fb.s0, fa.s0), t1 = MMX16_PMULHW(C(1), fb.s1, fa.s1);
    int t2 = MMX16_PMULHW(C(2), fb.s2, fa.s2), t3 = MMX16_PMULHW(C(3), fb.s3, fa.s3);
    int t4 = MMX16_PMULHW(C(4), fb.s4, fa.s4), t5 = MMX16_PMULHW(C(5), fb.s5, fa.s5);
    int a0 = sat16(t0 + t4), a1 = sat16(t1 + t5);
    int b0 = sat16(a0 + t2), b1 = sat16(a1 + t3);
    int s = sat16(b0 + b1);
    int acc = sat16(s + (int)(short)fb.s6); /* an s16 constant: PADDSW, vpaddsw */
    EVENT(EV_ACC, (a0 != t0 + t4) + (a1 != t1 + t5) + (b0 != a0 + t2) + (b1 != a1 + t3) + (s != b0 + b1)
                  + (acc != s + (int)(short)fb.s6));
    int lum16 = acc >> ((int)fa.s7 - 9);
    int lum8 = CLAMP(lum16, 0, 255);
    EVENT(EV_LUM8, lum8 != lum16);
    return lum8;
}
inline int colour_lum(int lum8, int *ev) { return lum8; }
inline uchar colour(int lum8, uchar r, int *ev) { return mmx_colour(lum8, r); }
inline uchar channel_out(int lum8, int *ev) { return (uchar)lum8; }
#define LUMINANCE_AT(p) luminance((p), n, fa, fb, fc, ev)
