/* The specular unit's C reference model: docs/reflectance.md, "Fixed point: the specular unit
 * (`rtl_model.specular`)", every texel wire of its table for one vector.  Written from that section
 * (and docs/datapath.md's notation and rounding modes) alone; it shares no code with ptmsim's stage
 * model, oracle or kernel.
 *
 *   int ptm_specular_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out);
 *
 * params (hdl._cmodel_specular.c_params), in this order:
 *   [0] F    normals.quot_frac (1..20): u0, v0 are s(F + 2).F, z is u(F + 1).F
 *   [1] FH   half_frac (4..20): h_x, h_y, h_z are s(FH + 2).FH
 *   [2] D    dot_frac (2..20): ndoth is u(D + 1).D
 *   [3] dot_round, as list(rtl_model.Rounding).index (TRN 0, TRN_ZERO 1, RND 2, RND_ZERO 3, RND_INF 4,
 *       RND_MIN_INF 5, RND_CONV 6)
 *   [4] power: 0 a table (ROM), 1 squaring
 *   [5] k    table_bits (1..16; read for a table only)
 *   [6] P    pow_frac (1..20): pow is u(P + 1).P
 *   [7] pow_round (squaring's products; same numbering)
 *   [8] FK   coef_frac (1..16): KD, KS are u(7 + FK).FK
 *
 * in (one vector, the golden set's files in hdl._cmodel_stage.stage_io order):
 *   h_x, h_y, h_z, KD, KS, [n: squaring only, u11], u0, v0, z, valid, D_0, D_1, D_2
 * table: the case's ROM, 2^k + 1 entries u(1 + P).P (pow_table_NNN); NULL for squaring.
 * out (the wire table's order):
 *   dot, ndoth, [index: table only], pow, spec, mix_0, mix_1, mix_2, out_0, out_1, out_2
 * Returns the count written (11 for a table, 10 for squaring), -1 for params it does not accept.
 *
 * Arithmetic: exact on int64_t.  The widest value is mix, u(17 + FK + P) <= 53 bits; the widest
 * product is dot's, (F + 2) + (FH + 2) <= 44 bits, or squaring's 2P + 2 <= 42: no __int128 needed.
 * `>>` of a negative value is implementation-defined in C, so floors are taken by division.
 *
 * Invalid texels (valid = 0): out_c = RND(KD D_c / 2^FK), SAT 255, as the doc says; the golden sets
 * show the other wires (dot .. mix) computed from the inputs exactly as on a valid texel.
 */
#include <stdint.h>

enum { TRN, TRN_ZERO, RND, RND_ZERO, RND_INF, RND_MIN_INF, RND_CONV, N_MODES };

/* floor(x / 2^s), s >= 1, without `>>` of a negative value */
static int64_t floor_shift(int64_t x, int s)
{
    int64_t d = (int64_t)1 << s;
    int64_t q = x / d; /* truncates toward zero */
    if (x % d != 0 && x < 0)
        q -= 1;
    return q;
}

/* x (raw, `from` fraction bits) to `to` fraction bits with `mode`, on the exact value (docs/datapath.md:
 * q = floor, r the dropped bits, h half an LSB, result q + up); zeros appended when to >= from. */
static int64_t requant(int64_t x, int from, int to, int mode)
{
    int s = from - to;
    int64_t q, r, h;
    int up = 0;
    if (s <= 0)
        return x * ((int64_t)1 << -s);
    q = floor_shift(x, s);
    r = x - q * ((int64_t)1 << s);
    h = (int64_t)1 << (s - 1);
    switch (mode) {
    case TRN: up = 0; break;
    case TRN_ZERO: up = x < 0 && r != 0; break;
    case RND: up = r >= h; break;
    case RND_ZERO: up = r > h || (r == h && x < 0); break;
    case RND_INF: up = r > h || (r == h && x >= 0); break;
    case RND_MIN_INF: up = r > h; break;
    case RND_CONV: up = r > h || (r == h && (q & 1)); break;
    default: up = 0; break;
    }
    return q + up;
}

static int64_t sat_u8(int64_t v)
{
    return v > 255 ? 255 : v < 0 ? 0 : v;
}

int ptm_specular_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out)
{
    int F = (int)params[0], FH = (int)params[1], D = (int)params[2], dot_round = (int)params[3];
    int power = (int)params[4], K = (int)params[5], P = (int)params[6], pow_round = (int)params[7];
    int FK = (int)params[8];
    int squaring, c, w = 0, i;
    int64_t hx, hy, hz, KD, KS, n = 0, u0, v0, z, valid, dc[3];
    int64_t dot, ndoth, one_d, powv, spec, mix[3];

    if (F < 1 || F > 20 || FH < 4 || FH > 20 || D < 2 || D > 20 || P < 1 || P > 20 || FK < 1 || FK > 16)
        return -1;
    if (dot_round < 0 || dot_round >= N_MODES || pow_round < 0 || pow_round >= N_MODES)
        return -1;
    if (power != 0 && power != 1)
        return -1;
    squaring = power == 1;
    if (!squaring && (K < 1 || K > 16 || table == 0))
        return -1;

    i = 0;
    hx = in[i++];
    hy = in[i++];
    hz = in[i++];
    KD = in[i++];
    KS = in[i++];
    if (squaring)
        n = in[i++];
    u0 = in[i++];
    v0 = in[i++];
    z = in[i++];
    valid = in[i++];
    for (c = 0; c < 3; c++)
        dc[c] = in[i++];

    /* dot, s(F + FH + 5).(F + FH): exact */
    dot = u0 * hx + v0 * hy + z * hz;
    out[w++] = dot;

    /* ndoth, u(D + 1).D: dot_round to D bits; below 0 is 0 (no event), above 1 SAT to 1 */
    one_d = (int64_t)1 << D;
    ndoth = requant(dot, F + FH, D, dot_round);
    if (ndoth < 0)
        ndoth = 0;
    if (ndoth > one_d)
        ndoth = one_d;
    out[w++] = ndoth;

    if (!squaring) {
        /* index, u(k + 1): ndoth to k fraction bits, TRN (a left shift when k > D); pow = entry[index] */
        int64_t index = requant(ndoth, D, K, TRN);
        out[w++] = index;
        powv = table[index];
    } else {
        /* x = ndoth to P bits (pow_round); r = 1; n's bits from the lowest: if b, r = round(r x);
         * x = round(x x) while higher bits remain; each product u(2P + 2).2P back to P by pow_round */
        int64_t x = requant(ndoth, D, P, pow_round);
        int64_t r = (int64_t)1 << P;
        int64_t m = n;
        while (m > 0) {
            if (m & 1)
                r = requant(r * x, 2 * P, P, pow_round);
            m >>= 1;
            if (m > 0)
                x = requant(x * x, 2 * P, P, pow_round);
        }
        powv = r;
    }
    out[w++] = powv;

    /* spec, u(17 + FK + P).(FK + P) = 255 KS pow, exact */
    spec = 255 * KS * powv;
    out[w++] = spec;

    /* mix_c = KD D_c 2^P + spec, exact */
    for (c = 0; c < 3; c++) {
        mix[c] = KD * dc[c] * ((int64_t)1 << P) + spec;
        out[w++] = mix[c];
    }

    /* out_c, u8: mix_c to an integer, RND (half up), SAT 255; an invalid texel: RND(KD D_c / 2^FK) */
    for (c = 0; c < 3; c++) {
        int64_t v = valid ? requant(mix[c], FK + P, 0, RND) : requant(KD * dc[c], FK, 0, RND);
        out[w++] = sat_u8(v);
    }
    return w;
}
