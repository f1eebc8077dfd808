#pragma once
// Affine transforms named by their frames: `world_from_object.point(p)` takes an object-space point to world.

#include "math/float_error.h"

namespace glint {

/// p' = linear * p + translation, with the inverse kept beside it: the single-precision form the renderer
/// applies to rays and hit points. Built by rounding a DTransform (DTransform::to_float).
struct Transform {
    Mat3 linear{1.0f};
    Vec3 translation{0.0f};
    Mat3 inverse_linear{1.0f};
    Mat3 abs_linear{1.0f};  ///< |linear| entry by entry, for error bounds

    static Transform identity() { return {}; }

    Vec3 point(Vec3 p) const { return linear * p + translation; }
    /// Transforms a point known to within `p_error` per axis; `out_error` bounds the result's error, the
    /// input's carried through plus the rounding of this product (pbrt-v4's Transform::operator() bounds).
    Vec3 point(Vec3 p, Vec3 p_error, Vec3* out_error) const;
    /// For a transform applied to rays (object_from_world): the rounding error, per axis and expressed back in
    /// the source space through `back` (world_from_object), of applying it to a point near `p`. A ray
    /// spawned at p is offset by at least this much, so its transformed origin still lies on the side the ray
    /// leaves to.
    Vec3 rounding_error_seen_from(Vec3 p, const Transform& back) const;
    /// |linear| v, with every entry of the matrix taken by magnitude: maps an error bound through the transform.
    Vec3 abs_linear_times(Vec3 v) const { return abs_linear * v; }
    Vec3 vector(Vec3 v) const { return linear * v; }
    /// Transforms a surface normal (inverse transpose); not normalised.
    Vec3 normal(Vec3 n) const { return glm::transpose(inverse_linear) * n; }
    bool is_identity() const { return linear == Mat3(1.0f) && translation == Vec3(0.0f); }
};

/// A transform in double precision, as a scene description composes its instance placements: exact enough
/// that translations of a million units and scales of 1e-4 compose without losing the small object placed.
/// Rounded to a float Transform only once it maps to render space (to_float).
struct DTransform {
    DMat3 linear{1.0};
    DVec3 translation{0.0};
    DMat3 inverse_linear{1.0};

    static DTransform translate(DVec3 offset);
    /// Right-handed rotation by `degrees` about `axis` (any non-zero length).
    static DTransform rotate(DVec3 axis, double degrees);
    /// Non-zero factors per axis.
    static DTransform scale(DVec3 factors);

    DVec3 point(DVec3 p) const { return linear * p + translation; }
    DVec3 vector(DVec3 v) const { return linear * v; }
    DVec3 normal(DVec3 n) const { return glm::transpose(inverse_linear) * n; }
    DTransform inverse() const { return {inverse_linear, -(inverse_linear * translation), linear}; }
    /// The float transform nearest to this one, its inverse rounded from the double inverse.
    Transform to_float() const;
};

/// The transform that applies `first`, then `second`.
DTransform then(const DTransform& first, const DTransform& second);

}  // namespace glint
