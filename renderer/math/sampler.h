#pragma once
// Where a path's random numbers come from. A PathSampler hands out numbers in [0, 1) one or two at a time,
// either from an independent generator (PCG32, `random`) or from a low-discrepancy sequence (`sobol`,
// math/sobol.h). The path loop names the dimension each draw belongs to (start_dimension), which the
// low-discrepancy sampler needs and the independent one ignores. One type for both, chosen at run time
// by a flag (a predictable branch per draw), so the path kernels are not instantiated once per sampler.

#include "math/math.h"
#include "math/rng.h"
#include "math/sobol.h"

#include <cstdint>
#include <string_view>

namespace glint {

enum class SamplerKind : uint8_t { random, sobol };
inline constexpr const char* sampler_names[] = {"random", "sobol"};

/// Parses "random" or "sobol".
inline bool parse_sampler(std::string_view name, SamplerKind* out) {
    if (name == "random") *out = SamplerKind::random;
    else if (name == "sobol") *out = SamplerKind::sobol;
    else return false;
    return true;
}

/// The numbers of one pixel sample.
class PathSampler {
public:
    PathSampler() = default;  ///< a placeholder, to be assigned before use
    /// Sample `sample` of pixel `pixel` under `seed`: every number it gives is a function of these alone.
    PathSampler(SamplerKind kind, uint64_t seed, uint64_t pixel, uint64_t sample)
        : m_rng(make_sample_rng(seed, pixel, sample)), m_kind(kind) {
        if (kind == SamplerKind::sobol) m_sobol = SobolPixel(seed, pixel, static_cast<uint32_t>(sample));
    }

    /// The independent sampler drawing from `rng`, at the film dimension: what the constructor and the
    /// camera's draws leave, for samples whose camera rays are made a register at a time (CameraRayQueue).
    static PathSampler independent(const Rng& rng) {
        PathSampler s;
        s.m_rng = rng;
        s.m_kind = SamplerKind::random;
        s.m_dimension = 0;  // sample_dimension::film, which camera_ray() starts and its independent draws keep
        return s;
    }

    SamplerKind kind() const { return m_kind; }

    /// Moves to dimension `d`: the next draw is that dimension's (the low-discrepancy sampler gives each
    /// dimension its own scrambled copy of the sequence). The independent sampler ignores it.
    void start_dimension(uint32_t d) { m_dimension = d; }

    /// One number in [0, 1); advances one dimension.
    [[gnu::always_inline]] float get1d() {
        if (m_kind == SamplerKind::random) return m_rng.next_float();
        return sobol_get1d();
    }
    /// Two numbers in [0, 1)^2 (one 2D dimension of the sequence); advances one dimension. The independent
    /// sampler draws the second coordinate first: that is the order in which GCC evaluated the books'
    /// `Vec2(rand(), rand())` in Glint's first releases, so their images stay bit for bit what they were.
    [[gnu::always_inline]] Vec2 get2d() {
        if (m_kind == SamplerKind::random) {
            float y = m_rng.next_float();
            float x = m_rng.next_float();
            return Vec2(x, y);
        }
        return sobol_get2d();
    }
    /// 32 random bits that key a ray's stateless decisions (a medium's free flight): always from the
    /// independent generator, whichever the sampler.
    [[gnu::always_inline]] uint32_t next_key() { return m_rng.next_u32(); }
    /// Moves past the next key without computing it, for kernels whose rays read none (no media): the
    /// numbers drawn after it are the same either way.
    [[gnu::always_inline]] void skip_key() { m_rng.advance(); }

private:
    // The low-discrepancy draws out of line, so that the independent ones (a few instructions) inline.
    [[gnu::noinline]] float sobol_get1d() { return m_sobol.get1d(m_dimension++); }
    [[gnu::noinline]] Vec2 sobol_get2d() { return m_sobol.get2d(m_dimension++); }

    Rng m_rng;
    SobolPixel m_sobol;
    uint32_t m_dimension = 0;
    SamplerKind m_kind = SamplerKind::random;
};

/// The dimensions a path uses: the camera's, then a fixed block per vertex, so that the same decision at
/// the same depth always reads the same dimension (what stratifies it across a pixel's samples).
namespace sample_dimension {
inline constexpr uint32_t film = 0;  ///< 2D: position in the pixel
inline constexpr uint32_t lens = 1;  ///< 2D: point on the aperture
inline constexpr uint32_t time = 2;  ///< 1D: shutter time
inline constexpr uint32_t first_vertex = 3;
inline constexpr uint32_t per_vertex = 5;
/// Offsets within a vertex's block.
inline constexpr uint32_t light_choice = 0;  ///< 1D: which light next-event estimation samples
inline constexpr uint32_t light_point = 1;  ///< 2D: where on it
inline constexpr uint32_t scatter = 2;  ///< 2D, then 1D: the scattered direction (and a Fresnel choice)
inline constexpr uint32_t roulette = 4;  ///< 1D: Russian roulette
inline constexpr uint32_t at(int vertex, uint32_t offset) { return first_vertex + per_vertex * static_cast<uint32_t>(vertex) + offset; }
}  // namespace sample_dimension

}  // namespace glint
