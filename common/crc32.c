/* crc32.c - zlib's CRC-32, three to four times faster on large buffers where the processor
 * multiplies polynomials (x86-64 PCLMULQDQ, and VPCLMULQDQ on 256-bit registers where it has
 * them: 13 and 21 GB/s on the benchmark machine, against zlib's 5); zlib's own code
 * everywhere else.
 *
 * Why: the loader checks the CRC of every section of a file it maps, and zlib's table-driven
 * CRC runs at about a third of memcpy's speed, which alone put a validated load three times
 * behind copying the file.  Carry-less multiplication folds 64 bytes at a time instead.
 *
 * The folding, for the reflected CRC (byte 0's bit 0 is the highest power of x).  Sixteen
 * bytes loaded little-endian into a 128-bit register w are the polynomial
 * W = sum over bits j of w_j x^(127-j) = L x^64 + H, with L from the low and H from the high
 * 64 bits (bit j of a 64-bit half standing for x^(63-j)).  A carry-less product of two such
 * halves is, read the same way as 128 bits, x * A * B.  Moving W forward by D bits (so it can
 * be added into the block D bits later, which leaves the CRC unchanged: the CRC depends on
 * the message polynomial modulo P only) is W x^D = L x^(64+D) + H x^D, congruent modulo P to
 * clmul(l, k1) + clmul(h, k2) with k1 = x^(D+63) mod P and k2 = x^(D-1) mod P written as
 * halves (degree d at bit 63-d).  The constants below are those for D = 512 (four lanes of 16
 * bytes) and D = 128 (one lane into the next); tests/unit/test_binary.c checks this file
 * against zlib on every length and alignment up to a few kilobytes and on large buffers.
 * The register's starting value is added into the first four bytes, the standard equivalence;
 * the last 16-31 bytes (the folded lane and the tail) go through zlib from a zero register. */
#include "crc32.h"

#include <limits.h>
#include <string.h>
#include <zlib.h>

