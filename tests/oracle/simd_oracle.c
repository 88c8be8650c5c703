/* The real instructions, for checking rtl_model's SIMD semantics bit for bit.
 *
 * Usage: simd_oracle OP < records > results
 * Each record is two little-endian uint64 values (a, b): two MMX registers,
 * or for the shifts a register and the shift count. Each result is one
 * uint64: the destination register. Built by the test suite with the system
 * C compiler on x86-64 (-mmmx -msse -msse2 -mssse3).
 */
#include <mmintrin.h>
#include <xmmintrin.h>
#include <emmintrin.h>
#include <tmmintrin.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static __m64 m(uint64_t x) { return _mm_cvtsi64_m64((long long)x); }
static uint64_t u(__m64 x) { return (uint64_t)_mm_cvtm64_si64(x); }

#define OPS(X) \
    X(paddw, _mm_add_pi16(A, B)) X(paddsw, _mm_adds_pi16(A, B)) X(paddusw, _mm_adds_pu16(A, B)) \
    X(psubw, _mm_sub_pi16(A, B)) X(psubsw, _mm_subs_pi16(A, B)) X(paddd, _mm_add_pi32(A, B)) \
    X(psubd, _mm_sub_pi32(A, B)) X(pmullw, _mm_mullo_pi16(A, B)) X(pmulhw, _mm_mulhi_pi16(A, B)) \
    X(pmulhuw, _mm_mulhi_pu16(A, B)) X(pmulhrsw, _mm_mulhrs_pi16(A, B)) X(pmaddwd, _mm_madd_pi16(A, B)) \
    X(pmaddubsw, _mm_maddubs_pi16(A, B)) X(psraw, _mm_sra_pi16(A, B)) X(psrad, _mm_sra_pi32(A, B)) \
    X(psrlw, _mm_srl_pi16(A, B)) X(packssdw, _mm_packs_pi32(A, B)) X(packsswb, _mm_packs_pi16(A, B)) \
    X(packuswb, _mm_packs_pu16(A, B)) X(punpcklbw, _mm_unpacklo_pi8(A, B)) \
    X(punpckhbw, _mm_unpackhi_pi8(A, B)) X(psllw, _mm_sll_pi16(A, B)) X(pmaxsw, _mm_max_pi16(A, B)) \
    X(pavgw, _mm_avg_pu16(A, B))

#define CASE(name, expr) if (strcmp(op, #name) == 0) { \
        uint64_t rec[2]; \
        while (fread(rec, sizeof rec[0], 2, stdin) == 2) { \
            __m64 A = m(rec[0]), B = m(rec[1]); \
            uint64_t r = u(expr); \
            fwrite(&r, sizeof r, 1, stdout); \
        } \
        _mm_empty(); \
        return 0; \
    }

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: simd_oracle OP\n"); return 2; }
    const char *op = argv[1];
    OPS(CASE)
    fprintf(stderr, "simd_oracle: unknown op %s\n", op);
    return 2;
}
