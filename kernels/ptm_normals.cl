/* The normals datapath (docs/reflectance.md, "Fixed point: the normals datapath"), eight texels
 * per work-item in long8 lanes, bit-exact with rtl_model.normals. Options from the host (kernels/_normals.py):
 * QUOT_FRAC (F), DIV_ROUND (a mode code of ptm_wires.h), CHANNELS (1: an LRGB PTM's luminance; 3: an
 * RGB PTM's channels summed), SQRT_TABLE (0: the exact root,
 * rounded when SQRT_RND; 1: a table of 2^SQRT_TABLE_BITS + 1 entries). Every wire fits a long:
 * the host refuses configs whose numerator shifted by F exceeds 63 bits. */
#include "ptm_wires.h"
#include "texels8.h"

/* Eight texels per work-item in long8 and double8 values (why: texels8.h): written per texel, the
 * two divisions and the coefficient products were paired by SLP and the loop ran scalar. */

/* n / d for d > 0 rounded by DIV_ROUND, from the floor quotient q and remainder r, clamped to
 * lo..hi (the quotient wire), with *saturated set (-1) in the lanes whose rounded quotient left
 * that range. No integer division (a 64-bit idiv per texel ran the kernel at 80-100 Mpixel/s,
 * scalar), no branch. The floor quotient comes from a double division, corrected once by the
 * exact remainder:
 * - |n| < 2^62 and 0 < d < 2^59 (the host's width checks: num + F <= 63, det <= 60 bits), so
 *   |x| < 2^62 converts to a long, and x = fl(fl(n) / fl(d)) has relative error below 3 2^-53.
 * - Where the true floor Q lies in lo - 1 .. hi + 1 (|Q| <= 2^21 + 1: the config keeps F <= 20;
 *   the argument holds to F = 42, which the test exercises), |x - n/d| < 1, so
 *   floor(x) is Q - 1, Q or Q + 1, r = n - floor(x) d lies in -d .. 2d (exact in wrapping 64-bit
 *   arithmetic), and one step gives Q and 0 <= r < d exactly.
 * - Where Q >= hi + 2: below 2^51 the same error bound gives floor(x) >= Q - 1 >= hi + 1, and the
 *   step lowers q only when q > Q, so q stays above hi; from 2^51 up, floor(x) is above
 *   2^51 (1 - 2^-51) - 1, far above hi + 2, and one step either way keeps it there. Symmetrically
 *   where Q <= lo - 2. The rounding only adds 0 or 1 toward the side q is on, so the quotient
 *   saturates exactly when, and to the end where, the exact one does (tests/test_kernels_normals.py
 *   checks it against exact integers, ends and ties included). */
inline lv div_round_sat(lv n, lv d, long lo, long hi, lv *saturated) {
    const dv x = convert_double8(n) / convert_double8(d);
    lv q = convert_long8(x);          /* toward zero ... */
    q += x < convert_double8(q);      /* ... to the floor (the mask is -1 where x < q) */
    lv r = as_long8(as_ulong8(n) - as_ulong8(q) * as_ulong8(d));
    const lv below = r < 0, above = r >= d;
    q += below - above;
    r += (above & -d) | (below & d);
    const lv r2 = 2 * r; /* compared with d: r against half the divisor */
#if DIV_ROUND == TRN
    const lv up = (lv)0;
#elif DIV_ROUND == TRN_ZERO
    const lv up = (n < 0) & (r != 0);
#elif DIV_ROUND == RND
    const lv up = r2 >= d;
#elif DIV_ROUND == RND_ZERO
    const lv up = (r2 > d) | ((r2 == d) & (n < 0));
#elif DIV_ROUND == RND_INF
    const lv up = (r2 > d) | ((r2 == d) & (n >= 0));
#elif DIV_ROUND == RND_MIN_INF
    const lv up = r2 > d;
#else /* RND_CONV */
    const lv up = (r2 > d) | ((r2 == d) & ((q & 1) != 0));
#endif
    q -= up;
    *saturated |= (q > hi) | (q < lo);
    return q > hi ? (lv)hi : (q < lo ? (lv)lo : q);
}

/* floor(sqrt(t)) for 0 <= t < 2^52: the double root, corrected by one either way. */
inline lv isqrt_floor(lv t) {
    const dv x = convert_double8(t);
#if PTMSIM_POCL
    /* Lane by lane by clang's intrinsic, which SLP packs back into one vsqrtpd: sqrt() is a library
     * call PoCL never inlines. Other compilers need not know the intrinsic (Oclgrind does not). */
#define ROOT(k) __builtin_sqrt(x.s##k)
    lv s = convert_long8((dv)(ROOT(0), ROOT(1), ROOT(2), ROOT(3), ROOT(4), ROOT(5), ROOT(6), ROOT(7)));
#undef ROOT
#else
    /* OpenCL's double sqrt is correctly rounded (OpenCL C 1.2, 7.4); the corrections below need only
     * the root to within one either way. */
    lv s = convert_long8(sqrt(x));
#endif
    s += s * s > t;
    s -= (s + 1) * (s + 1) <= t;
    return s;
}

