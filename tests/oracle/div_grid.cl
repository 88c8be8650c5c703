/* The normals kernel's rounded, saturated division (div_round_sat in ptm_normals.cl, on 8 lanes)
 * on given (numerator, divisor) pairs, 8 per work-item, for the test's exact integer reference. */
#include "ptm_normals.cl"

#define L8(p, i) ((lv)((p)[i], (p)[i + 1], (p)[i + 2], (p)[i + 3], (p)[i + 4], (p)[i + 5], (p)[i + 6], (p)[i + 7]))

__kernel void div_grid(__global const long *num, __global const long *den, __global long *q,
                       __global uchar *saturated, const long lo, const long hi) {
    const int i = get_global_id(0) * 8;
    lv sat = (lv)0;
    const lv r = div_round_sat(L8(num, i), L8(den, i), lo, hi, &sat);
    q[i] = r.s0; q[i + 1] = r.s1; q[i + 2] = r.s2; q[i + 3] = r.s3;
    q[i + 4] = r.s4; q[i + 5] = r.s5; q[i + 6] = r.s6; q[i + 7] = r.s7;
    const uchar8 s = convert_uchar8(-sat);
    saturated[i] = s.s0; saturated[i + 1] = s.s1; saturated[i + 2] = s.s2; saturated[i + 3] = s.s3;
    saturated[i + 4] = s.s4; saturated[i + 5] = s.s5; saturated[i + 6] = s.s6; saturated[i + 7] = s.s7;
}
