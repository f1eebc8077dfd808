#include "scene/scene_transform.h"

namespace glint {

Scene scale_and_move(const Scene& scene, double scale, DVec3 offset) {
    Scene s = scene;
    const float fs = static_cast<float>(scale);
    s.camera.look_from = scale * s.camera.look_from + offset;
    s.camera.look_at = scale * s.camera.look_at + offset;
    s.camera.focus_distance = static_cast<float>(scale * s.camera.focus_distance);
    for (size_t g = 0; g < s.groups.size(); ++g) {
        // Group 0 is placed in the world directly; other groups only through instances, whose translations
        // scale with everything else. The offset applies once, at the root.
        DVec3 shift = g == 0 ? offset : DVec3(0.0);
        for (Object& o : s.groups[g].objects) {
            o.density = static_cast<float>(o.density / scale);
            std::visit(
                [&](auto& sh) {
                    using T = std::decay_t<decltype(sh)>;
                    if constexpr (std::is_same_v<T, SphereShape>) {
                        sh.center = scale * sh.center + shift;
                        if (sh.center1) *sh.center1 = scale * *sh.center1 + shift;
                        sh.radius = static_cast<float>(scale * sh.radius);
                    } else if constexpr (std::is_same_v<T, QuadShape>) {
                        sh.q = scale * sh.q + shift;
                        sh.u *= fs;
                        sh.v *= fs;
                    } else if constexpr (std::is_same_v<T, BoxShape>) {
                        sh.min = scale * sh.min + shift;
                        sh.max = scale * sh.max + shift;
                    } else {
                        sh.point = scale * sh.point + shift;
                    }
                },
                o.shape);
        }
        for (Instance& inst : s.groups[g].instances) {
            for (TransformStep& step : inst.transform)
                if (step.kind == TransformStep::Kind::translate) step.vector *= scale;
            if (g == 0 && offset != DVec3(0.0)) inst.transform.push_back({TransformStep::Kind::translate, offset, 0.0});
        }
    }
    for (TextureDesc& t : s.textures) {
        t.frame_origin = scale * t.frame_origin + offset;
        t.frame_scale = static_cast<float>(scale * t.frame_scale);
    }
    return s;
}

}  // namespace glint
