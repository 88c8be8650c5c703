/* The normals datapath (docs/reflectance.md, "Fixed point: the normals datapath"), one texel per
 * work-item, bit-exact with rtl_model.normals. Options from the host (kernels/_normals.py):
 * QUOT_FRAC (F), DIV_ROUND (a mode code of ptm_wires.h), SQRT_TABLE (0: the exact root,
 * rounded when SQRT_RND; 1: a table of 2^SQRT_TABLE_BITS + 1 entries). Every wire fits a long:
 * the host refuses configs whose numerator shifted by F exceeds 63 bits. */
#include "ptm_wires.h"

/* n / d for d > 0, rounded by DIV_ROUND from the floor quotient and remainder. */
inline long div_round(long n, long d) {
    long q = n / d, r = n % d; /* C truncates toward zero: move to the floor */
    if (r < 0) {
        q -= 1;
        r += d;
    }
    long r2 = 2 * r; /* compared with d: r against half the divisor */
#if DIV_ROUND == TRN
    return q;
#elif DIV_ROUND == TRN_ZERO
    return q + (n < 0 && r != 0);
#elif DIV_ROUND == RND
    return q + (r2 >= d);
#elif DIV_ROUND == RND_ZERO
    return q + (r2 > d || (r2 == d && n < 0));
#elif DIV_ROUND == RND_INF
    return q + (r2 > d || (r2 == d && n >= 0));
#elif DIV_ROUND == RND_MIN_INF
    return q + (r2 > d);
#else /* RND_CONV */
    return q + (r2 > d || (r2 == d && (q & 1)));
#endif
}

/* floor(sqrt(t)) for 0 <= t < 2^52: the double root, corrected by one either way. */
inline long isqrt_floor(long t) {
    long s = (long)sqrt((double)t);
    if (s * s > t)
        s -= 1;
    if ((s + 1) * (s + 1) <= t)
        s += 1;
    return s;
}

/* The normal-map byte of x (F fraction bits): RND(255 (x + 2^F) / 2^(F+1)), saturated. */
inline uchar out_byte(long x) {
    long v = (255 * (x + (1L << QUOT_FRAC)) + (1L << QUOT_FRAC)) >> (QUOT_FRAC + 1);
    return (uchar)(v < 0 ? 0 : (v > 255 ? 255 : v));
}

/* coef: 6 planes of n bytes (planes 0..4 used); s: the scale registers S0..S4; b: the biases;
 * table: the root table (SQRT_TABLE); out: 3 planes; valid: 1 plane; sat: one counter per
 * work-group, summed by the host. Built with QUOT_OUT=1 it also writes the quotients u0, v0 and z
 * as three int planes (u0, v0 0 where the texel is not concave, z 0 where it is not valid): the
 * diffuse-gain stage's and the specular unit's input (ptm_gain.cl, ptm_specular.cl). */
__kernel void normals(__global const uchar *coef, const long8 s, const int8 b, __global const long *table,
                      __global uchar *out, __global uchar *valid, __global int *sat, const int n
#if QUOT_OUT
                      , __global int *quot
#endif
                      ) {
    int i = get_global_id(0);
    if (i >= n)
        return;
    long a0 = (long)((int)coef[i] - b.s0) * s.s0;
    long a1 = (long)((int)coef[n + i] - b.s1) * s.s1;
    long a2 = (long)((int)coef[2 * n + i] - b.s2) * s.s2;
    long a3 = (long)((int)coef[3 * n + i] - b.s3) * s.s3;
    long a4 = (long)((int)coef[4 * n + i] - b.s4) * s.s4;
    long det = 4 * a0 * a1 - a2 * a2;
    long nu = a2 * a4 - 2 * a1 * a3;
    long nv = a2 * a3 - 2 * a0 * a4;
    int concave = det > 0 && a0 < 0;
    uchar o0 = 128, o1 = 128, o2 = 255, ok = 0;
#if QUOT_OUT
    quot[i] = 0;
    quot[n + i] = 0;
    quot[2 * n + i] = 0;
#endif
    if (concave) {
        long qmax = (1L << (QUOT_FRAC + 1)) - 1, qmin = -(1L << (QUOT_FRAC + 1));
        long qu = div_round(nu << QUOT_FRAC, det), qv = div_round(nv << QUOT_FRAC, det);
        int saturated = qu > qmax || qu < qmin || qv > qmax || qv < qmin;
        if (saturated)
            atomic_inc(sat);
        qu = qu > qmax ? qmax : (qu < qmin ? qmin : qu);
        qv = qv > qmax ? qmax : (qv < qmin ? qmin : qv);
#if QUOT_OUT
        quot[i] = (int)qu;
        quot[n + i] = (int)qv;
#endif
        long r2 = qu * qu + qv * qv, one = 1L << (2 * QUOT_FRAC);
        if (!saturated && r2 <= one) {
            long t = one - r2, z;
#if SQRT_TABLE
            z = table[t >> (2 * QUOT_FRAC - SQRT_TABLE_BITS)];
#elif SQRT_RND
            z = (isqrt_floor(4 * t) + 1) >> 1;
#else
            z = isqrt_floor(t);
#endif
            o0 = out_byte(qu);
            o1 = out_byte(qv);
            o2 = out_byte(z);
            ok = 1;
#if QUOT_OUT
            quot[2 * n + i] = (int)z;
#endif
        }
    }
    out[i] = o0;
    out[n + i] = o1;
    out[2 * n + i] = o2;
    valid[i] = ok;
}
