/* Integer evaluation kernels: one work-item per texel, planar inputs. */
#include "ptm_datapath.h"

/* coef: NPOLY*6 planes of n bytes (RGB PTMs channel-major); rgb: 3 planes (LRGB);
 * out: interleaved R, G, B bytes; light (texel arch): two planes of quantised lu, lv. */
__kernel void eval_ptm(__global const uchar *coef, __global const uchar *rgb,
#if ARCH == ARCH_TEXEL
                       __global const int *light,
#endif
                       __global uchar *out, __constant long *fp, const int n, __global int *ev
#if DEBUG_LUM
                       , __global long *dbg  /* the luminance wire per texel and polynomial, for mismatch reports */
#endif
                       ) {
    int i = get_global_id(0);
    if (i >= n) return;
#if ARCH == ARCH_TEXEL
    long terms[6];
    texel_terms(light[i], light[n + i], terms, ev);
#endif
    uchar c[6];
#if PTM_RGB
    for (int ch = 0; ch < 3; ch++) {
        for (int k = 0; k < 6; k++) c[k] = coef[(ch * 6 + k) * n + i];
#if ARCH == ARCH_TEXEL
        long lum = luminance(c, terms, fp, ev);
#else
        long lum = luminance(c, fp, ev);
#endif
#if DEBUG_LUM
        dbg[3 * i + ch] = lum;
#endif
        out[3 * i + ch] = channel_out(lum, ev);
    }
#else
    for (int k = 0; k < 6; k++) c[k] = coef[k * n + i];
#if ARCH == ARCH_TEXEL
    long lum = luminance(c, terms, fp, ev);
#else
    long lum = luminance(c, fp, ev);
#endif
#if DEBUG_LUM
    dbg[i] = lum;
#endif
    out[3 * i + 0] = colour(lum, rgb[i], ev);
    out[3 * i + 1] = colour(lum, rgb[n + i], ev);
    out[3 * i + 2] = colour(lum, rgb[2 * n + i], ev);
#endif
}
