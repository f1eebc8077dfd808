#pragma once
// Floats in SIMD registers for the wide BVH's node and leaf tests: F4 (SSE, four lanes; every x86-64 build
// has SSE2) and, in AVX2 builds, F8 (AVX, eight lanes), with the same operations. Each rounds exactly as the
// scalar one does (IEEE add, multiply, divide, square root; no fused multiply-add, see -ffp-contract=off), so
// a wide kernel reproduces its scalar reference bit for bit.

#include <immintrin.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>

/// For the small functions of the traversal's inner loop: with a kernel compiled per feature set, GCC's
/// inlining budget runs out before them, and a call per node or leaf costs a tenth of the traversal.
/// Sanitizer builds (instrumented, never timed) leave the choice to the compiler: under ASan and UBSan the
/// forced inlining of the 64 kernels' BLAS walks made compiled_scene.cpp take 16 minutes and 8.4 GB to compile.
#ifdef GLINT_SANITIZED
#define GLINT_HOT_INLINE inline
#else
#define GLINT_HOT_INLINE inline __attribute__((always_inline))
#endif

namespace glint {

/// Lane masks: all bits set where true.
struct Mask4 {
    __m128 v;
    Mask4() = default;
    Mask4(__m128 x) : v(x) {}
    friend Mask4 operator&(Mask4 a, Mask4 b) { return _mm_and_ps(a.v, b.v); }
    friend Mask4 operator|(Mask4 a, Mask4 b) { return _mm_or_ps(a.v, b.v); }
    friend Mask4 operator~(Mask4 a) { return _mm_xor_ps(a.v, _mm_castsi128_ps(_mm_set1_epi32(-1))); }
    int bits() const { return _mm_movemask_ps(v); }  ///< bit i set for a true lane i
    bool any() const { return bits() != 0; }
    /// The mask whose lane i is true where bit i of `b` is set (bits() inverted).
    static Mask4 from_bits(int b) {
        const __m128i lane_bit = _mm_setr_epi32(1, 2, 4, 8);
        return _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(_mm_set1_epi32(b), lane_bit), lane_bit));
    }
};

struct F4 {
    static constexpr int width = 4;
    using Mask = Mask4;
    __m128 v;

    F4() = default;
    F4(__m128 x) : v(x) {}
    explicit F4(float x) : v(_mm_set1_ps(x)) {}
    static F4 int_splat(int32_t x) { return _mm_castsi128_ps(_mm_set1_epi32(x)); }  ///< x's bits in every lane
    static F4 load(const float* p) { return _mm_load_ps(p); }  ///< p 16-byte aligned
    void store(float* p) const { _mm_store_ps(p, v); }  ///< p 16-byte aligned

    friend F4 operator+(F4 a, F4 b) { return _mm_add_ps(a.v, b.v); }
    friend F4 operator-(F4 a, F4 b) { return _mm_sub_ps(a.v, b.v); }
    friend F4 operator*(F4 a, F4 b) { return _mm_mul_ps(a.v, b.v); }
    friend F4 operator/(F4 a, F4 b) { return _mm_div_ps(a.v, b.v); }
    friend F4 operator-(F4 a) { return _mm_xor_ps(a.v, _mm_set1_ps(-0.0f)); }
    // Comparisons are ordered: false for a NaN lane, as the scalar operators are.
    friend Mask4 operator<(F4 a, F4 b) { return _mm_cmplt_ps(a.v, b.v); }
    friend Mask4 operator<=(F4 a, F4 b) { return _mm_cmple_ps(a.v, b.v); }
    friend Mask4 operator>(F4 a, F4 b) { return _mm_cmpgt_ps(a.v, b.v); }
    friend Mask4 operator>=(F4 a, F4 b) { return _mm_cmpge_ps(a.v, b.v); }
    friend Mask4 operator==(F4 a, F4 b) { return _mm_cmpeq_ps(a.v, b.v); }
    float operator[](int i) const {
        alignas(16) float f[4];
        store(f);
        return f[i];
    }
};

