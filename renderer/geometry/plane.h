#pragma once

#include "geometry/ray.h"

namespace glint {

/// The infinite plane through `point` with unit normal `normal`. Unbounded: it lives beside the BVH.
struct Plane {
    Vec3 point{0.0f};
    Vec3 normal{0.0f, 1.0f, 0.0f};
};

/// Distance in (t_min, t_max) where the ray meets the plane.
inline bool intersect_plane(const Plane& plane, const Ray& ray, float t_min, float t_max, float* t) {
    float denom = dot(plane.normal, ray.direction);
    if (denom == 0.0f) return false;
    float th = dot(plane.point - ray.origin, plane.normal) / denom;
    if (!(th > t_min && th < t_max)) return false;
    *t = th;
    return true;
}

}  // namespace glint
