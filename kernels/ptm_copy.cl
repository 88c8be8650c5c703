/* Roofline probes: move the bytes one frame moves, in eval_ptm's planar layout, with
 * next to no arithmetic. copy_frame: an LRGB frame (9 bytes read, 3 written per
 * texel); copy_frame_texel: the same plus the two int32 light planes (17 read). Launched
 * with exactly n work-items, like the image-only kernels they are measured against, so
 * neither tests a bound. */
__kernel void copy_frame(__global const uchar *coef, __global const uchar *rgb, __global uchar *out, const int n) {
    int i = get_global_id(0);
    uchar a = coef[i] ^ coef[n + i] ^ coef[2 * n + i];
    uchar b = coef[3 * n + i] ^ coef[4 * n + i] ^ coef[5 * n + i];
    out[i] = a ^ rgb[i];
    out[n + i] = b ^ rgb[n + i];
    out[2 * n + i] = a ^ b ^ rgb[2 * n + i];
}

__kernel void copy_frame_texel(__global const uchar *coef, __global const uchar *rgb, __global const int *light,
                               __global uchar *out, const int n) {
    int i = get_global_id(0);
    uchar l = (uchar)(light[i] ^ light[n + i]);
    uchar a = coef[i] ^ coef[n + i] ^ coef[2 * n + i];
    uchar b = coef[3 * n + i] ^ coef[4 * n + i] ^ coef[5 * n + i];
    out[i] = a ^ rgb[i];
    out[n + i] = b ^ rgb[n + i];
    out[2 * n + i] = a ^ b ^ rgb[2 * n + i] ^ l;
}

/* An RGB PTM's frame: 18 coefficient planes read (three polynomials), 3 written. */
__kernel void copy_frame_rgb(__global const uchar *coef, __global uchar *out, const int n) {
    int i = get_global_id(0);
    __global const uchar *r = coef + i, *g = coef + 6 * n + i, *b = coef + 12 * n + i;
    out[i] = r[0] ^ r[n] ^ r[2 * n] ^ r[3 * n] ^ r[4 * n] ^ r[5 * n];
    out[n + i] = g[0] ^ g[n] ^ g[2 * n] ^ g[3 * n] ^ g[4 * n] ^ g[5 * n];
    out[2 * n + i] = b[0] ^ b[n] ^ b[2 * n] ^ b[3 * n] ^ b[4 * n] ^ b[5 * n];
}

/* Roofline probes of the palette lookup's texel kernels (ptm_palette.cl): the same bytes moved (LUT: index and three
 * colour planes read, three written; C_LUT: the index read, three written). */
__kernel void copy_palette(__global const uchar *index, __global const uchar *rgb, __global uchar *out, const int n) {
    const int i = get_global_id(0);
    const uchar x = index[i];
    out[i] = x ^ rgb[i];
    out[n + i] = x ^ rgb[n + i];
    out[2 * n + i] = x ^ rgb[2 * n + i];
}

__kernel void copy_palette_c(__global const uchar *index, __global uchar *out, const int n) {
    const int i = get_global_id(0);
    const uchar x = index[i];
    out[i] = x;
    out[n + i] = x ^ (uchar)1;
    out[2 * n + i] = x ^ (uchar)2;
}

/* Clock probe (one work-item): `iterations` steps of a dependency chain of three one-cycle
 * integer operations (shift, xor, add) that no compiler can fold or overlap, so the time per
 * step is three cycles of the core that runs it; `kernels.explain` derives the clock from it. */
__kernel void clock_chain(__global uint *out, const uint iterations) {
    uint x = out[0];
    for (uint k = 0; k < iterations; k++) x = (x ^ (x >> 3)) + k;
    out[0] = x;
}

/* Roofline probes of the reflectance kernels: the bytes each moves per texel. copy_normals: five
 * coefficient planes read, the map's three bytes, the valid and the saturation flags written
 * (ptm_normals.cl, 10 bytes); copy_gain: six coefficient bytes, two int32 quotients and the valid
 * byte read, six int64 words and the count byte written (ptm_gain.cl, 64 bytes); copy_specular:
 * three int32 normal planes, the valid byte and three colour bytes read, three bytes and the
 * event byte written (ptm_specular.cl, 20 bytes). */
__kernel void copy_normals(__global const uchar *coef, __global uchar *out, __global uchar *valid, __global uchar *sat,
                           const int n) {
    const int i = get_global_id(0);
    out[i] = coef[i];
    out[n + i] = coef[n + i];
    out[2 * n + i] = coef[2 * n + i];
    valid[i] = coef[3 * n + i];
    sat[i] = coef[4 * n + i];
}

__kernel void copy_gain(__global const uchar *coef, __global const int *quot, __global const uchar *valid,
                        __global long *out, __global uchar *sat, const int n) {
    const int i = get_global_id(0);
    const long u = quot[i], v = quot[n + i];
    out[i] = coef[i] ^ u;
    out[n + i] = coef[n + i] ^ v;
    out[2 * n + i] = coef[2 * n + i] ^ u;
    out[3 * n + i] = coef[3 * n + i] ^ v;
    out[4 * n + i] = coef[4 * n + i] ^ u;
    out[5 * n + i] = coef[5 * n + i] ^ v;
    sat[i] = valid[i];
}

__kernel void copy_specular(__global const int *quot, __global const uchar *valid, __global const uchar *diffuse,
                            __global uchar *out, __global uchar *events, const int n) {
    const int i = get_global_id(0);
    const uchar x = (uchar)(quot[i] ^ quot[n + i] ^ quot[2 * n + i]);
    out[i] = diffuse[i] ^ x;
    out[n + i] = diffuse[n + i] ^ x;
    out[2 * n + i] = diffuse[2 * n + i] ^ x;
    events[i] = valid[i];
}
