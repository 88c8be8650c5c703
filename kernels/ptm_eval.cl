/* Integer evaluation kernel: one work-item per texel, planar inputs and output. */
#include "ptm_datapath.h"
/* WG_SIZE (the work-group size when counting events) comes from the host. */

/* coef: NPOLY*6 planes of n bytes (RGB PTMs channel-major); rgb: 3 planes (LRGB);
 * light (texel arch): two planes of quantised lu, lv; out: 3 planes R, G, B.
 * Counting events, the global size is n rounded up to WG_SIZE (the work-group adds its
 * counts in local memory); otherwise it is n (n / VECTOR_TEXELS rounded up where the
 * architecture's header evaluates several texels per work-item) and PoCL picks the
 * work-group size (measured faster than any fixed one). */

/* One texel: the datapath's luminance, colour and stores (ev: this work-item's event counts).
 * Always inlined: a call left in the work-item loop keeps PoCL from vectorising it. */
__attribute__((always_inline)) inline void eval_texel(__global const uchar *coef, __global const uchar *rgb,
#if TEXEL_LIGHT
                       __global const int *light,
#endif
                       __global uchar *out, FRAME_ARGS, const int n, const int i, int *ev
#if DEBUG_LUM
                       , __global long *dbg
#endif
                       ) {
#if TEXEL_LIGHT
    TEXEL_TERMS(light[i], light[n + i])
#endif
#if PTM_RGB
    /* Written out, not a loop over ch: PoCL does not vectorise the work-item loop around
     * an inner loop (measured 10x slower, docs/kernels.md). */
#if DEBUG_LUM
#define PTM_DEBUG_LUM(ch) dbg[3 * i + (ch)] = lum##ch;
#else
#define PTM_DEBUG_LUM(ch)
#endif
#define PTM_CHANNEL(ch)                                    \
    lum_t lum##ch = LUMINANCE_AT(coef + (ch) * 6 * n + i); \
    PTM_DEBUG_LUM(ch)                                      \
    out[(ch) * n + i] = channel_out(lum##ch, ev);
    PTM_CHANNEL(0)
    PTM_CHANNEL(1)
    PTM_CHANNEL(2)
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

#if TEXEL_LIGHT
#define TEXEL_ARGS coef, rgb, light, out, fa, fb, fc, n
#else
#define TEXEL_ARGS coef, rgb, out, fa, fb, fc, n
#endif
#if DEBUG_LUM
#define DEBUG_ARG , dbg
#else
#define DEBUG_ARG
#endif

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
#if VECTOR_TEXELS > 1
    /* The header evaluates VECTOR_TEXELS texels per work-item (the host launched n / VECTOR_TEXELS
     * rounded up); the last work-item's partial vector goes through the scalar path. */
    int ev[EV_LEN] = {0};
    const int i0 = get_global_id(0) * VECTOR_TEXELS;
    if (i0 + VECTOR_TEXELS <= n) {
        eval_vector(coef, rgb, light, out, fa, fb, fc, n, i0);
    } else {
        for (int i = i0; i < n; i++) eval_texel(TEXEL_ARGS, i, ev);
    }
#else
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
#if COUNT_EVENTS
    if (i < n) /* the global size was rounded up to a whole work-group */
#endif
        /* The image-only build is launched with exactly n work-items: no bound test (it made every
         * load and store masked: mmx's loop measured 117 instructions with it, 73 without). */
        eval_texel(TEXEL_ARGS, i, ev DEBUG_ARG);
#endif
#if COUNT_EVENTS
    for (int k = 0; k < EV_LEN; k++)
        if (ev[k]) atomic_add(wg_events + k, ev[k]);
    barrier(CLK_LOCAL_MEM_FENCE);
    if (get_local_id(0) < EV_LEN && wg_events[get_local_id(0)])
        atomic_add(events + get_local_id(0), wg_events[get_local_id(0)]);
#endif
}
