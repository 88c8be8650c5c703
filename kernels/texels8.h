/* Eight texels per work-item: the plane loads and stores the long8 kernels share (ptm_normals.cl,
 * ptm_gain.cl). Written per texel, those kernels' work-item loops stayed scalar: PoCL's first pass
 * (SLP) paired their similar 64-bit computations into <2 x i64> values, which its work-item loop
 * vectoriser then refuses ("instruction return type cannot be vectorized"). A work-item takes
 * texels i0 .. i0 + 7. The host launches the whole vectors in one launch and, where n is not a
 * multiple of 8, the last one in a second built with PARTIAL_VECTOR (kernels._normals.launch_by_8):
 * there the partial vector (count < 8 texels) loads its last texel into the spare lanes and stores
 * lane by lane; without it count is the constant 8 and that path is not compiled, so the work-item
 * loop holds the vector path alone. Masks are OpenCL's vector comparisons: -1 where true. */
typedef long8 lv;
typedef double8 dv;
typedef uchar8 __attribute__((aligned(1))) uchar8_unaligned;
typedef int8 __attribute__((aligned(1))) int8_unaligned;
typedef long8 __attribute__((aligned(8))) long8_unaligned;
typedef union { uchar8 v; uchar a[8]; } bytes8;
typedef union { int8 v; int a[8]; } ints8;
typedef union { long8 v; long a[8]; } longs8;

/* The texel count of the work-item at i0. */
#if PARTIAL_VECTOR
inline int texels_at(int i0, int n) { return n - i0 < 8 ? n - i0 : 8; }
#else
inline int texels_at(int i0, int n) { return 8; }
#endif

/* A plane's values of 8 texels at i0 widened to long8: one vector load (PoCL's vload8 is a
 * library call), or for a partial vector lane by lane, repeating the last texel. */
#define DEFINE_LOAD8(NAME, T, VT, UNION)                                                   \
    inline lv NAME(__global const T *p, int i0, int count) {                             \
        if (count == 8)                                                                  \
            return convert_long8(*(__global const VT##_unaligned *)(p + i0));            \
        UNION u;                                                                         \
        for (int k = 0; k < 8; k++) u.a[k] = p[i0 + (k < count ? k : count - 1)];        \
        return convert_long8(u.v);                                                       \
    }
DEFINE_LOAD8(load_bytes, uchar, uchar8, bytes8)
DEFINE_LOAD8(load_ints, int, int8, ints8)

/* Stores of 8 texels' values at i0: whole vectors, or lane by lane for a partial one. */
#define DEFINE_STORE8(NAME, T, VT, UNION)                                                  \
    inline void NAME(__global T *p, int i0, int count, VT v) {                           \
        if (count == 8) {                                                                \
            *(__global VT##_unaligned *)(p + i0) = v;                                    \
        } else {                                                                         \
            UNION u;                                                                     \
            u.v = v;                                                                     \
            for (int k = 0; k < count; k++) p[i0 + k] = u.a[k];                          \
        }                                                                                \
    }
DEFINE_STORE8(store_bytes, uchar, uchar8, bytes8)
DEFINE_STORE8(store_ints, int, int8, ints8)
DEFINE_STORE8(store_longs, long, long8, longs8)

/* Coefficient k of the 8 texels, decoded: (c - bias_k) x S_k, from the planes at coef (the
 * kernels' names: coef, n, b, s, i0, count). */
#define DECODED8(k) ((load_bytes(coef + (k) * n, i0, count) - b.s##k) * s.s##k)
