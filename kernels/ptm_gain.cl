/* The diffuse-gain stage (docs/reflectance.md, "Fixed point: the diffuse-gain stage"), one texel
 * per work-item, bit-exact with rtl_model.gain. Options from the host (kernels/_gain.py): SF (the
 * scale registers' fraction bits), QF (the quotients' F), FG, FT, FO, TERM_ROUND and OUT_ROUND
 * (mode codes of ptm_wires.h), OUT_BITS. Every wire fits a long: the host refuses wider configs. */
#include "ptm_wires.h"

/* x (fraction `from`) to fraction FO by OUT_ROUND, saturated to s(OUT_BITS); *sat counts it. */
inline long out_word(long x, int from, int *sat) {
    long y = rq_shift(x, from - FO, OUT_ROUND);
    const long hi = (1L << (OUT_BITS - 1)) - 1, lo = -hi - 1;
    *sat += (y > hi) | (y < lo);
    return y > hi ? hi : (y < lo ? lo : y);
}

/* coef: 6 planes of n bytes; quot: u0, v0 as two int planes; valid: one plane; s: S0..S5; b: the
 * biases; G: the gain register; out: 6 planes of long words; sat: saturated words, summed. */
__kernel void gain(__global const uchar *coef, __global const int *quot, __global const uchar *valid, const long8 s,
                   const int8 b, const long G, __global long *out, __global int *sat, const int n) {
    const int i = get_global_id(0);
    if (i >= n)
        return;
    long a[6];
    a[0] = (long)((int)coef[i] - b.s0) * s.s0;
    a[1] = (long)((int)coef[n + i] - b.s1) * s.s1;
    a[2] = (long)((int)coef[2 * n + i] - b.s2) * s.s2;
    a[3] = (long)((int)coef[3 * n + i] - b.s3) * s.s3;
    a[4] = (long)((int)coef[4 * n + i] - b.s4) * s.s4;
    a[5] = (long)((int)coef[5 * n + i] - b.s5) * s.s5;
    const long u = quot[i], v = quot[n + i];
    const long p3 = 2 * a[0] * u + a[2] * v, p4 = 2 * a[1] * v + a[2] * u;
    const long q = a[0] * (u * u) + a[1] * (v * v) + a[2] * (u * v);
    const long p3r = rq_shift(p3, SF + QF - FT, TERM_ROUND), p4r = rq_shift(p4, SF + QF - FT, TERM_ROUND);
    const long qr = rq_shift(q, SF + 2 * QF - FT, TERM_ROUND);
    const long omg = (1L << FG) - G;
    const int align = FT + FG - SF;
    int nsat = 0;
    if (valid[i]) {
        out[i] = out_word(G * a[0], SF + FG, &nsat);
        out[n + i] = out_word(G * a[1], SF + FG, &nsat);
        out[2 * n + i] = out_word(G * a[2], SF + FG, &nsat);
        out[3 * n + i] = out_word((a[3] << align) + omg * p3r, FT + FG, &nsat);
        out[4 * n + i] = out_word((a[4] << align) + omg * p4r, FT + FG, &nsat);
        out[5 * n + i] = out_word((a[5] << align) - omg * qr, FT + FG, &nsat);
    } else { /* out of the hardware's scope: the coefficients pass through */
        for (int k = 0; k < 6; k++) out[k * n + i] = out_word(a[k], SF, &nsat);
    }
    if (nsat)
        atomic_add(sat, nsat);
}
