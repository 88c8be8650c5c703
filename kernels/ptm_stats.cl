/* The study's statistics kernel: a datapath's image (eval_ptm's output planes, evaluated just before on
 * the same queue) against the float64 reference, reduced to error statistics without writing the
 * reference. One launch per light j; work-item w takes texels 8w .. 8w + 7 as double8 / long8 vectors
 * (texels8.h: written per texel, PoCL's SLP pass paired the reference's coefficient decodes into
 * <2 x double> values and its work-item loop vectoriser then refused the loop; the fused kernel it
 * replaces ran scalar, 30-36 Mtexel-lights/s). Work-groups of WG work-items; after the barrier
 * work-item 0 adds the group's statistics and writes NSTAT int64 partial sums at (light j, group);
 * the host adds those (int64, exact).
 *
 * The reference repeats ptm.relight's canonical float64 arithmetic operation for operation, lane by
 * lane (FP_CONTRACT OFF in ptm_wires.h, the same summation order), so the statistics equal those
 * computed from the numpy images (tests/test_kernels_study.py).
 *
 * Built with HIST_HALF (rtl_model.HIST_HALF), WG and PTM_RGB; the datapath is not an option here, so
 * one build serves every config. PARTIAL_VECTOR is always on: the last work-item's spare lanes are
 * masked out of the statistics (the work-item loop is the vectors' own, so the count test costs a
 * branch per 8 texels). */
#define PARTIAL_VECTOR 1
#include "ptm_wires.h"
#include "texels8.h"

#define NBINS (2 * HIST_HALF + 3)
#define NSTAT (4 + NBINS)
/* Bins r, r + 3, r + 6, ... of the work-item's histogram in word r, 6 bits a bin: a lane adds at most
 * 3 to a bin (three channels), 8 lanes at most 24 < 64. */
#if NBINS > 21
#error "the packed histogram holds at most 21 bins"
#endif

/* The six coefficients of 8 texels at p (planes n bytes apart) decoded and weighted, summed in the
 * reference's order: a_k = (c_k - bias_k) scale_k, L = a0 lu^2 + a1 lv^2, + a2 lu lv, + a3 lu, + a4 lv,
 * + a5 1.0. */
inline dv ref_luminance8(__global const uchar *p, const int n, const int i0, const int count, const double8 sc,
                         const double8 bi, const double lu, const double lv_) {
    const dv a0 = (convert_double8(load_bytes(p, i0, count)) - bi.s0) * sc.s0;
    const dv a1 = (convert_double8(load_bytes(p + n, i0, count)) - bi.s1) * sc.s1;
    const dv a2 = (convert_double8(load_bytes(p + 2 * n, i0, count)) - bi.s2) * sc.s2;
    const dv a3 = (convert_double8(load_bytes(p + 3 * n, i0, count)) - bi.s3) * sc.s3;
    const dv a4 = (convert_double8(load_bytes(p + 4 * n, i0, count)) - bi.s4) * sc.s4;
    const dv a5 = (convert_double8(load_bytes(p + 5 * n, i0, count)) - bi.s5) * sc.s5;
    dv total = a0 * (lu * lu) + a1 * (lv_ * lv_);
    total = total + a2 * (lu * lv_);
    total = total + a3 * lu;
    total = total + a4 * lv_;
    total = total + a5 * 1.0;
    return total;
}

/* RND(x) saturated to a byte, lane by lane: floor(x + 0.5) clamped to 0..255 as ptm.relight, without
 * floor() (a library call): x + 0.5 is clamped to -1..256 first, which changes nothing after the final
 * clamp (floor is monotone and both ends are integers) and keeps the conversion in range; then
 * truncation, corrected to the floor (the mask is -1 where the truncation lies above). */
inline lv ref_u8(const dv x) {
    dv t = x + 0.5;
    t = t < -1.0 ? (dv)(-1.0) : (t > 256.0 ? (dv)(256.0) : t);
    lv k = convert_long8(t);
    k += convert_double8(k) > t;
    return k < 0 ? (lv)0 : (k > 255 ? (lv)255 : k);
}

/* One channel's 8 errors e (model - reference) into the work-item's lane statistics; ok: -1 in the
 * lanes that hold texels. */
