#include "scene/scene.h"

namespace glint {

DTransform make_transform(const std::vector<TransformStep>& steps) {
    DTransform t;
    for (const TransformStep& step : steps) {
        switch (step.kind) {
            case TransformStep::Kind::translate: t = then(t, DTransform::translate(step.vector)); break;
            case TransformStep::Kind::rotate: t = then(t, DTransform::rotate(step.vector, step.degrees)); break;
            case TransformStep::Kind::scale: t = then(t, DTransform::scale(step.vector)); break;
        }
    }
    return t;
}

uint32_t Scene::add_texture(TextureDesc texture) {
    textures.push_back(std::move(texture));
    return static_cast<uint32_t>(textures.size() - 1);
}

uint32_t Scene::add_material(Material material, std::string material_name) {
    materials.push_back({std::move(material_name), material});
    return static_cast<uint32_t>(materials.size() - 1);
}

uint32_t Scene::add_group(std::string group_name) {
    groups.push_back({std::move(group_name), {}, {}});
    return static_cast<uint32_t>(groups.size() - 1);
}

uint32_t add_lambertian(Scene& scene, Color albedo) {
    return scene.add_material({MaterialType::lambertian, scene.add_solid(albedo)});
}

uint32_t add_metal(Scene& scene, Color albedo, float fuzz) {
    Material m{MaterialType::metal, scene.add_solid(albedo)};
    m.fuzz = fuzz;
    return scene.add_material(m);
}

uint32_t add_dielectric(Scene& scene, float eta) {
    Material m{MaterialType::dielectric, scene.add_solid(Color(1.0f))};
    m.eta = eta;
    return scene.add_material(m);
}

uint32_t add_diffuse_light(Scene& scene, Color emission, bool two_sided) {
    Material m{MaterialType::diffuse_light, scene.add_solid(emission)};
    m.two_sided = two_sided;
    return scene.add_material(m);
}

uint32_t add_isotropic(Scene& scene, Color albedo) {
    return scene.add_material({MaterialType::isotropic, scene.add_solid(albedo)});
}

}  // namespace glint
