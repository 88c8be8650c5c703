/* The float32 path of a shader with 8-bit textures: the host folds scale and bias into
 * float32 uniforms once per frame (w_k = scale_k m_k, k = sum bias_k w_k, as a viewer
 * sets them up on the CPU), the kernel evaluates L = sum c_k w_k - k, colours and rounds.
 * Planar inputs and output, like eval_ptm; -DPTM_RGB=1 for RGB PTMs.
 *
 * Multiply-adds contract freely, as a shader compiler contracts them (OpenCL C's default
 * FP_CONTRACT ON: the products become vfmadd). "#pragma OPENCL FP_CONTRACT OFF" here made
 * PoCL leave the work-item loop scalar, 7x slower (docs/kernels.md). Built-in floor() and
 * clamp() are avoided (PoCL does not vectorise them); the rounding below is floor(x + 0.5)
 * written out. */

inline uchar to_u8(float x) {
    float y = x + 0.5f;
    y = y < 0.0f ? 0.0f : (y > 255.0f ? 255.0f : y);
    return (uchar)(int)y; /* y >= 0: truncation is floor */
}

/* L at the texel whose first coefficient plane byte is p; planes n bytes apart. */
#define FLOAT_LUM(p)                                                                                        \
    ((float)(p)[0] * w.s0 + (float)(p)[n] * w.s1 + (float)(p)[2 * n] * w.s2 + (float)(p)[3 * n] * w.s3 \
     + (float)(p)[4 * n] * w.s4 + (float)(p)[5 * n] * w.s5 - w.s6)

/* w: the weights w0..w5, the bias constant k, 0 (float32). */
__kernel void eval_float(__global const uchar *coef, __global const uchar *rgb, __global uchar *out,
                         const float8 w, const int n) {
    int i = get_global_id(0); /* launched with exactly n work-items: no bound test */
#if PTM_RGB
    /* Three statements, not a loop over the channels: PoCL leaves the work-item loop scalar
     * around an inner loop. */
    out[i] = to_u8(FLOAT_LUM(coef + i));
    out[n + i] = to_u8(FLOAT_LUM(coef + 6 * n + i));
    out[2 * n + i] = to_u8(FLOAT_LUM(coef + 12 * n + i));
#else
    float lc = FLOAT_LUM(coef + i) * (1.0f / 255.0f); /* once per texel: a multiply, not three divisions */
    out[i] = to_u8((float)rgb[i] * lc);
    out[n + i] = to_u8((float)rgb[n + i] * lc);
    out[2 * n + i] = to_u8((float)rgb[2 * n + i] * lc);
#endif
}
