#pragma once
// The path loop behind every kernel, as a template over the feature bits and the intersection routine.
// Include only where kernels are instantiated (integrator/path_tracer.cpp, accel/embree_scene.cpp).

#include "geometry/spawn.h"
#include "integrator/path_tracer.h"

#include <algorithm>
#include <array>
#include <utility>

namespace glint {

/// The books' path loop compiled for the kernel_feature bits K, tracing rays with `intersect(ray, &hit)`
/// (the closest hit in (0, infinity)): the built-in BVH's kernels and the Embree backend's share it.
template <uint32_t K, class Intersect>
Color trace_path_with(const CompiledScene& scene, Intersect&& intersect, Ray ray, int max_depth, Rng& rng,
                      PathStats* stats) {
    constexpr bool emission = (K & kernel_feature::emission) != 0;
    constexpr bool textures = (K & kernel_feature::textures) != 0;
    Color radiance(0.0f), throughput(1.0f);
    TextureResources resources = scene.texture_resources();
    // The primitive the current ray left and whether any hit of it now would be a self-intersection.
    uint32_t left_instance = no_hit_instance, left_prim = 0;
    bool rehit_is_error = false;
    uint64_t self_hits = 0;
    int depth = 0;
    for (; depth < max_depth; ++depth) {
        ray.key = rng.next_u32();
        Hit hit;
        if (!intersect(ray, &hit)) {
            radiance += throughput * scene.eval_background(ray.direction);
            break;
        }
        if (rehit_is_error && hit.instance == left_instance && hit.prim == left_prim) ++self_hits;
        uint32_t material_index = 0;
        ShadingPoint sp = scene.shading_point_kernel<K>(ray, hit, &material_index);
        const Material& material = scene.materials[material_index];
        Color value(1.0f);
        if (material_uses_texture(material)) {
            const Texture& texture = scene.textures[material.texture];
            if constexpr (textures)
                value = eval_texture(texture, resources, sp.uv, sp.p);
            else
                value = texture.color;  // every texture a material reads is a solid colour
        }
        if constexpr (emission) {
            // Every hit adds its material's emission, 0 for anything but a light, which ends the path.
            radiance += throughput * eval_emission(material, value, sp.front_face);
            if (material.type == MaterialType::diffuse_light) break;
        }
        Scatter scatter;
        if (!sample_scatter(material, value, ray.direction, sp, rng, &scatter)) break;
        throughput *= scatter.attenuation;
        if (throughput == Color(0.0f)) break;
        SurfaceKind kind = scene.surface_kind(hit);
        left_instance = kind == SurfaceKind::medium ? no_hit_instance : hit.instance;
        left_prim = hit.prim;
        // sp.n faces the incoming ray: the new ray leaves through the outer side when it goes the way of the
        // outward normal.
        bool outward = (dot(scatter.direction, sp.n) > 0.0f) == sp.front_face;
        rehit_is_error = kind == SurfaceKind::planar || (kind == SurfaceKind::closed && outward);
        ray.origin = offset_ray_origin(sp.p, sp.p_error, sp.n, scatter.direction);
        ray.direction = scatter.direction;
    }
    if (stats) {
        stats->rays += static_cast<uint64_t>(std::min(depth + 1, max_depth));
        stats->self_hits += self_hits;
    }
    return radiance;
}

/// A table of `Kernel<K>` for every K below kernel_feature::count, indexed by K.
template <template <uint32_t> class Kernel, uint32_t... K>
constexpr std::array<PathKernel, sizeof...(K)> make_path_kernel_table(std::integer_sequence<uint32_t, K...>) {
    return {&Kernel<K>::trace...};
}
template <template <uint32_t> class Kernel>
constexpr std::array<PathKernel, kernel_feature::count> path_kernel_table() {
    return make_path_kernel_table<Kernel>(std::make_integer_sequence<uint32_t, kernel_feature::count>{});
}

}  // namespace glint
