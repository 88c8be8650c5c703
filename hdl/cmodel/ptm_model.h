/* ptm_model.h: ptmsim's C reference model of the evaluation datapaths (docs/cmodel.md).
 *
 * One call per texel returns every texel wire of the datapath's wire table, in the table's order, lanes
 * flattened, as the RTL's exp_* ports and the golden sets' files hold them (raw integers; a signed wire's
 * value is negative where it is). The frame registers come in as inputs, as the RTL takes them: the model
 * is the datapath, not the host's choice of frame constants (ptmsim computes those: golden sets hold them).
 * Written from docs/datapath.md by way of its naive scalar oracle (rtl_model/_scalar.py); it shares no code
 * with ptmsim's stage models. C99, no dependencies; ptm_dpi.c wraps it for SystemVerilog's DPI-C. */
#ifndef PTM_MODEL_H
#define PTM_MODEL_H

#include <stdint.h>

enum ptm_arch { PTM_MMX, PTM_MMX_WIDE, PTM_MMX16, PTM_VLSI, PTM_VLSI_TEXEL };
/* rtl_model.Rounding and rtl_model.Overflow, in their order */
enum ptm_rounding { PTM_TRN, PTM_TRN_ZERO, PTM_RND, PTM_RND_ZERO, PTM_RND_INF, PTM_RND_MIN_INF, PTM_RND_CONV };
enum ptm_overflow { PTM_WRAP, PTM_SAT, PTM_SAT_SYM };

/* A datapath config, every width resolved (ptmsim writes one per config: hdl.c_model). */
typedef struct {
    int arch;
    /* vlsi: the weight bits, the product's bits and the bits a product drops (weight_bits + 8 - product_bits) */
    int weight_bits, product_bits, drop;
    int product_round;
    int acc_bits, acc_overflow;                /* vlsi, vlsi-texel */
    int lum_int_bits, lum_frac_bits, lum_round, lum_overflow;
    int color_div255, color_round;             /* vlsi, vlsi-texel: /255 exactly (1) or >> 8 (0) */
    /* vlsi-texel: light_fmt's fraction bits; term_fmt, coef_fmt, product_fmt; scale_fmt's fraction bits */
    int light_frac, term_bits, term_frac, term_round;
    int scale_frac, coef_bits, coef_frac, coef_round;
    int pfmt_bits, pfmt_frac;
} ptm_config;

/* The inputs of one texel, in this order:
 *   coeff[6] (u8), rgb[3] (u8), then
 *   mmx, mmx-wide, vlsi: weight_shift, weights[6], bias_constant;
 *   mmx16: weight_shift, weights[6], bias[6], round_offset;
 *   vlsi-texel: light[2] (raw, light_fmt), scale[6] (raw, scale_fmt), bias[6].
 * Returns how many values it wrote into out (every texel wire, lanes flattened), or -1 for an unknown arch. */
#ifdef __cplusplus
extern "C" {
#endif
int ptm_inputs(const ptm_config *cfg);
int ptm_texel(const ptm_config *cfg, const int64_t *in, int64_t *out);
#ifdef __cplusplus
}
#endif

#endif
