/* Integer evaluation kernel: one work-item per texel, planar inputs and output. */
#include "ptm_datapath.h"
/* WG_SIZE (the work-group size when counting events) comes from the host. */

/* coef: NPOLY*6 planes of n bytes (RGB PTMs channel-major); rgb: 3 planes (LRGB);
 * light (texel arch): two planes of quantised lu, lv; out: 3 planes R, G, B.
 * Counting events, the global size is n rounded up to WG_SIZE (the work-group adds its
 * counts in local memory); otherwise it is n and PoCL picks the work-group size
 * (measured faster than any fixed one). */
#if COUNT_EVENTS
__kernel __attribute__((reqd_work_group_size(WG_SIZE, 1, 1)))
#else
__kernel
#endif
void eval_ptm(__global const uchar *coef, __global const uchar *rgb,
#if TEXEL_LIGHT
              __global const int *light,
#endif
              __global uchar *out, FRAME_ARGS, const int n, __global int *events
#if DEBUG_LUM
              , __global long *dbg  /* the luminance wire per texel and polynomial, for mismatch reports */
#endif
              ) {
    int i = get_global_id(0);
#if COUNT_EVENTS
    __local int wg_events[EV_LEN];
    if (get_local_id(0) < EV_LEN) wg_events[get_local_id(0)] = 0;
    barrier(CLK_LOCAL_MEM_FENCE);
#endif
    /* Declared after the first barrier and dead before the second: PoCL keeps a private
     * variable that lives across a barrier in memory, one copy per work-item (measured
     * 20x slower). */
    int ev[EV_LEN] = {0};
    if (i < n) {
#if TEXEL_LIGHT
        tw8 terms = texel_terms(light[i], light[n + i], ev);
#endif
#if PTM_RGB
        for (int ch = 0; ch < 3; ch++) {
            lum_t lum = LUMINANCE_AT(coef + ch * 6 * n + i);
#if DEBUG_LUM
            dbg[3 * i + ch] = lum;
#endif
            out[ch * n + i] = channel_out(lum, ev);
        }
#else
        lum_t lum = LUMINANCE_AT(coef + i);
#if DEBUG_LUM
        dbg[i] = lum;
#endif
        colour_t lc = colour_lum(lum, ev);
        out[i] = colour(lc, rgb[i], ev);
        out[n + i] = colour(lc, rgb[n + i], ev);
        out[2 * n + i] = colour(lc, rgb[2 * n + i], ev);
#endif
    }
#if COUNT_EVENTS
    for (int k = 0; k < EV_LEN; k++)
        if (ev[k]) atomic_add(wg_events + k, ev[k]);
    barrier(CLK_LOCAL_MEM_FENCE);
    if (get_local_id(0) < EV_LEN && wg_events[get_local_id(0)])
        atomic_add(events + get_local_id(0), wg_events[get_local_id(0)]);
#endif
}
