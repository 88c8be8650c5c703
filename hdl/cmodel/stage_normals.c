/* stage_normals.c: a C reference model of the normals datapath (docs/reflectance.md,
 * "Fixed point: the normals datapath (`rtl_model.normals`)"): one texel's every wire, from its
 * coefficient bytes and the per-PTM scale and bias registers.
 *
 * Written from that section of the docs alone (and docs/datapath.md's rounding modes); it shares
 * no code with ptmsim's stage model, its oracle, its kernel or its golden writer.
 *
 * Interface (hdl/_cmodel_stage.py):
 *   int ptm_normals_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out);
 *
 * params (hdl/_cmodel_normals.py, c_params), in this order:
 *   [0] scale_bits   sb, the unsigned scale registers' total bits (1..20)
 *   [1] scale_frac   the scale registers' fraction bits (the coefficients' fraction; raw values
 *                    only here, so it changes no computed integer)
 *   [2] quot_frac    F (1..20)
 *   [3] div_round    the quotients' rounding, rtl_model.Rounding's index (TRN=0 .. RND_CONV=6)
 *   [4] sqrt         0 exact, 1 table
 *   [5] sqrt_round   the exact root's rounding: TRN (0) or RND (2); ignored by the table
 *   [6] sqrt_table_bits  k (1..min(2F, 20) for the table; ignored by the exact root)
 *   [7] channels     1 (an LRGB PTM's luminance) or 3 (an RGB PTM's channels summed)
 *   Refused (-1): anything outside those ranges, or 2 cb + 1 + F > 63 (cb = cw + sb).
 *
 * in (stage_io's order), channels 1 (15 values):
 *   c_0..4 (in_coef_0..4, u8), S_0..4 (reg_scale_0..4, raw), b_0..4 (reg_bias_0..4, u8)
 * channels 3 (30 values):
 *   per coefficient i = 0..4 its three channels' bytes (in_coef_b_i, in_coef_g_i, in_coef_r_i: summed,
 *   so their order within i does not matter), then S_0..4, b_0..4, bias3_0..4 (reg_bias3_i = 3 b_i)
 * table: unused (NULL); the root table is fixed by the config, and its one entry a texel reads is
 *   computed here as the doc defines it (the nearest root of index x 2^(2F - k)).
 *
 * out (the wire table's order, lanes flattened): [sum_0..4 (channels 3 only)], centred_0..4,
 *   coeffs_0..4, det, num_0, num_1, concave, quot_0, quot_1, r2, valid, z, out_0..2:
 *   22 values (channels 1) or 27 (channels 3).
 *
 * Arithmetic: exact on int64_t. |a_i| < 2^(cb - 1), so the products fit 2 cb <= 62 bits and the
 * shifted numerator num 2^F fits 2 cb + F <= 62 bits (the host precondition 2 cb + 1 + F <= 63);
 * no __int128 is needed. The rounding compares r against d - r (never 2 r, which could pass 2^63).
 * No right shift of a negative value: floors are by division.
 */
#include <stdint.h>

#define N_COEF 5

/* floor(a / b) for b > 0 */
static int64_t floor_div(int64_t a, int64_t b)
{
    int64_t q = a / b;
    if ((a % b) != 0 && a < 0)
        q -= 1;
    return q;
}

