/* The fused study kernel: a datapath and the float64 reference side by side,
 * reduced to error statistics without writing images; several lights per pass.
 *
 * NDRange (blocks, lights): work-item (b, j) takes texels b*BLOCK .. b*BLOCK+BLOCK-1
 * under light j and writes NSTAT partial sums; the host adds them (int64, exact).
 * The reference repeats ptm.relight's canonical float64 arithmetic operation for
 * operation (FP_CONTRACT OFF, the same summation order), so the statistics equal
 * those computed from the numpy images. Used now for vlsi-texel only (its light is quantised per
 * texel, in fa.s0 and fa.s1): frame-light datapaths go through eval_ptm and ptm_stats.cl, because
 * this kernel's work-item loop stays scalar, 30-36 Mtexel-lights/s (docs/kernels.md). */
#include "ptm_datapath.h"

/* BLOCK (texels per work-item) and HIST_HALF (the histogram's half-width, rtl_model.HIST_HALF)
 * come from the host. */
#define NBINS (2 * HIST_HALF + 3)
#define NSTAT (4 + NBINS)

inline double ref_luminance(__global const uchar *p, const int n, __global const double *sb, const double *m) {
    double a0 = ((double)p[0] - sb[6]) * sb[0], a1 = ((double)p[n] - sb[7]) * sb[1];
    double a2 = ((double)p[2 * n] - sb[8]) * sb[2], a3 = ((double)p[3 * n] - sb[9]) * sb[3];
    double a4 = ((double)p[4 * n] - sb[10]) * sb[4], a5 = ((double)p[5 * n] - sb[11]) * sb[5];
    double total = a0 * m[0] + a1 * m[1];
    total = total + a2 * m[2];
    total = total + a3 * m[3];
    total = total + a4 * m[4];
    total = total + a5 * m[5];
    return total;
}

inline int ref_u8(double x) {
    double r = floor(x + 0.5);
    return r < 0.0 ? 0 : (r > 255.0 ? 255 : (int)r);
}

/* frames: per light 24 int64 (fa, fb, fc); lights: per light (lu, lv) as float64;
 * sb: scale0..5, bias0..5 as float64. */
__kernel void study(__global const uchar *coef, __global const uchar *rgb, __global const long *frames,
                    __global const double *lights, __global const double *sb, const int n,
                    __global long *partial) {
    int b = get_global_id(0), j = get_global_id(1), nblocks = get_global_size(0);
    long8 fa = vload8(0, frames + 24 * j), fb = vload8(1, frames + 24 * j), fc = vload8(2, frames + 24 * j);
    double lu = lights[2 * j], lv = lights[2 * j + 1];
    double m[6] = {lu * lu, lv * lv, lu * lv, lu, lv, 1.0};
    int ev[EV_LEN] = {0};
    long max_abs = 0, sum = 0, sum_sq = 0, exact = 0;
    long hist[NBINS];
    for (int k = 0; k < NBINS; k++) hist[k] = 0;
#if TEXEL_LIGHT
    TEXEL_TERMS(fa.s0, fa.s1) /* the light, quantised by the host, in fa.s0, fa.s1 */
#endif
    int end = min(n, (b + 1) * BLOCK);
    for (int i = b * BLOCK; i < end; i++) {
        int model[3], ref[3];
#if PTM_RGB
        for (int ch = 0; ch < 3; ch++) {
            __global const uchar *p = coef + ch * 6 * n + i;
            model[ch] = channel_out(LUMINANCE_AT(p), ev);
            ref[ch] = ref_u8(ref_luminance(p, n, sb, m));
        }
#else
        lum_t lum = LUMINANCE_AT(coef + i);
        colour_t lc = colour_lum(lum, ev);
        double L = ref_luminance(coef + i, n, sb, m);
        for (int ch = 0; ch < 3; ch++) {
            uchar r = rgb[ch * n + i];
            model[ch] = colour(lc, r, ev);
            ref[ch] = ref_u8((double)r * L / 255.0);
        }
#endif
        for (int ch = 0; ch < 3; ch++) {
            long e = model[ch] - ref[ch];
            long a = e < 0 ? -e : e;
            max_abs = a > max_abs ? a : max_abs;
            sum += e;
            sum_sq += e * e;
            exact += e == 0;
            long bin = e < -HIST_HALF ? 0 : (e > HIST_HALF ? NBINS - 1 : e + HIST_HALF + 1);
            hist[bin]++;
        }
    }
    __global long *out = partial + (long)(j * nblocks + b) * NSTAT;
    out[0] = max_abs;
    out[1] = sum;
    out[2] = sum_sq;
    out[3] = exact;
    for (int k = 0; k < NBINS; k++) out[4 + k] = hist[k];
}