/* zlib's CRC over any length. */
static uint32_t crc_zlib(uint32_t crc, const unsigned char *p, size_t n) {
    uLong c = crc;
    while (n > 0) {
        uInt chunk = n > (1u << 30) ? (1u << 30) : (uInt)n;
        c = crc32(c, p, chunk);
        p += chunk;
        n -= chunk;
    }
    return (uint32_t)c;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define COMMON_CRC_CLMUL 1
#include <immintrin.h>

/* x^(D+63) mod P and x^(D-1) mod P, P = 0x104C11DB7, in the halves' bit order (see above). */
#define K512_LO 0x653d982200000000ull
#define K512_HI 0xcad38e8f00000000ull
#define K128_LO 0x65673b4600000000ull
#define K128_HI 0x9ba54c6f00000000ull

__attribute__((target("pclmul,sse2"))) static inline __m128i fold(__m128i x, __m128i k, __m128i data) {
    __m128i lo = _mm_clmulepi64_si128(x, k, 0x00), hi = _mm_clmulepi64_si128(x, k, 0x11);
    return _mm_xor_si128(_mm_xor_si128(lo, hi), data);
}

/* n >= 64.  Four lanes in flight hide the multiplier's latency; on the machines measured,
 * eight were no faster (the multiplier's throughput is the limit, about 13 GB/s). */
__attribute__((target("pclmul,sse2"))) static uint32_t crc_clmul(uint32_t crc, const unsigned char *p,
                                                                 size_t n) {
    const __m128i k512 = _mm_set_epi64x((long long)K512_HI, (long long)K512_LO);
    const __m128i k128 = _mm_set_epi64x((long long)K128_HI, (long long)K128_LO);
    int32_t reg;
    uint32_t start = ~crc;
    memcpy(&reg, &start, sizeof reg);
    __m128i x0 = _mm_xor_si128(_mm_loadu_si128((const __m128i *)(const void *)p), _mm_cvtsi32_si128(reg));
    __m128i x1 = _mm_loadu_si128((const __m128i *)(const void *)(p + 16));
    __m128i x2 = _mm_loadu_si128((const __m128i *)(const void *)(p + 32));
    __m128i x3 = _mm_loadu_si128((const __m128i *)(const void *)(p + 48));
    p += 64;
    n -= 64;
    while (n >= 64) {
        x0 = fold(x0, k512, _mm_loadu_si128((const __m128i *)(const void *)p));
        x1 = fold(x1, k512, _mm_loadu_si128((const __m128i *)(const void *)(p + 16)));
        x2 = fold(x2, k512, _mm_loadu_si128((const __m128i *)(const void *)(p + 32)));
        x3 = fold(x3, k512, _mm_loadu_si128((const __m128i *)(const void *)(p + 48)));
        p += 64;
        n -= 64;
    }
    x1 = fold(x0, k128, x1);
    x2 = fold(x1, k128, x2);
    x3 = fold(x2, k128, x3);
    while (n >= 16) {
        x3 = fold(x3, k128, _mm_loadu_si128((const __m128i *)(const void *)p));
        p += 16;
        n -= 16;
    }
    unsigned char last[32];
    _mm_storeu_si128((__m128i *)(void *)last, x3);
    memcpy(last + 16, p, n);
    /* A zero register is zlib's crc argument 0xFFFFFFFF (zlib inverts on the way in and out). */
    return (uint32_t)crc32(0xFFFFFFFFul, last, (uInt)(16 + n));
}

/* The same folding, two lanes per instruction where the processor multiplies 256-bit
 * registers (VPCLMULQDQ): eight lanes of 16 bytes, each folded 1024 bits forward per step,
 * then folded into one lane with the 128-bit constants.  Twice the throughput again. */
#define K1024_LO 0x7d657a1000000000ull
#define K1024_HI 0x7406fa9500000000ull

__attribute__((target("avx2,vpclmulqdq,pclmul,sse2"))) static inline __m256i fold256(__m256i x, __m256i k,
                                                                                     __m256i data) {
    __m256i lo = _mm256_clmulepi64_epi128(x, k, 0x00), hi = _mm256_clmulepi64_epi128(x, k, 0x11);
    return _mm256_xor_si256(_mm256_xor_si256(lo, hi), data);
}

/* n >= 128. */
__attribute__((target("avx2,vpclmulqdq,pclmul,sse2"))) static uint32_t
crc_vclmul(uint32_t crc, const unsigned char *p, size_t n) {
    const __m256i k1024 =
        _mm256_set_epi64x((long long)K1024_HI, (long long)K1024_LO, (long long)K1024_HI, (long long)K1024_LO);
    const __m128i k128 = _mm_set_epi64x((long long)K128_HI, (long long)K128_LO);
    int32_t reg;
    uint32_t start = ~crc;
    memcpy(&reg, &start, sizeof reg);
    __m256i y[4];
    for (int i = 0; i < 4; i++)
        y[i] = _mm256_loadu_si256((const __m256i *)(const void *)(p + 32 * i));
    y[0] = _mm256_xor_si256(y[0], _mm256_castsi128_si256(_mm_cvtsi32_si128(reg)));
    p += 128;
    n -= 128;
    while (n >= 128) {
        for (int i = 0; i < 4; i++)
            y[i] = fold256(y[i], k1024, _mm256_loadu_si256((const __m256i *)(const void *)(p + 32 * i)));
        p += 128;
        n -= 128;
    }
    /* Lane order is memory order: the low half of y[0], its high half, then y[1]... */
    __m128i x = _mm256_castsi256_si128(y[0]);
    x = fold(x, k128, _mm256_extracti128_si256(y[0], 1));
    for (int i = 1; i < 4; i++) {
        x = fold(x, k128, _mm256_castsi256_si128(y[i]));
        x = fold(x, k128, _mm256_extracti128_si256(y[i], 1));
    }
    while (n >= 16) {
        x = fold(x, k128, _mm_loadu_si128((const __m128i *)(const void *)p));
        p += 16;
        n -= 16;
    }
    unsigned char last[32];
    _mm_storeu_si128((__m128i *)(void *)last, x);
    memcpy(last + 16, p, n);
    return (uint32_t)crc32(0xFFFFFFFFul, last, (uInt)(16 + n));
}

/* Asked at every call: the answers are loads of words the C library filled at start-up. */
static int have_clmul(void) { return __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse2"); }
static int have_vclmul(void) {
    return __builtin_cpu_supports("vpclmulqdq") && __builtin_cpu_supports("avx2");
}
#endif

uint32_t common_crc32(uint32_t crc, const void *data, size_t n) {
    const unsigned char *p = data;
#ifdef COMMON_CRC_CLMUL
    /* Below a few hundred bytes the set-up is not worth it. */
    if (n >= 256 && have_vclmul() && have_clmul()) return crc_vclmul(crc, p, n);
    if (n >= 256 && have_clmul()) return crc_clmul(crc, p, n);
#endif
    return crc_zlib(crc, p, n);
}
