/* The roofline probe: moves the bytes one LRGB frame moves (9 read, 3 written per texel),
 * in the same layout as eval_ptm, with next to no arithmetic. */
__kernel void copy_frame(__global const uchar *coef, __global const uchar *rgb, __global uchar *out, const int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    uchar a = coef[i] ^ coef[n + i] ^ coef[2 * n + i];
    uchar b = coef[3 * n + i] ^ coef[4 * n + i] ^ coef[5 * n + i];
    out[3 * i + 0] = a ^ rgb[i];
    out[3 * i + 1] = b ^ rgb[n + i];
    out[3 * i + 2] = a ^ b ^ rgb[2 * n + i];
}