/* floor(sqrt(x)) for 0 <= x < 2^62, bit by bit (the digit recurrence) */
static int64_t isqrt(int64_t x)
{
    uint64_t v = (uint64_t)x, res = 0, bit = (uint64_t)1 << 62;
    while (bit > v)
        bit >>= 2;
    while (bit != 0) {
        if (v >= res + bit) {
            v -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return (int64_t)res;
}

/* the nearest root of y >= 0: floor((floor(sqrt(4 y)) + 1) / 2) (no tie: 4 y is even) */
static int64_t nearest_root(int64_t y)
{
    return (isqrt(4 * y) + 1) / 2;
}

/* n / d rounded by mode (docs/datapath.md, on the exact value), d > 0 */
static int64_t div_round(int64_t n, int64_t d, int mode)
{
    int64_t q = floor_div(n, d);
    int64_t r = n - q * d;      /* 0 <= r < d */
    int64_t other = d - r;      /* 2 r against d is r against d - r */
    int up = 0;
    switch (mode) {
    case 0: up = 0; break;                                                  /* TRN */
    case 1: up = (n < 0 && r != 0); break;                                  /* TRN_ZERO */
    case 2: up = (r >= other); break;                                       /* RND */
    case 3: up = (r > other) || (r == other && n < 0); break;               /* RND_ZERO */
    case 4: up = (r > other) || (r == other && n >= 0); break;              /* RND_INF */
    case 5: up = (r > other); break;                                        /* RND_MIN_INF */
    case 6: up = (r > other) || (r == other && (q & 1) != 0); break;        /* RND_CONV */
    default: up = 0; break;
    }
    return q + up;
}

static int64_t clamp(int64_t x, int64_t lo, int64_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* the normal-map byte of x (F fraction bits): floor((255 (x + 2^F) + 2^F) / 2^(F+1)), SAT to u8 */
static int64_t to_byte(int64_t x, int f)
{
    int64_t one = (int64_t)1 << f;
    return clamp(floor_div(255 * (x + one) + one, 2 * one), 0, 255);
}

int ptm_normals_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out)
{
    int64_t sb = params[0];
    int64_t f = params[2];
    int64_t dmode = params[3];
    int64_t sqrt_mode = params[4];
    int64_t sqrt_round = params[5];
    int64_t k = params[6];
    int64_t channels = params[7];
    int64_t cw, cb, a[N_COEF], centred[N_COEF], det, nu, nv, d, lu, lv, qmax, r2, one2, t, z;
    int concave, sat, valid, n = 0, i;

    (void)table;
    if (channels != 1 && channels != 3)
        return -1;
    if (sb < 1 || sb > 20 || f < 1 || f > 20 || dmode < 0 || dmode > 6 || (sqrt_mode != 0 && sqrt_mode != 1))
        return -1;
    if (sqrt_mode == 0 && sqrt_round != 0 && sqrt_round != 2)
        return -1;
    if (sqrt_mode == 1 && (k < 1 || k > 2 * f || k > 20))
        return -1;
    cw = channels == 1 ? 9 : 11;
    cb = cw + sb;
    if (2 * cb + 1 + f > 63)
        return -1;

    if (channels == 1) {
        /* in: c[5], S[5], b[5] */
        for (i = 0; i < N_COEF; i++)
            centred[i] = in[i] - in[10 + i];                        /* s9, exact */
        for (i = 0; i < N_COEF; i++)
            out[n++] = centred[i];
    } else {
        /* in: (3 channels) x 5, S[5], b[5], bias3[5] */
        int64_t sum[N_COEF];
        for (i = 0; i < N_COEF; i++)
            sum[i] = in[3 * i] + in[3 * i + 1] + in[3 * i + 2];     /* u10, exact */
        for (i = 0; i < N_COEF; i++)
            centred[i] = sum[i] - in[25 + i];                       /* s11, exact */
        for (i = 0; i < N_COEF; i++)
            out[n++] = sum[i];
        for (i = 0; i < N_COEF; i++)
            out[n++] = centred[i];
    }
    {
        const int64_t *scale = channels == 1 ? in + 5 : in + 15;
        for (i = 0; i < N_COEF; i++) {
            a[i] = centred[i] * scale[i];                           /* s(cw + sb), exact */
            out[n++] = a[i];
        }
    }

    det = 4 * a[0] * a[1] - a[2] * a[2];
    nu = a[2] * a[4] - 2 * a[1] * a[3];
    nv = a[2] * a[3] - 2 * a[0] * a[4];
    concave = det > 0 && a[0] < 0;
    out[n++] = det;
    out[n++] = nu;
    out[n++] = nv;
    out[n++] = concave;

    /* quotients: rounded first, then saturated to s(F + 2).F */
    d = concave ? det : 1;
    qmax = ((int64_t)1 << (f + 1)) - 1;
    lu = div_round(nu * ((int64_t)1 << f), d, (int)dmode);
    lv = div_round(nv * ((int64_t)1 << f), d, (int)dmode);
    sat = (lu < -qmax - 1 || lu > qmax || lv < -qmax - 1 || lv > qmax);
    lu = clamp(lu, -qmax - 1, qmax);
    lv = clamp(lv, -qmax - 1, qmax);
    out[n++] = lu;
    out[n++] = lv;

    r2 = lu * lu + lv * lv;                                         /* u(2F + 4).2F, exact */
    one2 = (int64_t)1 << (2 * f);
    valid = concave && !sat && r2 <= one2;
    out[n++] = r2;
    out[n++] = valid;

    t = valid ? one2 - r2 : 0;
    if (sqrt_mode == 0) {
        z = sqrt_round == 0 ? isqrt(t) : nearest_root(t);
    } else {
        int64_t step = (int64_t)1 << (2 * f - k);
        int64_t index = t / step;                                   /* t >= 0: the floor */
        z = nearest_root(index * step);
    }
    out[n++] = z;

    if (valid) {
        out[n++] = to_byte(lu, (int)f);
        out[n++] = to_byte(lv, (int)f);
        out[n++] = to_byte(z, (int)f);
    } else {
        out[n++] = 128;                                             /* the flat normal */
        out[n++] = 128;
        out[n++] = 255;
    }
    return n;
}