/* The normal-map byte of x (F fraction bits): RND(255 (x + 2^F) / 2^(F+1)), saturated. */
inline lv out_byte(lv x) {
    const lv v = (255 * (x + (1L << QUOT_FRAC)) + (1L << QUOT_FRAC)) >> (QUOT_FRAC + 1);
    return v < 0 ? (lv)0 : (v > 255 ? (lv)255 : v);
}

/* coef: 6 planes of n bytes (planes 0..4 used; CHANNELS 3: 18, an RGB PTM's channel-major); s: the
 * scale registers S0..S4; b: the biases (CHANNELS 3: three times them);
 * table: the root table (SQRT_TABLE); out: 3 planes; valid: 1 plane; sat: 1 plane, 1 where a
 * concave texel's quotient saturated (the host counts them: a counter updated atomically per
 * texel kept the loop scalar). Launched by kernels._normals.launch_by_8, each work-item evaluating 8
 * texels; every lane computes every wire and selects its outputs; a texel that is not concave
 * divides by 1 instead of its determinant. Built with QUOT_OUT=1 it also writes the quotients
 * u0, v0 and z as three int planes (u0, v0 0 where the texel is not concave, z 0 where it is not
 * valid): the diffuse-gain stage's and the specular unit's input (ptm_gain.cl, ptm_specular.cl). */
__kernel void normals(__global const uchar *coef, const long8 s, const int8 b, __global const long *table,
                      __global uchar *out, __global uchar *valid, __global uchar *sat, const int n
#if QUOT_OUT
                      , __global int *quot
#endif
                      ) {
    const int i0 = get_global_id(0) * 8, count = texels_at(i0, n);
#if CHANNELS == 3
    /* An RGB PTM: its 18 planes channel-major; the front end sums the channels' bytes of each
     * coefficient (u10) and takes off b = 3 x the file's bias (the host's bias3 registers): s11. */
#define CENTRED8(k) (load_bytes(coef + (k) * n, i0, count) + load_bytes(coef + (6 + (k)) * n, i0, count) \
                     + load_bytes(coef + (12 + (k)) * n, i0, count) - b.s##k)
#define COEF8(k) (CENTRED8(k) * s.s##k)
#else
#define COEF8(k) DECODED8(k)
#endif
    const lv a0 = COEF8(0);
    const lv a1 = COEF8(1);
    const lv a2 = COEF8(2);
    const lv a3 = COEF8(3);
    const lv a4 = COEF8(4);
#undef COEF8
    /* Each a_k fits 31 bits (coef_bits = 9 or 11 + scale bits <= 31, the config's validation), so their
     * products are 32 x 32 -> 64-bit multiplies (vpmuldq, one micro-op; vpmullq is three). */
#define MUL32(x, y) (convert_long8(convert_int8(x)) * convert_long8(convert_int8(y)))
    const lv det = 4 * MUL32(a0, a1) - MUL32(a2, a2);
    const lv nu = MUL32(a2, a4) - 2 * MUL32(a1, a3);
    const lv nv = MUL32(a2, a3) - 2 * MUL32(a0, a4);
#undef MUL32
    const lv concave = (det > 0) & (a0 < 0);
    const lv d = concave ? det : (lv)1;
    const long qmax = (1L << (QUOT_FRAC + 1)) - 1, qmin = -(1L << (QUOT_FRAC + 1));
    lv saturated = (lv)0;
    const lv qu = div_round_sat(nu << QUOT_FRAC, d, qmin, qmax, &saturated);
    const lv qv = div_round_sat(nv << QUOT_FRAC, d, qmin, qmax, &saturated);
    saturated &= concave;
    const lv r2 = qu * qu + qv * qv;
    const long one = 1L << (2 * QUOT_FRAC);
    const lv ok = concave & ~saturated & (r2 <= one);
    const lv t = ok ? one - r2 : (lv)0;
#if SQRT_TABLE
    const lv k = t >> (2 * QUOT_FRAC - SQRT_TABLE_BITS);
    const lv z = (lv)(table[k.s0], table[k.s1], table[k.s2], table[k.s3], table[k.s4], table[k.s5], table[k.s6],
                      table[k.s7]);
#elif SQRT_RND
    const lv z = (isqrt_floor(4 * t) + 1) >> 1;
#else
    const lv z = isqrt_floor(t);
#endif
    store_bytes(out, i0, count, convert_uchar8(ok ? out_byte(qu) : (lv)128));
    store_bytes(out + n, i0, count, convert_uchar8(ok ? out_byte(qv) : (lv)128));
    store_bytes(out + 2 * n, i0, count, convert_uchar8(ok ? out_byte(z) : (lv)255));
    store_bytes(valid, i0, count, convert_uchar8(-ok));
    store_bytes(sat, i0, count, convert_uchar8(-saturated));
#if QUOT_OUT
    store_ints(quot, i0, count, convert_int8(concave ? qu : (lv)0));
    store_ints(quot + n, i0, count, convert_int8(concave ? qv : (lv)0));
    store_ints(quot + 2 * n, i0, count, convert_int8(ok ? z : (lv)0));
#endif
}
