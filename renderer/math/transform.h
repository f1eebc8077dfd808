#pragma once
// Affine transforms named by their frames: `world_from_object.point(p)` takes an object-space point to world.

#include "math/math.h"

namespace glint {

/// p' = linear * p + translation, with the inverse kept beside it.
struct Transform {
    Mat3 linear{1.0f};
    Vec3 translation{0.0f};
    Mat3 inverse_linear{1.0f};

    static Transform identity() { return {}; }
    static Transform translate(Vec3 offset);
    /// Right-handed rotation by `degrees` about the unit `axis`.
    static Transform rotate(Vec3 axis, float degrees);
    static Transform scale(Vec3 factors);

    Vec3 point(Vec3 p) const { return linear * p + translation; }
    Vec3 vector(Vec3 v) const { return linear * v; }
    /// Transforms a surface normal (inverse transpose); not normalised.
    Vec3 normal(Vec3 n) const { return glm::transpose(inverse_linear) * n; }
    Transform inverse() const { return {inverse_linear, -(inverse_linear * translation), linear}; }
    bool is_identity() const { return linear == Mat3(1.0f) && translation == Vec3(0.0f); }
};

/// The transform that applies `first`, then `second`.
Transform then(const Transform& first, const Transform& second);

}  // namespace glint
