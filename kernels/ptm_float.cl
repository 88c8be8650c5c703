/* The float32 path a shader with 8-bit textures takes: dequantise, evaluate, colour, round.
 * Planar inputs and output, like eval_ptm; -DPTM_RGB=1 for RGB PTMs. Built-in floor()
 * and clamp() are avoided (PoCL does not vectorise them); the rounding below is
 * floor(x + 0.5) written out. */
#pragma OPENCL FP_CONTRACT OFF

inline uchar to_u8(float x) {
    float y = x + 0.5f;
    y = y < 0.0f ? 0.0f : (y > 255.0f ? 255.0f : y);
    return (uchar)(int)y; /* y >= 0: truncation is floor */
}

inline float lum(__global const uchar *p, const int n, const float8 s, const float8 b, const float8 m) {
    return ((float)p[0] - b.s0) * s.s0 * m.s0 + ((float)p[n] - b.s1) * s.s1 * m.s1
         + ((float)p[2 * n] - b.s2) * s.s2 * m.s2 + ((float)p[3 * n] - b.s3) * s.s3 * m.s3
         + ((float)p[4 * n] - b.s4) * s.s4 * m.s4 + ((float)p[5 * n] - b.s5) * s.s5 * m.s5;
}

/* s: scales, b: biases, m: light terms (lu^2, lv^2, lu*lv, lu, lv, 1), all float32. */
__kernel void eval_float(__global const uchar *coef, __global const uchar *rgb, __global uchar *out,
                         const float8 s, const float8 b, const float8 m, const int n) {
    int i = get_global_id(0);
    if (i >= n) return;
#if PTM_RGB
    for (int ch = 0; ch < 3; ch++) out[ch * n + i] = to_u8(lum(coef + ch * 6 * n + i, n, s, b, m));
#else
    float L = lum(coef + i, n, s, b, m);
    out[i] = to_u8((float)rgb[i] * L / 255.0f);
    out[n + i] = to_u8((float)rgb[n + i] * L / 255.0f);
    out[2 * n + i] = to_u8((float)rgb[2 * n + i] * L / 255.0f);
#endif
}
