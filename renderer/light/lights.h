#pragma once
// The scene's lights for next-event estimation: every emitting quad, box face and sphere, in render space,
// with a distribution over them in proportion to their power. Quads (and box faces) are sampled by area,
// spheres by the solid angle of the cap visible from the point being lit (uniformly over their area from
// inside). light_pdf() gives the density of the same choice for a direction found by the BSDF, which
// multiple importance sampling needs. Planes are unbounded and not sampled: a path finds them by BSDF
// sampling alone, with full weight, as it finds any emitter whose density here is 0.

#include "math/math.h"
#include "texture/texture.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace glint {

class CompiledScene;
struct Hit;

enum class LightShape : uint8_t { quad, sphere };

struct Light {
    LightShape shape = LightShape::quad;
    bool two_sided = true;  ///< emits from both sides, else only towards its normal
    uint32_t material = 0;
    uint32_t instance = 0;  ///< where it is placed (for a sphere's texture coordinates)
    // Quads and box faces: the points q + a u + b v, (a, b) in [0, 1]^2, their texture coordinates (a, b).
    Vec3 q{0.0f}, u{0.0f}, v{0.0f};
    Vec3 n{0.0f, 1.0f, 0.0f};  ///< unit: the side it emits to when one-sided (the outward normal)
    float area = 0.0f;
    // Spheres: centre at shutter time 0, its motion per unit of time, radius.
    Vec3 center{0.0f}, motion{0.0f};
    float radius = 0.0f;
    float power = 0.0f;  ///< relative: luminance of the emission times area (times 2 when two-sided)
};

/// A point chosen on a light, seen from a reference point.
struct LightSample {
    Vec3 p{0.0f};  ///< on the light
    Vec3 n{0.0f};  ///< the light's unit normal there (its emitting side when one-sided)
    Vec2 uv{0.0f};  ///< texture coordinates there
    Vec3 wi{0.0f};  ///< unit, from the reference point towards p
    float distance = 0.0f;  ///< from the reference point to p
    float pdf = 0.0f;  ///< per steradian at the reference point, the choice of the light included
    uint32_t light = 0;
    bool front_face = true;  ///< whether wi arrives on the side n points to
};

class LightSet {
public:
    /// Collects the emitters of a compiled scene (materials of type diffuse_light) with their power.
    static LightSet build(const CompiledScene& scene);

    bool empty() const { return m_total_power <= 0.0f; }
    size_t size() const { return m_lights.size(); }
    const Light& light(uint32_t i) const { return m_lights[i]; }
    /// Probability of choosing light i.
    float probability(uint32_t i) const { return m_lights[i].power / m_total_power; }

    /// Chooses a light by power with `u_choice` and a point on it with `u` for the reference point `ref` at
    /// shutter time `time`. False when nothing can be sampled (no light, or the reference point lies on a
    /// sphere light's surface).
    bool sample(Vec3 ref, float time, float u_choice, Vec2 u, LightSample* out) const;
    /// The light sample() chooses with `u_choice`, and the probability of that choice: false when there is
    /// none (no light, or only lights without power).
    bool choose(float u_choice, uint32_t* index, float* probability) const;
    /// Whether every light is a quad (or a box's face) of a solid colour: then QuadLightLanes can sample
    /// them and weigh what they add, a register at a time (trace_stream_packet).
    bool all_solid_quads() const { return m_all_solid_quads; }
    /// The density per steradian, at `ref`, with which sample() chooses the point `p` (normal `n`) of light
    /// `light`, the choice of the light included: 0 for an emitter that is not sampled.
    float pdf(uint32_t light, Vec3 ref, Vec3 p, Vec3 n, float time) const;
    /// The light a hit on an emitter is, or `none` when it is not one of the sampled lights.
    uint32_t light_of(const Hit& hit) const;
    static constexpr uint32_t none = ~0u;

private:
    std::vector<Light> m_lights;
    std::vector<float> m_cdf;  ///< cumulative power, m_cdf[i] = sum of powers of lights below i
    float m_total_power = 0.0f;
    bool m_all_solid_quads = true;
    /// Per instance, its first light (none when its group emits nothing); per BLAS, per primitive, the
    /// offset of its lights within its instance's (none for a primitive that emits nothing). A box has six
    /// lights, one per face, at offset + face.
    std::vector<uint32_t> m_instance_first;
    std::vector<std::vector<uint32_t>> m_prim_offset;
    std::vector<uint32_t> m_instance_blas;
};

/// Inline: sample() and the room's lanes (NeePath::draw_light) call it for every light sample.
inline bool LightSet::choose(float u_choice, uint32_t* index_out, float* probability) const {
    if (empty()) return false;
    // The light whose share of the total power holds u_choice.
    float target = u_choice * m_total_power;
    auto it = std::upper_bound(m_cdf.begin() + 1, m_cdf.end(), target);
    uint32_t index = static_cast<uint32_t>(std::min<ptrdiff_t>(it - m_cdf.begin() - 1, m_lights.size() - 1));
    while (m_lights[index].power <= 0.0f && index > 0) --index;  // u_choice at a boundary of a zero-power light
    const Light& l = m_lights[index];
    if (l.power <= 0.0f) return false;
    *index_out = index;
    *probability = l.power / m_total_power;
    return true;
}

}  // namespace glint
