/* The diffuse-gain stage (docs/reflectance.md, "Fixed point: the diffuse-gain stage"), eight
 * texels per work-item in long8 lanes (texels8.h), bit-exact with rtl_model.gain. Options from the host (kernels/_gain.py): SF (the
 * scale registers' fraction bits), QF (the quotients' F), FG, FT, FO, TERM_ROUND and OUT_ROUND
 * (mode codes of ptm_wires.h), OUT_BITS. Every wire fits a long: the host refuses wider configs. */
#define VECTOR_TEXELS 8 /* ptm_wires.h's long8 wire operations */
#include "ptm_wires.h"
#include "texels8.h"

/* x (fraction `from`) to fraction FO by OUT_ROUND, saturated to s(OUT_BITS); *sat counts it
 * (lanes: the mask subtracted, -1 where it saturated). */
inline lv out_word(lv x, int from, lv *sat) {
    const lv y = rq_shift_v8(x, from - FO, OUT_ROUND);
    const long hi = (1L << (OUT_BITS - 1)) - 1, lo = -hi - 1;
    *sat -= (y > hi) | (y < lo);
    return y > hi ? (lv)hi : (y < lo ? (lv)lo : y);
}

/* coef: 6 planes of n bytes; quot: u0, v0 as two int planes; valid: one plane; s: S0..S5; b: the
 * biases; G: the gain register; out: 6 planes of long words; sat: one byte per texel, its saturated
 * words (the host sums them: a counter updated atomically per texel kept the work-item loop
 * scalar). Launched by kernels._normals.launch_by_8. Both the gained words and the pass-through
 * ones are computed and each lane's valid flag selects, word by word; only the selected words'
 * saturations count. */
__kernel void gain(__global const uchar *coef, __global const int *quot, __global const uchar *valid, const long8 s,
                   const int8 b, const long G, __global long *out, __global uchar *sat, const int n) {
    const int i0 = get_global_id(0) * 8, count = texels_at(i0, n);
    const lv a0 = DECODED8(0);
    const lv a1 = DECODED8(1);
    const lv a2 = DECODED8(2);
    const lv a3 = DECODED8(3);
    const lv a4 = DECODED8(4);
    const lv a5 = DECODED8(5);
    const lv u = load_ints(quot, i0, count), v = load_ints(quot + n, i0, count);
    const lv p3 = 2 * a0 * u + a2 * v, p4 = 2 * a1 * v + a2 * u;
    const lv q = a0 * (u * u) + a1 * (v * v) + a2 * (u * v);
    const lv p3r = rq_shift_v8(p3, SF + QF - FT, TERM_ROUND), p4r = rq_shift_v8(p4, SF + QF - FT, TERM_ROUND);
    const lv qr = rq_shift_v8(q, SF + 2 * QF - FT, TERM_ROUND);
    const long omg = (1L << FG) - G;
    const int align = FT + FG - SF;
    const lv ok = load_bytes(valid, i0, count) != 0;
    lv gained = (lv)0, passed = (lv)0;
    /* Lane by lane the valid texel's word (the gain stage) or the invalid one's (out of the
     * hardware's scope: the coefficient passes through); each count kept where its word is. */
#define WORD(k, gained_word, from) (ok ? out_word(gained_word, from, &gained) : out_word(a##k, SF, &passed))
    const lv w0 = WORD(0, G * a0, SF + FG), w1 = WORD(1, G * a1, SF + FG), w2 = WORD(2, G * a2, SF + FG);
    const lv w3 = WORD(3, (a3 << align) + omg * p3r, FT + FG);
    const lv w4 = WORD(4, (a4 << align) + omg * p4r, FT + FG);
    const lv w5 = WORD(5, (a5 << align) - omg * qr, FT + FG);
#undef WORD
    store_longs(out, i0, count, w0);
    store_longs(out + n, i0, count, w1);
    store_longs(out + 2 * n, i0, count, w2);
    store_longs(out + 3 * n, i0, count, w3);
    store_longs(out + 4 * n, i0, count, w4);
    store_longs(out + 5 * n, i0, count, w5);
    store_bytes(sat, i0, count, convert_uchar8(ok ? gained : passed));
}
