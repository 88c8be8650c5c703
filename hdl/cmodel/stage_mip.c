/* stage_mip.c: the byte mip-map datapath (docs/mipmaps.md, "The byte way as a datapath"), written
 * from that table and docs/datapath.md's rounding rules alone; it shares no code with
 * rtl_model/stage/mip.py.
 *
 *   params[0]  rounding: rtl_model.Rounding's index (TRN 0, TRN_ZERO 1, RND 2, RND_ZERO 3,
 *              RND_INF 4, RND_MIN_INF 5, RND_CONV 6)
 *   in[0..3]   the 2x2 block's bytes, u8
 *   out[0]     sum = in0 + in1 + in2 + in3, u10 (read as u10.2, the mean), exact
 *   out[1]     out = requantise(sum, u10.2, u8, rounding, SAT): the mean rounded to a byte
 *
 * Returns 2, or -1 for a rounding mode outside 0..6 or an input outside 0..255.
 * SAT cannot fire (the mean is at most 255), so the model has no clamp. */
#include <stdint.h>

int ptm_mip_wires(const int64_t *params, const int64_t *in, const int64_t *table, int64_t *out)
{
    (void)table;
    int64_t mode = params[0];
    if (mode < 0 || mode > 6)
        return -1;
    int64_t sum = 0;
    for (int k = 0; k < 4; k++) {
        if (in[k] < 0 || in[k] > 255)
            return -1;
        sum += in[k];
    }
    /* q = sum >> 2 (sum >= 0, so a shift is the floor); r the two dropped bits; h = 2 */
    int64_t q = sum >> 2, r = sum & 3, up;
    switch (mode) {
    case 0: up = 0; break;                              /* TRN */
    case 1: up = 0; break;                              /* TRN_ZERO: x >= 0, toward zero is floor */
    case 2: up = r >= 2; break;                         /* RND */
    case 3: up = r > 2; break;                          /* RND_ZERO: a tie of x >= 0 goes down */
    case 4: up = r >= 2; break;                         /* RND_INF: a tie of x >= 0 goes up */
    case 5: up = r > 2; break;                          /* RND_MIN_INF */
    default: up = r > 2 || (r == 2 && (q & 1)); break;  /* RND_CONV */
    }
    out[0] = sum;
    out[1] = q + up;
    return 2;
}
