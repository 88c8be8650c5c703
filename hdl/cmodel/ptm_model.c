/* ptm_model.c: see ptm_model.h. Every operation is exact integer arithmetic on int64_t (every value of
 * every datapath here fits: the validation bounds every wire, accumulators and products included, by 60
 * bits), and every rounding is docs/datapath.md's: round on the exact value, then wrap or saturate. */
#include "ptm_model.h"

/* floor(x / 2^s), s > 0: C's >> of a negative value is implementation-defined, so written out */
static int64_t floor_shift(int64_t x, int s) {
    int64_t d = (int64_t)1 << s;
    int64_t q = x / d;
    return (x % d != 0 && x < 0) ? q - 1 : q;
}

/* x / d rounded to an integer by mode (d > 0): the floor and the remainder decide */
static int64_t round_div(int64_t x, int64_t d, int mode) {
    int64_t fl = x / d, rem = x % d;
    if (rem < 0) { fl -= 1; rem += d; }   /* floor, and 0 <= rem < d */
    if (mode == PTM_TRN) return fl;
    if (mode == PTM_TRN_ZERO) return (x < 0 && rem != 0) ? fl + 1 : fl;
    if (mode == PTM_RND) return 2 * rem >= d ? fl + 1 : fl;
    if (2 * rem != d) return 2 * rem > d ? fl + 1 : fl;   /* the other modes differ on ties only */
    switch (mode) {
    case PTM_RND_ZERO: return x < 0 ? fl + 1 : fl;        /* toward zero */
    case PTM_RND_INF: return x > 0 ? fl + 1 : fl;         /* away from zero */
    case PTM_RND_MIN_INF: return fl;                      /* toward minus infinity */
    default: return (fl & 1) ? fl + 1 : fl;               /* PTM_RND_CONV: to even */
    }
}

/* x / 2^s rounded (s >= 0; s = 0: x itself). Every x here is below 2^60 in magnitude (the wire tables
 * bound every width by 60 bits), so for s >= 62, x / 2^s lies within +-1/4, where no mode has a tie and
 * each gives what it gives at s = 62 (0, or -1 for the floor of a negative x): s is clamped there, as
 * the RTL clamps its run-time shift (a shift of 63 or more is undefined in C). */
static int64_t round_shift(int64_t x, int s, int mode) {
    if (s <= 0) return x;
    return round_div(x, (int64_t)1 << (s > 62 ? 62 : s), mode);
}

/* x into bits (signed or not) by overflow */
static int64_t fit(int64_t x, int bits, int is_signed, int ovf) {
    int64_t lo = is_signed ? -((int64_t)1 << (bits - 1)) : 0;
    int64_t hi = is_signed ? ((int64_t)1 << (bits - 1)) - 1 : ((int64_t)1 << bits) - 1;
    if (ovf == PTM_SAT_SYM && is_signed) lo += 1;
    if (x >= lo && x <= hi) return x;
    if (ovf != PTM_WRAP) return x < lo ? lo : hi;
    uint64_t m = ((uint64_t)1 << bits) - 1, u = (uint64_t)x & m;
    if (is_signed && u > (uint64_t)hi) return (int64_t)u - ((int64_t)1 << bits);
    return (int64_t)u;
}

/* round first (moving the binary point), then wrap or saturate: the doc's requantise. A left shift that
 * leaves int64_t (a drawn config's accumulator moved up by many bits) is decided without it: wrapping keeps
 * the low bits, which an unsigned shift gives exactly; a saturating destination (at most 62 bits) is
 * passed long before int64_t's ends, so the sign alone says which end. */
static int64_t requant(int64_t x, int src_frac, int bits, int frac, int is_signed, int mode, int ovf) {
    int k = frac - src_frac;
    if (k <= 0) return fit(round_shift(x, -k, mode), bits, is_signed, ovf);
    if (ovf == PTM_WRAP) return k >= bits ? 0 : fit((int64_t)((uint64_t)x << k), bits, is_signed, ovf);
    if (x != 0 && (k >= 62 || (x > 0 ? x : -x) > (INT64_MAX >> k)))
        return fit(x > 0 ? INT64_MAX : INT64_MIN + 1, bits, is_signed, ovf);
    return fit(x * ((int64_t)1 << k), bits, is_signed, ovf);
}

static int64_t sat16(int64_t x) { return x < -32768 ? -32768 : (x > 32767 ? 32767 : x); }
static int64_t clamp(int64_t x, int64_t lo, int64_t hi) { return x < lo ? lo : (x > hi ? hi : x); }