/// a where the mask is set, else b.
inline F4 select(Mask4 m, F4 a, F4 b) {
#ifdef __SSE4_1__
    return _mm_blendv_ps(b.v, a.v, m.v);
#else
    return _mm_or_ps(_mm_and_ps(m.v, a.v), _mm_andnot_ps(m.v, b.v));
#endif
}
inline F4 sqrt(F4 a) { return _mm_sqrt_ps(a.v); }
/// |a|.
inline F4 abs(F4 a) { return _mm_andnot_ps(_mm_set1_ps(-0.0f), a.v); }
/// |magnitude| with the sign of `sign` (std::copysign per lane).
inline F4 copysign(F4 magnitude, F4 sign) {
    __m128 s = _mm_set1_ps(-0.0f);
    return _mm_or_ps(_mm_andnot_ps(s, magnitude.v), _mm_and_ps(s, sign.v));
}
/// Lanes whose sign bit is set (std::signbit per lane: -0 and negative NaNs included).
inline Mask4 sign_mask(F4 a) { return _mm_castsi128_ps(_mm_srai_epi32(_mm_castps_si128(a.v), 31)); }
/// A mask from lanes of all-ones or zero bits (a table of flags).
inline Mask4 as_mask(F4 a) { return a.v; }
/// max(a, b) that returns b when either is NaN: maxps, the scalar `a > b ? a : b`.
inline F4 max_or_second(F4 a, F4 b) { return _mm_max_ps(a.v, b.v); }
/// min(a, b) that returns b when either is NaN: minps, the scalar `a < b ? a : b`.
inline F4 min_or_second(F4 a, F4 b) { return _mm_min_ps(a.v, b.v); }
/// The smallest lane, in every lane (NaN-free input).
inline F4 min_in_every_lane(F4 a) {
    __m128 m = _mm_min_ps(a.v, _mm_shuffle_ps(a.v, a.v, _MM_SHUFFLE(1, 0, 3, 2)));
    return _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
}
inline float first_lane(F4 a) { return _mm_cvtss_f32(a.v); }
/// Integer work on the lanes' bits, for warps that build floats in bits: the lanes truncated to int32
/// (cvttps2dq, as static_cast<int> compiles), and 32-bit integer and, xor, add and left shift of bit patterns.
inline F4 truncate_to_int(F4 a) { return _mm_castsi128_ps(_mm_cvttps_epi32(a.v)); }
inline F4 bits_and(F4 a, F4 b) { return _mm_and_ps(a.v, b.v); }
inline F4 bits_xor(F4 a, F4 b) { return _mm_xor_ps(a.v, b.v); }
inline F4 int_add(F4 a, F4 b) { return _mm_castsi128_ps(_mm_add_epi32(_mm_castps_si128(a.v), _mm_castps_si128(b.v))); }
inline Mask4 int_equal(F4 a, F4 b) { return _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_castps_si128(a.v), _mm_castps_si128(b.v))); }
template <int n>
inline F4 int_shift_left(F4 a) { return _mm_castsi128_ps(_mm_slli_epi32(_mm_castps_si128(a.v), n)); }
/// A table of four floats read per lane: lane i of the result is table[index_i & 3], index_i being lane i's
/// bits as an int32 (truncate_to_int). One vpermilps with AVX; lane by lane without.
inline F4 lookup(F4 table, F4 index) {
#ifdef __AVX__
    return _mm_permutevar_ps(table.v, _mm_castps_si128(index.v));
#else
    alignas(16) float t[4], out[4];
    alignas(16) int32_t i[4];
    table.store(t);
    _mm_store_si128(reinterpret_cast<__m128i*>(i), _mm_castps_si128(index.v));
    for (int k = 0; k < 4; ++k) out[k] = t[i[k] & 3];
    return F4::load(out);
#endif
}

/// base[index_i] per lane, index_i being lane i's bits as an int32 (every one must be in bounds): one
/// vgatherdps with AVX2, lane by lane without.
inline F4 gather(const float* base, F4 index) {
#ifdef __AVX2__
    return _mm_i32gather_ps(base, _mm_castps_si128(index.v), 4);
#else
    alignas(16) int32_t i[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(i), _mm_castps_si128(index.v));
    return _mm_setr_ps(base[i[0]], base[i[1]], base[i[2]], base[i[3]]);
#endif
}

#ifdef __AVX2__
struct Mask8 {
    __m256 v;
    Mask8() = default;
    Mask8(__m256 x) : v(x) {}
    friend Mask8 operator&(Mask8 a, Mask8 b) { return _mm256_and_ps(a.v, b.v); }
    friend Mask8 operator|(Mask8 a, Mask8 b) { return _mm256_or_ps(a.v, b.v); }
    friend Mask8 operator~(Mask8 a) { return _mm256_xor_ps(a.v, _mm256_castsi256_ps(_mm256_set1_epi32(-1))); }
    int bits() const { return _mm256_movemask_ps(v); }
    bool any() const { return bits() != 0; }
    static Mask8 from_bits(int b) {
        const __m256i lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        return _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(b), lane_bit), lane_bit));
    }
};

/// Eight floats in one AVX register: the operations of F4, eight at a time.
struct F8 {
    static constexpr int width = 8;
    using Mask = Mask8;
    __m256 v;

