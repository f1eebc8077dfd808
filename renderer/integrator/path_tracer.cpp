#include "integrator/path_tracer.h"

#include <algorithm>

namespace glint {

Color trace_path(const CompiledScene& scene, Ray ray, int max_depth, Rng& rng, uint64_t* segments) {
    Color radiance(0.0f), throughput(1.0f);
    TextureResources resources = scene.texture_resources();
    int depth = 0;
    for (; depth < max_depth; ++depth) {
        ray.key = rng.next_u32();
        Hit hit;
        if (!scene.intersect(ray, ray_epsilon, infinity, &hit)) {
            radiance += throughput * scene.eval_background(ray.direction);
            break;
        }
        uint32_t material_index = 0;
        ShadingPoint sp = scene.shading_point(ray, hit, &material_index);
        const Material& material = scene.materials[material_index];
        Color value(1.0f);
        if (material_uses_texture(material))
            value = eval_texture(scene.textures[material.texture], resources, sp.uv, sp.p);
        if (material.type == MaterialType::diffuse_light) {
            radiance += throughput * eval_emission(material, value, sp.front_face);
            break;
        }
        Scatter scatter;
        if (!sample_scatter(material, value, ray.direction, sp, rng, &scatter)) break;
        throughput *= scatter.attenuation;
        if (throughput == Color(0.0f)) break;
        ray.origin = sp.p;
        ray.direction = scatter.direction;
    }
    if (segments) *segments += static_cast<uint64_t>(std::min(depth + 1, max_depth));
    return radiance;
}

}  // namespace glint
