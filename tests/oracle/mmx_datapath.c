/* The mmx and mmx16 datapaths of docs/datapath.md, written with the real
 * MMX/SSE intrinsics, for checking rtl_model's per-texel stages bit for bit.
 *
 * Usage: mmx_datapath mmx|mmx-wide|mmx16 < input > output
 * Input: one header of 16 little-endian int64: W0..W5, K, F, bias0..bias5,
 * half (mmx16's rounding constant), 0. Then one 16-byte record per texel:
 * c0..c5, R, G, B, 7 bytes of padding.
 * Output: per texel 11 int64: acc, lum_acc (mmx, mmx-wide) or 0, lum32 (mmx,
 * mmx-wide) or lum16, lum16, lum8 (mmx, mmx16) or lum_pos (mmx-wide), out R,
 * out G, out B, color_product R, G, B.
 *
 * mmx-wide uses SSE's integer additions to MMX (a Pentium III has them):
 * PMAXSW, PMULHUW, PAVGW.
 */
#include <mmintrin.h>
#include <xmmintrin.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static __m64 m(uint64_t x) { return _mm_cvtsi64_m64((long long)x); }
static uint64_t u(__m64 x) { return (uint64_t)_mm_cvtm64_si64(x); }
static uint64_t words(int64_t a, int64_t b, int64_t c, int64_t d) {
    return ((uint64_t)(uint16_t)a) | ((uint64_t)(uint16_t)b << 16) | ((uint64_t)(uint16_t)c << 32) |
           ((uint64_t)(uint16_t)d << 48);
}

int main(int argc, char **argv) {
    if (argc != 2 || (strcmp(argv[1], "mmx") && strcmp(argv[1], "mmx16") && strcmp(argv[1], "mmx-wide"))) {
        fprintf(stderr, "usage: mmx_datapath mmx|mmx-wide|mmx16\n");
        return 2;
    }
    int is16 = strcmp(argv[1], "mmx16") == 0;
    int wide = strcmp(argv[1], "mmx-wide") == 0;
    int64_t h[16];
    if (fread(h, sizeof h[0], 16, stdin) != 16) return 3;
    __m64 zero = _mm_setzero_si64();
    __m64 wlo = m(words(h[0], h[1], h[2], h[3])), whi = m(words(h[4], h[5], 0, 0));
    __m64 k = m(((uint64_t)(uint32_t)h[6]) | ((uint64_t)(uint32_t)h[6] << 32));
    int64_t f = h[7];
    __m64 blo = m(words(h[8], h[9], h[10], h[11])), bhi = m(words(h[12], h[13], 0, 0));
    __m64 half = m(words(h[14], 0, 0, 0));
    __m64 count = m((uint64_t)(is16 ? f - 9 : f));
    uint8_t rec[16];
    while (fread(rec, 1, 16, stdin) == 16) {
        uint64_t cb = 0, rgb = 0;
        for (int i = 0; i < 6; i++) cb |= (uint64_t)rec[i] << (8 * i);
        for (int i = 0; i < 3; i++) rgb |= (uint64_t)rec[6 + i] << (8 * i);
        __m64 reg = m(cb);
        __m64 lo = _mm_unpacklo_pi8(reg, zero), hi = _mm_unpackhi_pi8(reg, zero);
        int64_t out[11] = {0};
        __m64 l16;
        if (!is16) {
            __m64 s = _mm_add_pi32(_mm_madd_pi16(lo, wlo), _mm_madd_pi16(hi, whi));
            __m64 acc = _mm_add_pi32(s, _mm_srli_si64(s, 32));
            __m64 la = _mm_sub_pi32(acc, k);
            __m64 l32 = _mm_sra_pi32(la, count);
            l16 = _mm_packs_pi32(l32, l32);
            out[0] = (int32_t)(uint32_t)u(acc);
            out[1] = (int32_t)(uint32_t)u(la);
            out[2] = (int32_t)(uint32_t)u(l32);
        } else {
            __m64 tlo = _mm_mulhi_pi16(_mm_slli_pi16(_mm_sub_pi16(lo, blo), 7), wlo);
            __m64 thi = _mm_mulhi_pi16(_mm_slli_pi16(_mm_sub_pi16(hi, bhi), 7), whi);
            __m64 a = _mm_adds_pi16(tlo, thi);
            __m64 b = _mm_adds_pi16(a, _mm_srli_si64(a, 32));
            __m64 s = _mm_adds_pi16(b, _mm_srli_si64(b, 16));
            __m64 acc = _mm_adds_pi16(s, half);
            l16 = _mm_sra_pi16(acc, count);
            out[0] = (int16_t)(uint16_t)u(acc);
            out[2] = (int16_t)(uint16_t)u(l16);
        }
        /* L to every lane the MMX way: PUNPCKLWD, PUNPCKLDQ. */
        __m64 l2 = _mm_unpacklo_pi16(l16, l16);
        __m64 lb = _mm_unpacklo_pi32(l2, l2);
        __m64 px, prod;
        out[3] = (int16_t)(uint16_t)u(l16);
        if (!wide) {
            __m64 l8 = _mm_packs_pu16(lb, lb);            /* L clamped to 0..255 */
            __m64 lw = _mm_unpacklo_pi8(l8, zero);
            prod = _mm_mullo_pi16(_mm_unpacklo_pi8(m(rgb), zero), lw);
            px = _mm_packs_pu16(_mm_srli_pi16(prod, 8), zero);
            out[4] = (uint8_t)u(l8);
        } else {
            __m64 lpos = _mm_max_pi16(lb, zero);          /* PMAXSW */
            __m64 lx2 = _mm_slli_pi16(lpos, 1);           /* PSLLW 1 */
            __m64 rw = _mm_unpacklo_pi8(m(rgb), m(rgb));  /* R x 257 */
            prod = _mm_mulhi_pu16(rw, lx2);               /* PMULHUW */
            px = _mm_packs_pu16(_mm_avg_pu16(prod, zero), zero); /* PAVGW, PACKUSWB */
            out[4] = (int16_t)(uint16_t)u(lpos);
        }
        uint64_t pv = u(px), cv = u(prod);
        for (int i = 0; i < 3; i++) {
            out[5 + i] = (pv >> (8 * i)) & 0xFF;
            out[8 + i] = (cv >> (16 * i)) & 0xFFFF;
        }
        fwrite(out, sizeof out[0], 11, stdout);
    }
    _mm_empty();
    return 0;
}