    F8() = default;
    F8(__m256 x) : v(x) {}
    explicit F8(float x) : v(_mm256_set1_ps(x)) {}
    static F8 int_splat(int32_t x) { return _mm256_castsi256_ps(_mm256_set1_epi32(x)); }
    static F8 load(const float* p) { return _mm256_load_ps(p); }  ///< p 32-byte aligned
    void store(float* p) const { _mm256_store_ps(p, v); }  ///< p 32-byte aligned

    friend F8 operator+(F8 a, F8 b) { return _mm256_add_ps(a.v, b.v); }
    friend F8 operator-(F8 a, F8 b) { return _mm256_sub_ps(a.v, b.v); }
    friend F8 operator*(F8 a, F8 b) { return _mm256_mul_ps(a.v, b.v); }
    friend F8 operator/(F8 a, F8 b) { return _mm256_div_ps(a.v, b.v); }
    friend F8 operator-(F8 a) { return _mm256_xor_ps(a.v, _mm256_set1_ps(-0.0f)); }
    friend Mask8 operator<(F8 a, F8 b) { return _mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ); }
    friend Mask8 operator<=(F8 a, F8 b) { return _mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ); }
    friend Mask8 operator>(F8 a, F8 b) { return _mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ); }
    friend Mask8 operator>=(F8 a, F8 b) { return _mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ); }
    friend Mask8 operator==(F8 a, F8 b) { return _mm256_cmp_ps(a.v, b.v, _CMP_EQ_OQ); }
    float operator[](int i) const {
        alignas(32) float f[8];
        store(f);
        return f[i];
    }
};

inline F8 select(Mask8 m, F8 a, F8 b) { return _mm256_blendv_ps(b.v, a.v, m.v); }
inline F8 sqrt(F8 a) { return _mm256_sqrt_ps(a.v); }
inline F8 abs(F8 a) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a.v); }
inline F8 copysign(F8 magnitude, F8 sign) {
    __m256 s = _mm256_set1_ps(-0.0f);
    return _mm256_or_ps(_mm256_andnot_ps(s, magnitude.v), _mm256_and_ps(s, sign.v));
}
inline Mask8 sign_mask(F8 a) { return _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(a.v), 31)); }
inline Mask8 as_mask(F8 a) { return a.v; }
inline F8 max_or_second(F8 a, F8 b) { return _mm256_max_ps(a.v, b.v); }
inline F8 min_or_second(F8 a, F8 b) { return _mm256_min_ps(a.v, b.v); }
inline F8 min_in_every_lane(F8 a) {
    __m256 m = _mm256_min_ps(a.v, _mm256_permute2f128_ps(a.v, a.v, 1));
    m = _mm256_min_ps(m, _mm256_shuffle_ps(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
    return _mm256_min_ps(m, _mm256_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
}
inline float first_lane(F8 a) { return _mm256_cvtss_f32(a.v); }
inline F8 truncate_to_int(F8 a) { return _mm256_castsi256_ps(_mm256_cvttps_epi32(a.v)); }
inline F8 bits_and(F8 a, F8 b) { return _mm256_and_ps(a.v, b.v); }
inline F8 bits_xor(F8 a, F8 b) { return _mm256_xor_ps(a.v, b.v); }
inline F8 int_add(F8 a, F8 b) { return _mm256_castsi256_ps(_mm256_add_epi32(_mm256_castps_si256(a.v), _mm256_castps_si256(b.v))); }
inline Mask8 int_equal(F8 a, F8 b) { return _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_castps_si256(a.v), _mm256_castps_si256(b.v))); }
template <int n>
inline F8 int_shift_left(F8 a) { return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_castps_si256(a.v), n)); }
/// lookup() for eight: table[index_i & 7] per lane, one vpermps.
inline F8 lookup(F8 table, F8 index) { return _mm256_permutevar8x32_ps(table.v, _mm256_castps_si256(index.v)); }
/// base[index_i] per lane, index_i being lane i's bits as an int32 (every one must be in bounds).
inline F8 gather(const float* base, F8 index) { return _mm256_i32gather_ps(base, _mm256_castps_si256(index.v), 4); }
#endif

#ifdef __AVX512F__
/// Sixteen lanes' flags in one AVX-512 mask register.
struct Mask16 {
    __mmask16 k;
    Mask16() = default;
    Mask16(__mmask16 x) : k(x) {}
    friend Mask16 operator&(Mask16 a, Mask16 b) { return static_cast<__mmask16>(a.k & b.k); }
    friend Mask16 operator|(Mask16 a, Mask16 b) { return static_cast<__mmask16>(a.k | b.k); }
    friend Mask16 operator~(Mask16 a) { return static_cast<__mmask16>(~a.k); }
    int bits() const { return k; }
    bool any() const { return k != 0; }
    static Mask16 from_bits(int b) { return static_cast<__mmask16>(b); }
};

