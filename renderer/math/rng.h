#pragma once
// Explicit random state. Every pixel sample seeds its own generator from (seed, pixel, sample index), so an
// image depends on the seed alone, never on thread count or scheduling.

#include <cstdint>

namespace glint {

/// SplitMix64 finaliser: a bijective 64-bit mix (Steele et al. 2014), used to derive independent seeds.
inline uint64_t mix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// 32-bit hash of two words, for stateless decisions keyed on a ray and a primitive.
inline uint32_t hash32(uint64_t a, uint64_t b) { return static_cast<uint32_t>(mix64(a ^ mix64(b)) >> 32); }

/// A float in [0, 1) from the top 24 bits of a 32-bit word.
inline float unit_float(uint32_t bits) { return static_cast<float>(bits >> 8) * 0x1p-24f; }

/// PCG32 (O'Neill 2014, XSH-RR output on a 64-bit LCG): small, fast and statistically solid.
class Rng {
public:
    Rng() = default;
    /// A generator whose sequence is fixed by (seed, stream).
    Rng(uint64_t seed, uint64_t stream) {
        m_inc = (stream << 1u) | 1u;
        m_state = 0;
        next_u32();
        m_state += seed;
        next_u32();
    }
    /// The generator whose next step is from `state` with increment `inc` (odd): the state and increment
    /// of a generator that is advanced elsewhere (the camera lanes step eight at a time).
    static Rng from_state(uint64_t state, uint64_t inc) {
        Rng r;
        r.m_state = state;
        r.m_inc = inc;
        return r;
    }
    static constexpr uint64_t multiplier = 6364136223846793005ull;
    uint32_t next_u32() {
        uint64_t old = m_state;
        advance();
        auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
        auto rot = static_cast<uint32_t>(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }
    /// Uniform in [0, 1).
    float next_float() { return unit_float(next_u32()); }
    /// Moves on by one number without computing it: what next_u32() does to the state.
    void advance() { m_state = m_state * multiplier + m_inc; }

private:
    uint64_t m_state = 0x853c49e6748fea9bull;
    uint64_t m_inc = 0xda3e39cb94b95bdbull;
};

/// The generator for one pixel sample: a function of (seed, pixel index, sample index) only.
inline constexpr uint64_t sample_stream_multiplier = 0x632be59bd9b4e019ull;
inline Rng make_sample_rng(uint64_t seed, uint64_t pixel, uint64_t sample) {
    return Rng(mix64(seed ^ mix64(pixel)), mix64(sample + sample_stream_multiplier * (pixel + 1)));
}

}  // namespace glint
