/* Eight texels per work-item: the plane loads and stores the long8 kernels share (ptm_normals.cl,
 * ptm_gain.cl). Written per texel, those kernels' work-item loops stayed scalar: PoCL's first pass
 * (SLP) paired their similar 64-bit computations into <2 x i64> values, which its work-item loop
 * vectoriser then refuses ("instruction return type cannot be vectorized"). A work-item takes
 * texels i0 .. i0 + 7; the host launches n / 8 rounded up, and the last work-item's partial vector
 * (count < 8 texels) loads its last texel into the spare lanes and stores lane by lane. Masks are
 * OpenCL's vector comparisons: -1 where true. */
typedef long8 lv;
typedef double8 dv;
typedef uchar8 __attribute__((aligned(1))) uchar8_unaligned;
typedef int8 __attribute__((aligned(1))) int8_unaligned;
typedef long8 __attribute__((aligned(8))) long8_unaligned;
typedef union { uchar8 v; uchar a[8]; } bytes8;
typedef union { int8 v; int a[8]; } ints8;
typedef union { long8 v; long a[8]; } longs8;

/* The texel count of the work-item at i0. */
inline int texels_at(int i0, int n) { return n - i0 < 8 ? n - i0 : 8; }

/* A plane's values of 8 texels at i0 widened to long8: one vector load (PoCL's vload8 is a
 * library call), or for a partial vector lane by lane, repeating the last texel. */
inline lv load_bytes(__global const uchar *p, int i0, int count) {
    if (count == 8)
        return convert_long8(*(__global const uchar8_unaligned *)(p + i0));
    bytes8 u;
    for (int k = 0; k < 8; k++) u.a[k] = p[i0 + (k < count ? k : count - 1)];
    return convert_long8(u.v);
}
inline lv load_ints(__global const int *p, int i0, int count) {
    if (count == 8)
        return convert_long8(*(__global const int8_unaligned *)(p + i0));
    ints8 u;
    for (int k = 0; k < 8; k++) u.a[k] = p[i0 + (k < count ? k : count - 1)];
    return convert_long8(u.v);
}

/* Stores of 8 texels' values at i0: whole vectors, or lane by lane for a partial one. */
inline void store_bytes(__global uchar *p, int i0, int count, uchar8 v) {
    if (count == 8) {
        *(__global uchar8_unaligned *)(p + i0) = v;
    } else {
        bytes8 u;
        u.v = v;
        for (int k = 0; k < count; k++) p[i0 + k] = u.a[k];
    }
}
inline void store_ints(__global int *p, int i0, int count, int8 v) {
    if (count == 8) {
        *(__global int8_unaligned *)(p + i0) = v;
    } else {
        ints8 u;
        u.v = v;
        for (int k = 0; k < count; k++) p[i0 + k] = u.a[k];
    }
}
inline void store_longs(__global long *p, int i0, int count, long8 v) {
    if (count == 8) {
        *(__global long8_unaligned *)(p + i0) = v;
    } else {
        longs8 u;
        u.v = v;
        for (int k = 0; k < count; k++) p[i0 + k] = u.a[k];
    }
}
