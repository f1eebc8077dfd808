#pragma once
// Materials as tagged values in one table, referenced by index from primitives. Sampling follows the books:
// each scatter picks one direction and an attenuation (the BSDF value times cosine over pdf, already folded).

#include "math/rng.h"
#include "math/math.h"
#include "math/sampling.h"

#include <algorithm>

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

    bool operator==(const Material&) const = default;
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
/// texture value at the point; `numbers` supplies the random numbers (get2d() for a direction, get1d() for
/// a choice; PathSampler or RngNumbers). Returns false when the path is absorbed (or the material only emits).
template <class Numbers>
bool sample_scatter(const Material& material, Color albedo, Vec3 direction, const ShadingPoint& sp, Numbers& numbers,
                    Scatter* out);

/// Random numbers straight from a generator, drawn in the order PathSampler's independent mode draws them.
struct RngNumbers {
    Rng& rng;
    float get1d() { return rng.next_float(); }
    Vec2 get2d() {
        float y = rng.next_float();
        float x = rng.next_float();
        return Vec2(x, y);
    }
};
inline bool sample_scatter(const Material& material, Color albedo, Vec3 direction, const ShadingPoint& sp, Rng& rng,
                           Scatter* out) {
    RngNumbers numbers{rng};
    return sample_scatter(material, albedo, direction, sp, numbers, out);
}

/// Whether the material scatters diffusely with a density that bsdf_pdf() gives (Lambertian surfaces and
/// isotropic media), so that a light can be sampled at its points. The others are mirrors, glass, fuzzed
/// metal (whose density the books' construction leaves implicit) and lights.
inline bool has_scatter_density(const Material& m) {
    return m.type == MaterialType::lambertian || m.type == MaterialType::isotropic;
}

/// For materials with has_scatter_density(): the density (per steradian) with which sample_scatter()
/// chooses the unit direction `wi` at `sp`: cos / pi on the side of the normal for Lambertian surfaces,
/// 1 / (4 pi) for isotropic media.
inline float scatter_pdf(const Material& m, const ShadingPoint& sp, Vec3 wi) {
    if (m.type == MaterialType::isotropic) return 1.0f / (4.0f * pi);
    return std::max(0.0f, dot(sp.n, wi)) * inv_pi;
}

/// For materials with has_scatter_density(): the scattered radiance per unit incident radiance from the
/// unit direction `wi`, the BSDF times the cosine (the phase function in a medium). sample_scatter()'s
/// attenuation is this over scatter_pdf().
inline Color scatter_value(const Material& m, Color albedo, const ShadingPoint& sp, Vec3 wi) {
    if (m.type == MaterialType::isotropic) return albedo * (1.0f / (4.0f * pi));
    return albedo * (std::max(0.0f, dot(sp.n, wi)) * inv_pi);
}

/// Radiance the material emits towards the ray; `value` is its texture value at the point.
inline Color eval_emission(const Material& material, Color value, bool front_face) {
    if (material.type != MaterialType::diffuse_light) return Color(0.0f);
    return (front_face || material.two_sided) ? value : Color(0.0f);
}

template <class Numbers>
bool sample_scatter(const Material& material, Color albedo, Vec3 direction, const ShadingPoint& sp, Numbers& numbers,
                    Scatter* out) {
    switch (material.type) {
        case MaterialType::lambertian: {
            // n + a uniform unit vector is cosine-distributed about n (the books' Lambertian).
            Vec3 d = sp.n + sample_uniform_sphere(numbers.get2d());
            out->direction = safe_normalize(d, sp.n);
            out->attenuation = albedo;
            return true;
        }
        case MaterialType::metal: {
            Vec3 r = reflect(direction, sp.n);
            float fuzz = std::min(material.fuzz, 1.0f);
            if (fuzz > 0.0f) r = normalize(r) + fuzz * sample_uniform_sphere(numbers.get2d());
            if (dot(r, sp.n) <= 0.0f) return false;  // fuzzed below the surface: absorbed
            out->direction = normalize(r);
            out->attenuation = albedo;
            return true;
        }
        case MaterialType::dielectric: {
            float eta = sp.front_face ? 1.0f / material.eta : material.eta;
            float cos_i = std::min(-dot(direction, sp.n), 1.0f);
            Vec3 refracted;
            bool can_refract = refract(direction, sp.n, eta, &refracted);
            if (!can_refract || schlick_reflectance(cos_i, eta) > numbers.get1d())
                out->direction = reflect(direction, sp.n);
            else
                out->direction = normalize(refracted);
            out->attenuation = Color(1.0f);
            return true;
        }
        case MaterialType::isotropic:
            out->direction = sample_uniform_sphere(numbers.get2d());
            out->attenuation = albedo;
            return true;
        case MaterialType::diffuse_light: return false;
    }
    return false;
}

}  // namespace glint
