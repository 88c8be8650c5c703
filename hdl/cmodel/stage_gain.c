/* stage_gain.c: a C reference model of ptmsim's diffuse-gain stage (rtl_model.gain), one texel per call.
 *
 * What it models: docs/reflectance.md, "Fixed point: the diffuse-gain stage (`rtl_model.gain`)": the six
 * coefficients of an LRGB texel transformed about the normals datapath's quotients (u0, v0) with the
 * frame's gain register G (and omg = 2^FG - G), every wire of the section's table; rounding modes as
 * docs/datapath.md defines them (round on the exact value, then saturate). Written from the
 * documentation alone (no ptmsim code computing the stage's values was read).
 *
 * params (hdl/_cmodel_gain.py, c_params), in this order:
 *   0 sb          the scale registers' width (normals.scale_fmt.bits; unsigned)
 *   1 sf          the scale registers' fraction bits (normals.scale_fmt.frac_bits)
 *   2 F           the quotients' fraction bits (normals.quot_frac): u0, v0 are s(F + 2).F
 *   3 FG          gain_frac: G is u(7 + FG).FG, omg s(8 + FG).FG
 *   4 FT          term_frac: p3r, p4r, qr's fraction bits
 *   5 term_round  the rounding of p3, p4, q to FT fraction bits (list(Rounding).index: TRN=0, TRN_ZERO=1,
 *                 RND=2, RND_ZERO=3, RND_INF=4, RND_MIN_INF=5, RND_CONV=6)
 *   6 out_bits    the output words' width
 *   7 FO          out_frac: the output words' fraction bits
 *   8 out_round   the output words' rounding (numbered as term_round)
 *
 * in (one vector; hdl/_cmodel_stage.py's stage_io order): S_0..S_5 (scale registers, raw), b_0..b_5
 * (biases), G (gain register, raw), omg (one_minus_g, raw), c_0..c_5 (the texel's bytes), u0, v0 (the
 * quotients, raw s(F + 2).F), valid.
 *
 * out (the wire table's order): centred_0..5, coeffs_0..5, p3, p4, q, p3r, p4r, qr, curv_0..2, d3, d4, e5,
 * lin3, lin4, const5, out_0..5: 33 values, each a signed raw integer.
 *
 * Arithmetic: exact on int64_t. Every wire fits 60 bits (the params are refused otherwise), so every
 * product and sum of the table fits; the only step that could leave int64_t is the output words' left
 * shift (FO above a wire's fraction), and its saturation is decided before shifting, so no __int128 is
 * needed. '>>' of a negative value is never used: the model floors by division.
 */
#include <stdint.h>

#define N_OUT 33
#define HOST_BITS 60

/* floor(x / 2^s), s in 0..62 */
static int64_t floor_shift(int64_t x, int s)
{
    int64_t d = (int64_t)1 << s;
    int64_t q = x / d;
    if (x % d != 0 && x < 0)
        q -= 1;
    return q;
}

/* x (fraction `from`) narrowed to fraction `to` < `from` by the rounding mode `mode` (docs/datapath.md: q the
 * floor, r the dropped bits, h half an LSB); x unchanged when to >= from (the caller shifts or saturates). */
static int64_t round_to(int64_t x, int from, int to, int mode)
{
    if (to >= from)
        return x; /* the caller shifts (or saturates) */
    int s = from - to;
    int64_t d = (int64_t)1 << s;
    int64_t q = floor_shift(x, s);
    int64_t r = x - q * d; /* 0 <= r < d */
    int64_t h = d / 2;     /* s >= 1 */
    int up = 0;
    switch (mode) {
    case 0: up = 0; break;                                     /* TRN */
    case 1: up = (x < 0 && r != 0); break;                     /* TRN_ZERO */
    case 2: up = (r >= h); break;                              /* RND */
    case 3: up = (r > h || (r == h && x < 0)); break;          /* RND_ZERO */
    case 4: up = (r > h || (r == h && x >= 0)); break;         /* RND_INF */
    case 5: up = (r > h); break;                               /* RND_MIN_INF */
    case 6: up = (r > h || (r == h && (q & 1) != 0)); break;   /* RND_CONV */
    default: up = 0; break;
    }
    return q + up;
}

/* Exact left shift of a wire that cannot overflow (the table's widths are bounds). */
static int64_t lshift(int64_t x, int s)
{
    return x * ((int64_t)1 << s);
}

