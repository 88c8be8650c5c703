/* The specular unit (docs/reflectance.md, "Fixed point: the specular unit"), one texel per work-item,
 * bit-exact with rtl_model.specular. Options from the host (kernels/_specular.py): QF (the normals'
 * F), HALF_FRAC, DOT_FRAC, TABLE_BITS, POW_FRAC, COEF_FRAC, DOT_ROUND and POW_ROUND (mode codes of
 * ptm_wires.h), POWER_TABLE (1: the power from a table of 2^TABLE_BITS + 1 entries; 0: repeated
 * squaring to the integer power NEXP). Every wire fits a long. */
#include "ptm_wires.h"

/* quot: u0, v0 and z as three int planes (the normals kernel built with QUOT_OUT); valid: one plane;
 * diffuse: 3 planes of the evaluation datapath's output bytes; h: the half-vector registers; kd, ks:
 * the coefficient registers; table: the power table; out: 3 planes; events: one byte per texel, bit
 * 0 an N.H saturation on a valid texel, bits 1-2 the texel's saturated output bytes (the host sums
 * them: counters updated atomically per texel kept the work-item loop scalar). Launched with
 * exactly n work-items. With POWER_TABLE 0 the integer exponent NEXP is a build constant (one
 * build per exponent, cached): the squaring loop then unrolls, where a run-time count kept the
 * work-item loop scalar. */
__kernel void specular(__global const int *quot, __global const uchar *valid, __global const uchar *diffuse,
                       const long4 h, const long kd, const long ks, __global const long *table,
                       __global uchar *out, __global uchar *events, const int n) {
    const int i = get_global_id(0);
    const long dot = (long)quot[i] * h.s0 + (long)quot[n + i] * h.s1 + (long)quot[2 * n + i] * h.s2;
    const long nd = rq_shift(dot, QF + HALF_FRAC - DOT_FRAC, DOT_ROUND);
    const int ok = valid[i];
    const int over = nd > (1L << DOT_FRAC);
    const long x = nd < 0 ? 0 : (over ? (1L << DOT_FRAC) : nd); /* N.H < 0 counts as 0 */
    long pw;
#if POWER_TABLE
    pw = table[DOT_FRAC >= TABLE_BITS ? x >> (DOT_FRAC - TABLE_BITS) : x << (TABLE_BITS - DOT_FRAC)];
#else
    long b = rq_shift(x, DOT_FRAC - POW_FRAC, POW_ROUND), r = 1L << POW_FRAC;
    for (int m = NEXP; m; ) {
        if (m & 1)
            r = rq_shift(r * b, POW_FRAC, POW_ROUND);
        m >>= 1;
        if (m)
            b = rq_shift(b * b, POW_FRAC, POW_ROUND);
    }
    pw = r;
#endif
    const long spec = ok ? 255 * ks * pw : 0; /* no normal: the diffuse term alone */
    const long rnd_half = 1L << (COEF_FRAC + POW_FRAC - 1);
    /* The three channels written out: PoCL does not vectorise the work-item loop around a loop. */
#define CHANNEL(c) ((kd * (long)diffuse[(c) * n + i] << POW_FRAC) + spec + rnd_half) >> (COEF_FRAC + POW_FRAC)
    const long q0 = CHANNEL(0), q1 = CHANNEL(1), q2 = CHANNEL(2);
#undef CHANNEL
    out[i] = (uchar)(q0 > 255 ? 255 : q0);
    out[n + i] = (uchar)(q1 > 255 ? 255 : q1);
    out[2 * n + i] = (uchar)(q2 > 255 ? 255 : q2);
    events[i] = (uchar)((over && ok) | (((q0 > 255) + (q1 > 255) + (q2 > 255)) << 1));
}
