#pragma once
// Owen-scrambled Sobol points by hashing (B. Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4),
// 2020). Every dimension of a path is a 2D (or 1D) slice of its own: the first two Sobol dimensions, whose
// points form a (0, 2)-sequence in base 2, Owen-scrambled with a seed per (pixel, dimension), and read at a
// sample index shuffled by a scramble of its own per (pixel, dimension). The shuffle decorrelates the
// dimensions from one another; the scramble keeps every prefix of 2^k samples of a dimension a (0, k, 2)-net
// (one point in every elementary interval of area 2^-k), which tests check.

#include "math/math.h"
#include "math/rng.h"

#include <cstdint>

namespace glint {

inline uint32_t reverse_bits(uint32_t x) {
    x = (x << 16) | (x >> 16);
    x = ((x & 0x00ff00ffu) << 8) | ((x & 0xff00ff00u) >> 8);
    x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
    x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
    x = ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
    return x;
}

/// Sobol's first dimension as 32 fixed-point bits: the index's bits reversed (van der Corput).
inline uint32_t sobol_dimension0(uint32_t index) { return reverse_bits(index); }

/// Sobol's second dimension (primitive polynomial x + 1): direction numbers v_k = v_{k-1} ^ (v_{k-1} >> 1)
/// from v_0 = 2^31, one per bit of the index, XORed together where the index has a 1.
constexpr uint32_t sobol_dimension1_bitwise(uint32_t index) {
    uint32_t x = 0;
    for (uint32_t v = 1u << 31; index != 0; index >>= 1, v ^= v >> 1)
        if (index & 1u) x ^= v;
    return x;
}
namespace detail {
/// The XOR of the direction numbers of each byte of the index, by byte position: four lookups instead of
/// up to 32 steps (shuffled indices have high bits set).
struct SobolByteTable {
    uint32_t t[4][256];
    constexpr SobolByteTable() : t{} {
        for (int b = 0; b < 4; ++b)
            for (uint32_t i = 0; i < 256; ++i) t[b][i] = sobol_dimension1_bitwise(i << (8 * b));
    }
};
inline constexpr SobolByteTable sobol_byte_table{};
}  // namespace detail
inline uint32_t sobol_dimension1(uint32_t index) {
    const auto& t = detail::sobol_byte_table.t;
    return t[0][index & 255u] ^ t[1][(index >> 8) & 255u] ^ t[2][(index >> 16) & 255u] ^ t[3][index >> 24];
}

/// A permutation of 32-bit words in which each bit depends only on itself and the bits below it (adding
/// and multiplying by even constants carry only upwards): applied to bit-reversed fixed-point values, it
/// permutes every dyadic interval's halves independently, which is Owen's nested uniform scrambling
/// (Burley's hash, after Laine and Karras 2011).
inline uint32_t upward_hash(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

/// Owen scrambling of a fixed-point value in [0, 1) (32 bits after the point).
inline uint32_t owen_scramble(uint32_t x, uint32_t seed) { return reverse_bits(upward_hash(reverse_bits(x), seed)); }

/// Fixed-point [0, 1) to float, rounded down to 24 bits so that the result stays below 1.
inline float fixed_to_unit_float(uint32_t x) { return static_cast<float>(x >> 8) * 0x1p-24f; }

/// The Sobol numbers of one pixel sample, by dimension.
class SobolPixel {
public:
    SobolPixel() = default;
    SobolPixel(uint64_t seed, uint64_t pixel, uint32_t sample) : m_key(mix64(seed ^ mix64(pixel ^ 0x5b0b01ull))), m_sample(sample) {}

    /// Dimension d's 2D point.
    Vec2 get2d(uint32_t d) const {
        uint64_t h = mix64(m_key + d), g = mix64(h);
        uint32_t index = shuffled(h);
        // owen_scramble(sobol_dimension0(i)) is reverse(upward_hash(i)): the two reversals cancel.
        uint32_t x = reverse_bits(upward_hash(index, static_cast<uint32_t>(h >> 32)));
        uint32_t y = owen_scramble(sobol_dimension1(index), static_cast<uint32_t>(g));
        return Vec2(fixed_to_unit_float(x), fixed_to_unit_float(y));
    }
    /// Dimension d's 1D number (the first coordinate of its 2D point).
    float get1d(uint32_t d) const {
        uint64_t h = mix64(m_key + d);
        return fixed_to_unit_float(reverse_bits(upward_hash(shuffled(h), static_cast<uint32_t>(h >> 32))));
    }

private:
    /// The sample index under this dimension's own scramble: a bijection under which the first 2^k indices
    /// map onto one aligned block of 2^k, whose Sobol points are a (0, k, 2)-net.
    uint32_t shuffled(uint64_t h) const { return owen_scramble(m_sample, static_cast<uint32_t>(h)); }

    uint64_t m_key = 0;
    uint32_t m_sample = 0;
};

}  // namespace glint
