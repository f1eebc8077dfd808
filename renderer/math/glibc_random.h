#pragma once
// The books' random stream: glibc's rand() (the additive "TYPE_3" generator), reproduced so that the
// books' random scene layouts and Perlin tables come out exactly as their code builds them.

#include <array>
#include <cstdint>

namespace glint {

class GlibcRandom {
public:
    /// Equivalent to srand(seed); glibc's default seed is 1.
    explicit GlibcRandom(uint32_t seed = 1);
    /// The next rand() value, in [0, 2^31).
    int32_t next();
    /// The books' random_double(): rand() / (RAND_MAX + 1.0), in [0, 1).
    double uniform() { return next() / 2147483648.0; }
    /// The books' random_double(min, max).
    double uniform(double min, double max) { return min + (max - min) * uniform(); }
    /// The books' random_int(min, max), inclusive.
    int uniform_int(int min, int max) { return static_cast<int>(uniform(min, max + 1)); }

private:
    std::array<uint32_t, 31> m_ring{};
    int m_pos = 0;
};

}  // namespace glint
