/* The palette lookup datapaths (rtl_model.lookup, docs/palettes.md): the base datapath's
 * header (ARCH_HEADER) evaluates the K table entries once per frame; each texel then reads
 * its entry's luminance (PTM_LUT) or output bytes (PTM_C_LUT) by its index.
 *
 * palette_entries: one work-item per entry; table: 6 planes of K coefficient bytes (n = K);
 * colour: 3 planes of K colour bytes (C_LUT; LUT passes zeros); lum_table: the luminance
 * wire per entry, as LUM_TABLE_T (int where the wire fits 31 bits, else long: the host
 * decides); out_table: each entry's output bytes R | G << 8 | B << 16 as one uint (C_LUT).
 * Counts its events in the counting build (K is at most 256: one atomic per entry and stage).
 *
 * Measured (docs/palettes.md): with a long luminance table PoCL vectorised the LUT texel loop
 * 4 texels wide (vpgatherdq into ymm), with an int table 16 wide; C_LUT's three byte gathers
 * per texel became one dword gather of the packed word.
 *
 * PALETTE_RGB (an RGB PTM's palette): every table polynomial (K, or 3K entry-major for C_LUT)
 * is one work-item, and its output byte (channel_out: the base's RGB output stage) is out_table[i];
 * nothing is computed per texel.
 *
 * palette_texels (LUT) / palette_texels_c (C_LUT) / palette_texels_rgb (RGB PTMs): one work-item
 * per texel, planar colour and output as eval_ptm's. Counting events, the global size is n rounded up to WG_SIZE and
 * the work-group adds its counts in local memory, as in ptm_eval.cl. */
#include "ptm_datapath.h"

__kernel void palette_entries(__global const uchar *table, __global const uchar *colour_planes,
                              __global LUM_TABLE_T *lum_table, __global uint *out_table, FRAME_ARGS, const int n,
                              __global int *events) {
    const int i = get_global_id(0);
    int ev[EV_LEN] = {0};
    lum_t lum = LUMINANCE_AT(table + i);
    lum_table[i] = (LUM_TABLE_T)lum;
#if PALETTE_RGB
    out_table[i] = (uint)channel_out(lum, ev);
#elif PALETTE_COLOUR
    colour_t lc = colour_lum(lum, ev);
    out_table[i] = (uint)colour(lc, colour_planes[i], ev) | ((uint)colour(lc, colour_planes[n + i], ev) << 8)
                 | ((uint)colour(lc, colour_planes[2 * n + i], ev) << 16);
#endif
    for (int k = 0; k < EV_LEN; k++)
        if (ev[k]) atomic_add(events + k, ev[k]);
}

#if COUNT_EVENTS
#define WG_BEGIN                                                        \
    __local int wg_events[EV_LEN];                                      \
    if (get_local_id(0) < EV_LEN) wg_events[get_local_id(0)] = 0;       \
    barrier(CLK_LOCAL_MEM_FENCE);
#define WG_END                                                          \
    for (int k = 0; k < EV_LEN; k++)                                    \
        if (ev[k]) atomic_add(wg_events + k, ev[k]);                    \
    barrier(CLK_LOCAL_MEM_FENCE);                                       \
    if (get_local_id(0) < EV_LEN && wg_events[get_local_id(0)])         \
        atomic_add(events + get_local_id(0), wg_events[get_local_id(0)]);
#define IN_RANGE if (i < n) /* the global size was rounded up to a whole work-group */
__kernel __attribute__((reqd_work_group_size(WG_SIZE, 1, 1)))
#else
#define WG_BEGIN
#define WG_END
#define IN_RANGE /* the image-only build is launched with exactly n work-items */
__kernel
#endif
void palette_texels(__global const uchar *index, __global const uchar *rgb, __global const LUM_TABLE_T *lum_table,
                    __global uchar *out, const int n, __global int *events) {
    const int i = get_global_id(0);
    WG_BEGIN
    /* Declared after the first barrier (ptm_eval.cl: a private array live across a barrier
     * is kept in memory per work-item). */
    int ev[EV_LEN] = {0};
    IN_RANGE {
        colour_t lc = colour_lum((lum_t)lum_table[index[i]], ev);
        out[i] = colour(lc, rgb[i], ev);
        out[n + i] = colour(lc, rgb[n + i], ev);
        out[2 * n + i] = colour(lc, rgb[2 * n + i], ev);
    }
    WG_END
}

/* C_LUT: each entry's packed output bytes; nothing left to count per texel. */
__kernel void palette_texels_c(__global const uchar *index, __global const uint *out_table, __global uchar *out,
                               const int n) {
    const int i = get_global_id(0);
    const uint w = out_table[index[i]];
    out[i] = (uchar)w;
    out[n + i] = (uchar)(w >> 8);
    out[2 * n + i] = (uchar)(w >> 16);
}

/* An RGB PTM's palette: each polynomial's output byte read. LUT: each channel has its own index (3 planes
 * of n); C_LUT: one index per texel, entry e's channel c is polynomial 3e + c. */
__kernel void palette_texels_rgb(__global const uchar *index, __global const uint *out_table, __global uchar *out,
                                 const int n) {
    const int i = get_global_id(0);
#if PALETTE_COLOUR
    const int e = 3 * index[i];
    out[i] = (uchar)out_table[e];
    out[n + i] = (uchar)out_table[e + 1];
    out[2 * n + i] = (uchar)out_table[e + 2];
#else
    out[i] = (uchar)out_table[index[i]];
    out[n + i] = (uchar)out_table[index[n + i]];
    out[2 * n + i] = (uchar)out_table[index[2 * n + i]];
#endif
}
