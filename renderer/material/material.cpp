#include "material/material.h"

#include "math/sampling.h"

#include <algorithm>

namespace glint {

bool sample_scatter(const Material& material, Color albedo, Vec3 direction, const ShadingPoint& sp, Rng& rng,
                    Scatter* out) {
    switch (material.type) {
        case MaterialType::lambertian: {
            // n + a uniform unit vector is cosine-distributed about n (the books' Lambertian).
            Vec3 d = sp.n + sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            out->direction = safe_normalize(d, sp.n);
            out->attenuation = albedo;
            return true;
        }
        case MaterialType::metal: {
            Vec3 r = reflect(direction, sp.n);
            float fuzz = std::min(material.fuzz, 1.0f);
            if (fuzz > 0.0f) r = normalize(r) + fuzz * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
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
            if (!can_refract || schlick_reflectance(cos_i, eta) > rng.next_float())
                out->direction = reflect(direction, sp.n);
            else
                out->direction = normalize(refracted);
            out->attenuation = Color(1.0f);
            return true;
        }
        case MaterialType::isotropic:
            out->direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            out->attenuation = albedo;
            return true;
        case MaterialType::diffuse_light: return false;
    }
    return false;
}

}  // namespace glint