int ptm_inputs(const ptm_config *cfg) {
    switch (cfg->arch) {
    case PTM_MMX16: return 9 + 14;
    case PTM_VLSI_TEXEL: return 9 + 14;
    default: return 9 + 8;
    }
}

/* PMADDWD pairs, PADDD, PSUBD (both wrap), PSRAD F, PACKSSDW: mmx and mmx-wide up to lum16 */
static int lum_mmx(const int64_t *c, const int64_t *fr, int64_t *o, int64_t *lum16) {
    int n = 0, i;
    int64_t f = fr[0], k = fr[7], pairs[3], acc, lum_acc, lum32;
    const int64_t *w = fr + 1;
    for (i = 0; i < 6; i++) o[n++] = c[i];                 /* coeff_words */
    for (i = 0; i < 3; i++) pairs[i] = fit(c[2 * i] * w[2 * i] + c[2 * i + 1] * w[2 * i + 1], 32, 1, PTM_WRAP);
    for (i = 0; i < 3; i++) o[n++] = pairs[i];             /* madd_pairs */
    acc = fit(pairs[0] + pairs[1] + pairs[2], 32, 1, PTM_WRAP);
    lum_acc = fit(acc - k, 32, 1, PTM_WRAP);
    lum32 = f > 0 ? floor_shift(lum_acc, (int)f) : lum_acc;
    *lum16 = sat16(lum32);
    o[n++] = acc; o[n++] = lum_acc; o[n++] = lum32; o[n++] = *lum16;
    return n;
}

