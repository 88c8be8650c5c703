/* The float32 path a shader with 8-bit textures takes: dequantise, evaluate, colour, round. */
#pragma OPENCL FP_CONTRACT OFF

__kernel void eval_float(__global const uchar *coef, __global const uchar *rgb, __global uchar *out,
                         __constant float *sb, const float lu, const float lv, const int n, const int rgb_ptm) {
    int i = get_global_id(0);
    if (i >= n) return;
    float m[6] = {lu * lu, lv * lv, lu * lv, lu, lv, 1.0f};
    for (int ch = 0; ch < 3; ch++) {
        if (!rgb_ptm && ch > 0) break;
        float L = 0.0f;
        for (int k = 0; k < 6; k++) L += ((float)coef[(ch * 6 + k) * n + i] - sb[6 + k]) * sb[k] * m[k];
        if (rgb_ptm) {
            out[3 * i + ch] = (uchar)clamp(floor(L + 0.5f), 0.0f, 255.0f);
        } else {
            for (int c = 0; c < 3; c++)
                out[3 * i + c] = (uchar)clamp(floor((float)rgb[c * n + i] * L / 255.0f + 0.5f), 0.0f, 255.0f);
        }
    }
}
