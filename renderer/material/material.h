#pragma once
// Materials as tagged values in one table, referenced by index from primitives. Sampling follows the books:
// each scatter picks one direction and an attenuation (the BSDF value times cosine over pdf, already folded).

#include "math/rng.h"
#include "math/math.h"

namespace glint {

enum class MaterialType : uint8_t { lambertian, metal, dielectric, diffuse_light, isotropic };
inline constexpr int material_type_count = 5;

/// The name scene files and the UI use for each type, indexed by the enum's value.
inline constexpr const char* material_type_names[material_type_count] = {"lambertian", "metal", "dielectric",
                                                                         "diffuse_light", "isotropic"};

struct Material {
    MaterialType type = MaterialType::lambertian;
    uint32_t texture = 0;  ///< albedo (lambertian, metal, isotropic) or emitted radiance (diffuse_light)
    float fuzz = 0.0f;  ///< metal: radius of the random offset added to the mirror direction, in [0, 1]
    float eta = 1.5f;  ///< dielectric: index of refraction relative to the medium outside the front face
    bool two_sided = true;  ///< diffuse_light: emits from both faces (book 2) or the front face only (book 3)
};

/// Where a ray met a surface or scattered in a medium, in world space.
struct ShadingPoint {
    Vec3 p{0.0f};  ///< on the surface up to `p_error`
    Vec3 p_error{0.0f};  ///< per axis, how far `p` may lie off the true surface (0 inside a medium)
    Vec3 n{0.0f, 0.0f, 1.0f};  ///< unit shading normal, on the side the ray came from
    bool front_face = true;  ///< whether the ray arrived on the side the geometric normal points to
    Vec2 uv{0.0f};
};

struct Scatter {
    Vec3 direction;  ///< unit, leaving the point
    Color attenuation;  ///< throughput weight of the new path segment
};

/// Whether the material reads its texture when it scatters (dielectrics do not).
inline bool material_uses_texture(const Material& m) { return m.type != MaterialType::dielectric; }

/// Samples a scattered direction for a ray travelling along the unit `direction`. `albedo` is the material's
/// texture value at the point. Returns false when the path is absorbed (or the material only emits).
bool sample_scatter(const Material& material, Color albedo, Vec3 direction, const ShadingPoint& sp, Rng& rng,
                    Scatter* out);

/// Radiance the material emits towards the ray; `value` is its texture value at the point.
inline Color eval_emission(const Material& material, Color value, bool front_face) {
    if (material.type != MaterialType::diffuse_light) return Color(0.0f);
    return (front_face || material.two_sided) ? value : Color(0.0f);
}

}  // namespace glint
