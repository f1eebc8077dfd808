#pragma once
// Four floats in one SSE register, for the wide BVH's node and leaf tests. Each operation rounds exactly as
// the scalar one does (IEEE add, multiply, divide, square root; no fused multiply-add, see -ffp-contract=off),
// so a 4-wide kernel reproduces its scalar reference bit for bit. SSE2 is the x86-64 baseline: every build,
// portable or native, has it.

#include <immintrin.h>

#include <bit>
#include <cstdint>

/// For the small functions of the traversal's inner loop: with a kernel compiled per feature set, GCC's
/// inlining budget runs out before them, and a call per node or leaf costs a tenth of the traversal.
#define GLINT_HOT_INLINE inline __attribute__((always_inline))

namespace glint {

struct Mask4;

struct F4 {
    __m128 v;

    F4() = default;
    F4(__m128 x) : v(x) {}
    explicit F4(float x) : v(_mm_set1_ps(x)) {}
    static F4 load(const float* p) { return _mm_load_ps(p); }  ///< p 16-byte aligned

    friend F4 operator+(F4 a, F4 b) { return _mm_add_ps(a.v, b.v); }
    friend F4 operator-(F4 a, F4 b) { return _mm_sub_ps(a.v, b.v); }
    friend F4 operator*(F4 a, F4 b) { return _mm_mul_ps(a.v, b.v); }
    friend F4 operator/(F4 a, F4 b) { return _mm_div_ps(a.v, b.v); }
    friend F4 operator-(F4 a) { return _mm_xor_ps(a.v, _mm_set1_ps(-0.0f)); }
    float operator[](int i) const {
        alignas(16) float f[4];
        _mm_store_ps(f, v);
        return f[i];
    }
};

/// Lane masks: all bits set where true.
struct Mask4 {
    __m128 v;
    Mask4(__m128 x) : v(x) {}
    friend Mask4 operator&(Mask4 a, Mask4 b) { return _mm_and_ps(a.v, b.v); }
    friend Mask4 operator|(Mask4 a, Mask4 b) { return _mm_or_ps(a.v, b.v); }
    friend Mask4 operator~(Mask4 a) { return _mm_xor_ps(a.v, _mm_castsi128_ps(_mm_set1_epi32(-1))); }
    int bits() const { return _mm_movemask_ps(v); }  ///< bit i set for a true lane i
    bool any() const { return bits() != 0; }
};

// Comparisons are ordered: false for a NaN lane, as the scalar operators are.
inline Mask4 operator<(F4 a, F4 b) { return _mm_cmplt_ps(a.v, b.v); }
inline Mask4 operator<=(F4 a, F4 b) { return _mm_cmple_ps(a.v, b.v); }
inline Mask4 operator>(F4 a, F4 b) { return _mm_cmpgt_ps(a.v, b.v); }
inline Mask4 operator>=(F4 a, F4 b) { return _mm_cmpge_ps(a.v, b.v); }
inline Mask4 operator==(F4 a, F4 b) { return _mm_cmpeq_ps(a.v, b.v); }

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
/// max(a, b) that returns b when either is NaN: maxps, the scalar `a > b ? a : b`.
inline F4 max_or_second(F4 a, F4 b) { return _mm_max_ps(a.v, b.v); }
/// min(a, b) that returns b when either is NaN: minps, the scalar `a < b ? a : b`.
inline F4 min_or_second(F4 a, F4 b) { return _mm_min_ps(a.v, b.v); }

#ifdef __AVX2__
/// Eight floats in one AVX register, for the 8-wide BVH nodes of AVX2 builds: the same operations as F4.
struct F8 {
    __m256 v;

    F8() = default;
    F8(__m256 x) : v(x) {}
    explicit F8(float x) : v(_mm256_set1_ps(x)) {}
    static F8 load(const float* p) { return _mm256_load_ps(p); }  ///< p 32-byte aligned

    friend F8 operator+(F8 a, F8 b) { return _mm256_add_ps(a.v, b.v); }
    friend F8 operator-(F8 a, F8 b) { return _mm256_sub_ps(a.v, b.v); }
    friend F8 operator*(F8 a, F8 b) { return _mm256_mul_ps(a.v, b.v); }
};
/// Bit i set for a lane i where a <= b (ordered: false for NaN).
inline int less_equal_bits(F8 a, F8 b) { return _mm256_movemask_ps(_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)); }
/// maxps / minps: the second operand when either is NaN, as for F4.
inline F8 max_or_second(F8 a, F8 b) { return _mm256_max_ps(a.v, b.v); }
inline F8 min_or_second(F8 a, F8 b) { return _mm256_min_ps(a.v, b.v); }
inline void store(float* p, F8 a) { _mm256_store_ps(p, a.v); }
#endif
inline int less_equal_bits(F4 a, F4 b) { return (a <= b).bits(); }
inline void store(float* p, F4 a) { _mm_store_ps(p, a.v); }

/// The lane with the smallest distance among the `hits` bits (all below `t_max`), the lowest lane on a tie,
/// as a scalar loop over the lanes in order would choose; its distance in `t`. Precondition: hits != 0.
inline int nearest_lane(int hits, F4 distance, float t_max, float* t) {
    alignas(16) float d[4];
    _mm_store_ps(d, distance.v);
    int best = -1;
    float best_t = t_max;
    for (; hits; hits &= hits - 1) {
        int i = std::countr_zero(static_cast<unsigned>(hits));
        if (d[i] < best_t) best_t = d[i], best = i;
    }
    *t = best_t;
    return best;
}

/// Three F4s: four 3-vectors, structure of arrays.
struct V4 {
    F4 x, y, z;
};
inline V4 operator+(const V4& a, const V4& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V4 operator-(const V4& a, const V4& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V4 operator*(F4 s, const V4& a) { return {s * a.x, s * a.y, s * a.z}; }
/// The dot product in glm's order, (x x' + y y') + z z', so that it rounds as the scalar one does.
inline F4 dot(const V4& a, const V4& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
/// The cross product in glm's order of operations.
inline V4 cross(const V4& a, const V4& b) {
    return {a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y};
}

}  // namespace glint