/* x (fraction `from`) requantised to s(bits).to: rounding, then SAT. */
static int64_t requant_sat(int64_t x, int from, int to, int mode, int bits)
{
    int64_t hi = ((int64_t)1 << (bits - 1)) - 1;
    int64_t lo = -((int64_t)1 << (bits - 1));
    if (to > from) {
        int s = to - from;
        /* x 2^s > hi  <=>  x > floor(hi / 2^s); x 2^s < lo  <=>  x < ceil(lo / 2^s) = -(2^(bits-1-s)) or 0 */
        int64_t hmax = s <= bits - 1 ? floor_shift(hi, s) : 0;
        int64_t lmin = s <= bits - 1 ? -((int64_t)1 << (bits - 1 - s)) : 0;
        if (x > hmax)
            return hi;
        if (x < lmin)
            return lo;
        return lshift(x, s);
    }
    int64_t y = round_to(x, from, to, mode);
    if (y > hi)
        return hi;
    if (y < lo)
        return lo;
    return y;
}

/* A value of fraction `from` taken to fraction `to` by `mode` (an exact left shift when to >= from). */
static int64_t term(int64_t x, int from, int to, int mode)
{
    return to >= from ? lshift(x, to - from) : round_to(x, from, to, mode);
}

int ptm_gain_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out);

int ptm_gain_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out)
{
    (void)table;
    int64_t sb = params[0], sf = params[1], F = params[2], FG = params[3], FT = params[4];
    int64_t term_round = params[5], out_bits = params[6], FO = params[7], out_round = params[8];

    /* The section's ranges and preconditions. */
    if (sb < 1 || sb > 20 || sf < 0 || sf > sb || F < 1 || F > 20 || FG < 1 || FG > 16 || FT < 0 || FT > 40
        || term_round < 0 || term_round > 6 || out_bits < 8 || out_bits > HOST_BITS || FO < 0 || FO > 40
        || out_round < 0 || out_round > 6 || FT + FG < sf)
        return -1;
    if (12 + sb + F > HOST_BITS || 13 + sb + 2 * F > HOST_BITS || 14 + sb - sf + FT > HOST_BITS
        || 16 + sb + FG > HOST_BITS || 22 + sb - sf + FT + FG > HOST_BITS)
        return -1;

    const int64_t *S = in, *b = in + 6;
    int64_t G = in[12], omg = in[13];
    const int64_t *c = in + 14;
    int64_t u0 = in[20], v0 = in[21], valid = in[22];

    int64_t centred[6], a[6];
    int k = 0;
    for (int i = 0; i < 6; i++) {
        centred[i] = c[i] - b[i];
        out[k++] = centred[i];
    }
    for (int i = 0; i < 6; i++) {
        a[i] = centred[i] * S[i]; /* s(9 + sb).sf */
        out[k++] = a[i];
    }
    /* p3, p4: fraction sf + F; q: fraction sf + 2F */
    int64_t p3 = 2 * a[0] * u0 + a[2] * v0;
    int64_t p4 = 2 * a[1] * v0 + a[2] * u0;
    int64_t q = a[0] * u0 * u0 + a[1] * v0 * v0 + a[2] * u0 * v0;
    out[k++] = p3;
    out[k++] = p4;
    out[k++] = q;
    int tr = (int)term_round;
    int64_t p3r = term(p3, (int)(sf + F), (int)FT, tr);
    int64_t p4r = term(p4, (int)(sf + F), (int)FT, tr);
    int64_t qr = term(q, (int)(sf + 2 * F), (int)FT, tr);
    out[k++] = p3r;
    out[k++] = p4r;
    out[k++] = qr;
    int64_t curv[3];
    for (int i = 0; i < 3; i++) {
        curv[i] = G * a[i]; /* fraction sf + FG */
        out[k++] = curv[i];
    }
    int64_t d3 = omg * p3r, d4 = omg * p4r, e5 = omg * qr; /* fraction FT + FG */
    out[k++] = d3;
    out[k++] = d4;
    out[k++] = e5;
    int al = (int)(FT + FG - sf); /* >= 0 */
    int64_t lin3 = lshift(a[3], al) + d3;
    int64_t lin4 = lshift(a[4], al) + d4;
    int64_t const5 = lshift(a[5], al) - e5;
    out[k++] = lin3;
    out[k++] = lin4;
    out[k++] = const5;

    int ob = (int)out_bits, fo = (int)FO, orr = (int)out_round;
    if (valid) {
        int fc = (int)(sf + FG), fl = (int)(FT + FG);
        for (int i = 0; i < 3; i++)
            out[k++] = requant_sat(curv[i], fc, fo, orr, ob);
        out[k++] = requant_sat(lin3, fl, fo, orr, ob);
        out[k++] = requant_sat(lin4, fl, fo, orr, ob);
        out[k++] = requant_sat(const5, fl, fo, orr, ob);
    } else {
        for (int i = 0; i < 6; i++)
            out[k++] = requant_sat(a[i], (int)sf, fo, orr, ob);
    }
    return k;
}