#define ACCUMULATE(E)                                                                         \
    {                                                                                         \
        const lv e = (E) & ok, a = e < 0 ? -e : e;                                            \
        mx = a > mx ? a : mx;                                                                 \
        sm += e;                                                                              \
        sq += e * e;                                                                          \
        ex -= (e == 0) & ok;                                                                  \
        const lv bin = e < -HIST_HALF ? (lv)0 : (e > HIST_HALF ? (lv)(NBINS - 1) : e + HIST_HALF + 1); \
        hp += ok & ((lv)1 << (2 * bin));                                                      \
    }

/* The lanes of v added (or their maximum). */
inline long lanes_sum(const lv v) { return v.s0 + v.s1 + v.s2 + v.s3 + v.s4 + v.s5 + v.s6 + v.s7; }
inline long lanes_max(const lv v) {
    const long4 m4 = v.lo > v.hi ? v.lo : v.hi;
    const long2 m2 = m4.lo > m4.hi ? m4.lo : m4.hi;
    return m2.s0 > m2.s1 ? m2.s0 : m2.s1;
}

/* coef: 6 planes (18 for an RGB PTM, channel-major) of n bytes; rgb: 3 planes; model: the datapath's 3
 * output planes; sc, bi: the six scales and biases as float64 (lanes 6, 7 unused); partial: per
 * (light, group) NSTAT int64, this launch's at light j. The light is (lu, lv_): lv names texels8.h's long8. */
__kernel __attribute__((reqd_work_group_size(WG, 1, 1)))
void study_stats(__global const uchar *coef, __global const uchar *rgb, __global const uchar *model,
                 const double lu, const double lv_, const double8 sc, const double8 bi, const int n, const int j,
                 __global long *partial) {
    const int w = get_global_id(0), lid = get_local_id(0), i0 = 8 * w;
    __local long l_max[WG], l_sum[WG], l_sq[WG], l_exact[WG], l_hist[3][WG];
    lv mx = (lv)0, sm = (lv)0, sq = (lv)0, ex = (lv)0, hp = (lv)0;
    if (i0 < n) {
        const int count = texels_at(i0, n);
        const lv ok = (lv)(0, 1, 2, 3, 4, 5, 6, 7) < count;
#if PTM_RGB
#define CHANNEL(ch)                                                                           \
        ACCUMULATE(load_bytes(model + (ch) * n, i0, count)                                    \
                   - ref_u8(ref_luminance8(coef + (ch) * 6 * n, n, i0, count, sc, bi, lu, lv_)))
#else
        const dv L = ref_luminance8(coef, n, i0, count, sc, bi, lu, lv_);
#define CHANNEL(ch)                                                                           \
        ACCUMULATE(load_bytes(model + (ch) * n, i0, count)                                    \
                   - ref_u8(convert_double8(load_bytes(rgb + (ch) * n, i0, count)) * L / 255.0))
#endif
        CHANNEL(0)
        CHANNEL(1)
        CHANNEL(2)
#undef CHANNEL
    }
    const long field = 0x30C30C30C3L; /* 2 bits every 6, seven fields: bins r, r + 3, ... r + 18 of word r */
    l_max[lid] = lanes_max(mx);
    l_sum[lid] = lanes_sum(sm);
    l_sq[lid] = lanes_sum(sq);
    l_exact[lid] = lanes_sum(ex);
    l_hist[0][lid] = lanes_sum(hp & field);
    l_hist[1][lid] = lanes_sum((hp >> 2) & field);
    l_hist[2][lid] = lanes_sum((hp >> 4) & field);
    barrier(CLK_LOCAL_MEM_FENCE);
    if (lid == 0) {
        long tmax = 0, tsum = 0, tsq = 0, tex = 0, hist[NBINS];
        for (int b = 0; b < NBINS; b++) hist[b] = 0;
        for (int k = 0; k < WG; k++) {
            tmax = l_max[k] > tmax ? l_max[k] : tmax;
            tsum += l_sum[k];
            tsq += l_sq[k];
            tex += l_exact[k];
            for (int b = 0; b < NBINS; b++)
                hist[b] += (l_hist[b % 3][k] >> (6 * (b / 3))) & 63;
        }
        __global long *out = partial + ((long)j * get_num_groups(0) + get_group_id(0)) * NSTAT;
        out[0] = tmax;
        out[1] = tsum;
        out[2] = tsq;
        out[3] = tex;
        for (int b = 0; b < NBINS; b++) out[4 + b] = hist[b];
    }
}