int ptm_texel(const ptm_config *cfg, const int64_t *in, int64_t *out) {
    const int64_t *c = in, *rgb = in + 6, *fr = in + 9;
    int n = 0, i;
    switch (cfg->arch) {
    case PTM_MMX: {
        int64_t lum16, l8;
        n = lum_mmx(c, fr, out, &lum16);
        l8 = clamp(lum16, 0, 255);                          /* PACKUSWB */
        out[n++] = l8;
        for (i = 0; i < 3; i++) out[n + i] = (rgb[i] * l8) & 0xFFFF;          /* PMULLW */
        for (i = 0; i < 3; i++) out[n + 3 + i] = out[n + i] >> 8;            /* PSRLW 8 */
        for (i = 0; i < 3; i++) out[n + 6 + i] = clamp(out[n + 3 + i], 0, 255);
        return n + 9;
    }
    case PTM_MMX_WIDE: {
        int64_t lum16, pos, x2, words[3], prods[3], rnd[3];
        n = lum_mmx(c, fr, out, &lum16);
        pos = lum16 > 0 ? lum16 : 0;                        /* PMAXSW 0 */
        x2 = pos << 1;                                      /* PSLLW 1 */
        out[n++] = pos; out[n++] = x2;
        for (i = 0; i < 3; i++) words[i] = rgb[i] * 257;    /* PUNPCKLBW with itself */
        for (i = 0; i < 3; i++) prods[i] = (words[i] * x2) >> 16;                 /* PMULHUW: both >= 0 */
        for (i = 0; i < 3; i++) rnd[i] = (prods[i] + 1) >> 1;                      /* PAVGW 0 */
        for (i = 0; i < 3; i++) out[n++] = words[i];
        for (i = 0; i < 3; i++) out[n++] = prods[i];
        for (i = 0; i < 3; i++) out[n++] = rnd[i];
        for (i = 0; i < 3; i++) out[n++] = clamp(rnd[i], 0, 255);
        return n;
    }
    case PTM_MMX16: {
        const int64_t *w = fr + 1, *bias = fr + 7;
        int64_t f = fr[0], half = fr[13], centred[6], shifted[6], terms[6], a0, a1, b0, b1, acc, lum16, l8;
        for (i = 0; i < 6; i++) out[n++] = c[i];                               /* coeff_words */
        for (i = 0; i < 6; i++) centred[i] = fit(c[i] - bias[i], 16, 1, PTM_WRAP);   /* PSUBW */
        for (i = 0; i < 6; i++) shifted[i] = fit((centred[i] & 0xFFFF) << 7, 16, 1, PTM_WRAP);  /* PSLLW 7 */
        for (i = 0; i < 6; i++) terms[i] = floor_shift(shifted[i] * w[i], 16);  /* PMULHW */
        a0 = sat16(terms[0] + terms[4]); a1 = sat16(terms[1] + terms[5]);      /* PADDSW, register order */
        b0 = sat16(a0 + terms[2]); b1 = sat16(a1 + terms[3]);
        acc = sat16(sat16(b0 + b1) + half);
        lum16 = f - 9 > 0 ? floor_shift(acc, (int)(f - 9)) : acc;             /* PSRAW F - 9 */
        l8 = clamp(lum16, 0, 255);
        for (i = 0; i < 6; i++) out[n++] = centred[i];
        for (i = 0; i < 6; i++) out[n++] = shifted[i];
        for (i = 0; i < 6; i++) out[n++] = terms[i];
        out[n++] = acc; out[n++] = lum16; out[n++] = l8;
        for (i = 0; i < 3; i++) out[n + i] = (rgb[i] * l8) & 0xFFFF;
        for (i = 0; i < 3; i++) out[n + 3 + i] = out[n + i] >> 8;
        for (i = 0; i < 3; i++) out[n + 6 + i] = clamp(out[n + 3 + i], 0, 255);
        return n + 9;
    }
    case PTM_VLSI:
    case PTM_VLSI_TEXEL: {
        int lb = cfg->lum_int_bits + cfg->lum_frac_bits, lf = cfg->lum_frac_bits;
        int64_t acc = 0, lum;
        if (cfg->arch == PTM_VLSI) {
            const int64_t *w = fr + 1;
            int64_t f = fr[0], k = fr[7], sum = 0;
            for (i = 0; i < 6; i++) {
                out[n] = round_shift(c[i] * w[i], cfg->drop, cfg->product_round);    /* products */
                sum += out[n++];
            }
            acc = fit(sum - k, cfg->acc_bits, 1, cfg->acc_overflow);
            lum = requant(acc, (int)f - cfg->drop, lb, lf, 0, cfg->lum_round, cfg->lum_overflow);
        } else {
            const int64_t *light = fr, *scale = fr + 2, *bias = fr + 8;
            int64_t terms[6], centred[6], coeffs[6], sum = 0;
            int sq = 2 * cfg->light_frac;
            terms[0] = requant(light[0] * light[0], sq, cfg->term_bits, cfg->term_frac, 1, cfg->term_round, PTM_SAT);
            terms[1] = requant(light[1] * light[1], sq, cfg->term_bits, cfg->term_frac, 1, cfg->term_round, PTM_SAT);
            terms[2] = requant(light[0] * light[1], sq, cfg->term_bits, cfg->term_frac, 1, cfg->term_round, PTM_SAT);
            terms[3] = requant(light[0], cfg->light_frac, cfg->term_bits, cfg->term_frac, 1, cfg->term_round, PTM_SAT);
            terms[4] = requant(light[1], cfg->light_frac, cfg->term_bits, cfg->term_frac, 1, cfg->term_round, PTM_SAT);
            terms[5] = (int64_t)1 << cfg->term_frac;
            for (i = 0; i < 6; i++) out[n++] = terms[i];
            for (i = 0; i < 6; i++) out[n++] = centred[i] = c[i] - bias[i];
            for (i = 0; i < 6; i++)
                out[n++] = coeffs[i] = requant(centred[i] * scale[i], cfg->scale_frac, cfg->coef_bits, cfg->coef_frac, 1,
                                               cfg->coef_round, PTM_SAT);
            for (i = 0; i < 6; i++) {
                out[n] = requant(coeffs[i] * terms[i], cfg->coef_frac + cfg->term_frac, cfg->pfmt_bits, cfg->pfmt_frac, 1,
                                 cfg->product_round, PTM_SAT);
                sum += out[n++];
            }
            acc = fit(sum, cfg->acc_bits, 1, cfg->acc_overflow);
            lum = requant(acc, cfg->pfmt_frac, lb, lf, 0, cfg->lum_round, cfg->lum_overflow);
        }
        out[n++] = acc;
        out[n++] = lum;
        for (i = 0; i < 3; i++) out[n + i] = rgb[i] * lum;                 /* color_product, exact */
        for (i = 0; i < 3; i++) {
            int64_t p = out[n + i];
            out[n + 3 + i] = cfg->color_div255
                ? clamp(round_div(p, (int64_t)255 << lf, cfg->color_round), 0, 255)
                : requant(p, lf + 8, 8, 0, 0, cfg->color_round, PTM_SAT);
        }
        return n + 6;
    }
    default:
        return -1;
    }
}
