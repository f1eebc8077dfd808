#include "math/glibc_random.h"

namespace glint {

GlibcRandom::GlibcRandom(uint32_t seed) {
    // r[0] = seed, r[i] = 16807 r[i-1] mod (2^31 - 1) for i < 31 (Schrage's method, as glibc does),
    // r[31..33] = r[0..2], then r[i] = r[i-31] + r[i-3] mod 2^32; outputs are r[i] >> 1 from i = 344 on.
    std::array<int32_t, 34> r{};
    r[0] = static_cast<int32_t>(seed == 0 ? 1 : seed);
    for (int i = 1; i < 31; ++i) {
        int32_t hi = r[i - 1] / 127773, lo = r[i - 1] % 127773;
        int32_t word = 16807 * lo - 2836 * hi;
        if (word < 0) word += 2147483647;
        r[i] = word;
    }
    for (int i = 31; i < 34; ++i) r[i] = r[i - 31];
    // The ring holds r[i-31 .. i-1] with r[i-31] at m_pos.
    for (int k = 0; k < 31; ++k) m_ring[k] = static_cast<uint32_t>(r[3 + k]);
    m_pos = 0;
    for (int i = 34; i < 344; ++i) next();
}

int32_t GlibcRandom::next() {
    uint32_t value = m_ring[m_pos] + m_ring[(m_pos + 28) % 31];
    m_ring[m_pos] = value;
    m_pos = (m_pos + 1) % 31;
    return static_cast<int32_t>(value >> 1);
}

}  // namespace glint