/// Sixteen floats in one AVX-512 register: the arithmetic of F8 that a bundle of rays uses
/// (CompiledScene::intersect_bundle_kernel), sixteen lanes at a time.
struct F16 {
    static constexpr int width = 16;
    using Mask = Mask16;
    __m512 v;

    F16() = default;
    F16(__m512 x) : v(x) {}
    explicit F16(float x) : v(_mm512_set1_ps(x)) {}
    static F16 int_splat(int32_t x) { return _mm512_castsi512_ps(_mm512_set1_epi32(x)); }
    static F16 load(const float* p) { return _mm512_load_ps(p); }  ///< p 64-byte aligned
    void store(float* p) const { _mm512_store_ps(p, v); }  ///< p 64-byte aligned

    friend F16 operator+(F16 a, F16 b) { return _mm512_add_ps(a.v, b.v); }
    friend F16 operator-(F16 a, F16 b) { return _mm512_sub_ps(a.v, b.v); }
    friend F16 operator*(F16 a, F16 b) { return _mm512_mul_ps(a.v, b.v); }
    friend F16 operator/(F16 a, F16 b) { return _mm512_div_ps(a.v, b.v); }
    friend F16 operator-(F16 a) {
        return _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(a.v), _mm512_set1_epi32(static_cast<int32_t>(0x80000000u))));
    }
    friend Mask16 operator<(F16 a, F16 b) { return _mm512_cmp_ps_mask(a.v, b.v, _CMP_LT_OQ); }
    friend Mask16 operator<=(F16 a, F16 b) { return _mm512_cmp_ps_mask(a.v, b.v, _CMP_LE_OQ); }
    friend Mask16 operator>(F16 a, F16 b) { return _mm512_cmp_ps_mask(a.v, b.v, _CMP_GT_OQ); }
    friend Mask16 operator>=(F16 a, F16 b) { return _mm512_cmp_ps_mask(a.v, b.v, _CMP_GE_OQ); }
    friend Mask16 operator==(F16 a, F16 b) { return _mm512_cmp_ps_mask(a.v, b.v, _CMP_EQ_OQ); }
};

inline F16 select(Mask16 m, F16 a, F16 b) { return _mm512_mask_blend_ps(m.k, b.v, a.v); }
// The masked forms with every lane set: GCC 12 warns of the plain ones' undefined pass-through operand
// (-Wmaybe-uninitialized), and compiles these to the same unmasked instruction.
inline F16 sqrt(F16 a) { return _mm512_mask_sqrt_ps(a.v, 0xFFFF, a.v); }
inline F16 abs(F16 a) {
    return _mm512_castsi512_ps(_mm512_and_si512(_mm512_castps_si512(a.v), _mm512_set1_epi32(0x7fffffff)));
}
/// |magnitude| with the sign of `sign`: a bit select by the sign bit, one vpternlogd.
inline F16 copysign(F16 magnitude, F16 sign) {
    const __m512i s = _mm512_set1_epi32(static_cast<int32_t>(0x80000000u));
    return _mm512_castsi512_ps(_mm512_ternarylogic_epi32(s, _mm512_castps_si512(sign.v), _mm512_castps_si512(magnitude.v), 0xCA));
}
/// The lanes whose sign bit is set.
inline Mask16 sign_mask(F16 a) { return _mm512_cmplt_epi32_mask(_mm512_castps_si512(a.v), _mm512_setzero_si512()); }
/// A mask from lanes of all-ones or zero bits (a table of flags).
inline Mask16 as_mask(F16 a) { return _mm512_test_epi32_mask(_mm512_castps_si512(a.v), _mm512_castps_si512(a.v)); }
inline F16 max_or_second(F16 a, F16 b) { return _mm512_mask_max_ps(a.v, 0xFFFF, a.v, b.v); }
inline F16 min_or_second(F16 a, F16 b) { return _mm512_mask_min_ps(a.v, 0xFFFF, a.v, b.v); }
inline F16 truncate_to_int(F16 a) { return _mm512_castsi512_ps(_mm512_mask_cvttps_epi32(_mm512_castps_si512(a.v), 0xFFFF, a.v)); }
inline F16 bits_and(F16 a, F16 b) { return _mm512_castsi512_ps(_mm512_and_si512(_mm512_castps_si512(a.v), _mm512_castps_si512(b.v))); }
inline F16 bits_xor(F16 a, F16 b) { return _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(a.v), _mm512_castps_si512(b.v))); }
inline F16 int_add(F16 a, F16 b) { return _mm512_castsi512_ps(_mm512_add_epi32(_mm512_castps_si512(a.v), _mm512_castps_si512(b.v))); }
inline Mask16 int_equal(F16 a, F16 b) { return _mm512_cmpeq_epi32_mask(_mm512_castps_si512(a.v), _mm512_castps_si512(b.v)); }
template <int n>
inline F16 int_shift_left(F16 a) {
    const __m512i x = _mm512_castps_si512(a.v);
    return _mm512_castsi512_ps(_mm512_mask_slli_epi32(x, 0xFFFF, x, n));
}
inline F16 lookup(F16 table, F16 index) { return _mm512_mask_permutexvar_ps(table.v, 0xFFFF, _mm512_castps_si512(index.v), table.v); }
inline F16 gather(const float* base, F16 index) {
    return _mm512_mask_i32gather_ps(index.v, 0xFFFF, _mm512_castps_si512(index.v), base, 4);
}
#endif

