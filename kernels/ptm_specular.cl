/* The specular unit (docs/reflectance.md, "Fixed point: the specular unit"), one texel per work-item,
 * bit-exact with rtl_model.specular. Options from the host (kernels/_specular.py): QF (the normals'
 * F), HALF_FRAC, DOT_FRAC, TABLE_BITS, POW_FRAC, COEF_FRAC, DOT_ROUND and POW_ROUND (mode codes of
 * ptm_wires.h), POWER_TABLE (1: the power from a table of 2^TABLE_BITS + 1 entries; 0: repeated
 * squaring). Every wire fits a long. */
#include "ptm_wires.h"

/* quot: u0, v0 and z as three int planes (the normals kernel built with QUOT_OUT); valid: one plane;
 * diffuse: 3 planes of the evaluation datapath's output bytes; h: the half-vector registers; kd, ks:
 * the coefficient registers; nexp: the integer exponent (squaring); table: the power table; out: 3
 * planes; events: [ndoth saturations on valid texels, saturated output bytes]. */
__kernel void specular(__global const int *quot, __global const uchar *valid, __global const uchar *diffuse,
                       const long4 h, const long kd, const long ks, const int nexp, __global const long *table,
                       __global uchar *out, __global int *events, const int n) {
    const int i = get_global_id(0);
    if (i >= n)
        return;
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
    for (int m = nexp; m; ) {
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
    int nout = 0;
    for (int c = 0; c < 3; c++) {
        const long q = ((kd * (long)diffuse[c * n + i] << POW_FRAC) + spec + rnd_half) >> (COEF_FRAC + POW_FRAC);
        nout += q > 255;
        out[c * n + i] = (uchar)(q > 255 ? 255 : q);
    }
    if (over && ok)
        atomic_inc(events);
    if (nout)
        atomic_add(events + 1, nout);
}
