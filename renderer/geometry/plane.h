#pragma once

#include "geometry/ray.h"
#include "math/float_error.h"

namespace glint {

/// The infinite plane through `point` with unit normal `normal`. Unbounded: it lives beside the BVH.
struct Plane {
    Vec3 point{0.0f};
    Vec3 normal{0.0f, 1.0f, 0.0f};
};

/// Where the ray's line meets the plane, always written to `t`, and whether that is a hit in (t_min, t_max)
/// (intersect_plane's answer), without a branch: a caller can take the hit in selects, since whether a
/// scattered ray meets the floor is a coin toss. As for quads, a hit is only reported when the origin lies
/// off the plane by more than the test's rounding error, so a ray never re-hits the plane it leaves. A zero
/// denom needs no test of its own: a certain, so nonzero, num over it is an infinity, which no (t_min, t_max)
/// holds.
inline bool plane_candidate(const Plane& plane, const Ray& ray, float t_min, float t_max, float* t) {
    float denom = dot(plane.normal, ray.direction);
    float num;
    bool certain = plane_distance_is_certain(plane.normal, plane.point - ray.origin, &num);
    float th = num / denom;
    *t = th;
    return certain & (th > t_min) & (th < t_max);
}

/// plane_candidate() for a plane whose normal lies along `axis` (plane_axis): the same distance bit for bit
/// and the same answer for any ray without a NaN, from one coordinate. The dot products of the general test
/// add exact zeros to the axis's product there, so each is that product (or a zero, which both tests refuse).
inline bool axis_plane_candidate(const Plane& plane, int axis, const Ray& ray, float t_min, float t_max, float* t) {
    float n = component(plane.normal, axis);
    float denom = n * component(ray.direction, axis);
    float offset = component(plane.point, axis) - component(ray.origin, axis);
    float num = n * offset;
    bool certain = std::fabs(num) > gamma_bound(4) * (std::fabs(n) * std::fabs(offset));
    float th = num / denom;
    *t = th;
    return certain & (th > t_min) & (th < t_max);
}

/// Distance in (t_min, t_max) where the ray meets the plane (plane_candidate, with a branch).
inline bool intersect_plane(const Plane& plane, const Ray& ray, float t_min, float t_max, float* t) {
    float th;
    if (!plane_candidate(plane, ray, t_min, t_max, &th)) return false;
    *t = th;
    return true;
}

/// The axis a plane's normal lies along (0, 1 or 2), or -1 when it is not axis-aligned.
inline int plane_axis(const Plane& plane) {
    const Vec3& n = plane.normal;
    if (n.y == 0.0f && n.z == 0.0f) return 0;
    if (n.x == 0.0f && n.z == 0.0f) return 1;
    if (n.x == 0.0f && n.y == 0.0f) return 2;
    return -1;
}

/// The hit point of `ray` at distance `t`, re-projected onto the plane, with `error` bounding per axis how far
/// it may lie off the plane. On an axis-aligned plane the coordinate along the normal is set exactly (a point
/// on the plane y = 0 has y == 0) and carries no error.
inline Vec3 plane_surface_point(const Plane& plane, int axis, const Ray& ray, float t, Vec3* error) {
    Vec3 p = ray.at(t);
    if (axis >= 0) {
        set_component(p, axis, component(plane.point, axis));
        *error = Vec3(0.0f);  // exactly on the plane; only the offset along the normal matters for spawning
        return p;
    }
    p -= dot(p - plane.point, plane.normal) * plane.normal;
    *error = gamma_bound(6) * (abs(p) + abs(p - plane.point));
    return p;
}

}  // namespace glint