/// The widest register this build has: F8 with AVX2, else F4 (GLINT_FORCE_BVH4 keeps F4 on AVX2, to measure
/// the two). The wide BVH's nodes have this many children and its leaf blocks this many items.
#if defined(__AVX2__) && !defined(GLINT_FORCE_BVH4)
using WideF = F8;
#else
using WideF = F4;
#endif
inline constexpr int simd_width = WideF::width;

/// The register of the code that runs a path or a ray a lane against the same primitives (ray packets, the
/// room's lanes): F16 where the build may use AVX-512, else WideF (GLINT_NARROW_LANES keeps WideF, to
/// measure the two). Independent of the BVH's width, which is one ray against simd_width children or items:
/// sixteen paths a packet cost about what eight do on a core with 512-bit units, where sixteen children a
/// node gained nothing (docs/bench, twenty-sixth session).
#if defined(__AVX512F__) && defined(__AVX2__) && !defined(GLINT_FORCE_BVH4) && !defined(GLINT_NARROW_LANES)
using LaneF = F16;
#else
using LaneF = WideF;
#endif
inline constexpr int lane_width = LaneF::width;
inline constexpr std::size_t lane_align = sizeof(LaneF) > 32 ? sizeof(LaneF) : 32;

/// The register a bundle of rays is traced in (CompiledScene::intersect_bundle_kernel), a ray a lane: F16
/// where the build may use AVX-512 (a pixel's sixteen samples for about the cost of eight), else WideF.
#if defined(__AVX512F__) && defined(__AVX2__) && !defined(GLINT_FORCE_BVH4)
using BundleF = F16;
#else
using BundleF = WideF;
#endif
inline constexpr int bundle_width = BundleF::width;

/// The lane with the smallest distance among the lanes of `hits` (a mask, not empty), the lowest lane on a
/// tie, as a scalar loop over the lanes in order would choose; its distance in `t`. Without a loop: the
/// minimum in every lane, then the first lane that equals it, so that no branch depends on how many hit.
/// (The other lanes count as +infinity; a hit lane's distance passed an ordered comparison, so it is no NaN.)
template <class F>
GLINT_HOT_INLINE int nearest_lane(typename F::Mask hits, F distance, float* t) {
    const F nearest = min_in_every_lane(select(hits, distance, F(std::numeric_limits<float>::infinity())));
    *t = first_lane(nearest);
    return std::countr_zero(static_cast<unsigned>(((distance == nearest) & hits).bits()));
}

/// Three registers: F::width 3-vectors, structure of arrays.
template <class F>
struct V3 {
    F x, y, z;
    static V3 load(const float* x, const float* y, const float* z) { return {F::load(x), F::load(y), F::load(z)}; }
    static V3 broadcast(float x, float y, float z) { return {F(x), F(y), F(z)}; }
};
template <class F>
V3<F> operator+(const V3<F>& a, const V3<F>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class F>
V3<F> operator-(const V3<F>& a, const V3<F>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class F>
V3<F> operator*(F s, const V3<F>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class F>
V3<F> abs(const V3<F>& a) { return {abs(a.x), abs(a.y), abs(a.z)}; }
/// The dot product in glm's order, (x x' + y y') + z z', so that it rounds as the scalar one does.
template <class F>
F dot(const V3<F>& a, const V3<F>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
/// The cross product in glm's order of operations.
template <class F>
V3<F> cross(const V3<F>& a, const V3<F>& b) {
    return {a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y};
}

}  // namespace glint
