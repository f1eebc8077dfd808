#pragma once

#include "geometry/aabb.h"

namespace glint {

/// The parallelogram q + a u + b v for a, b in [0, 1]. Its geometric normal is normalize(cross(u, v)).
struct Quad {
    Vec3 q{0.0f}, u{1.0f, 0.0f, 0.0f}, v{0.0f, 1.0f, 0.0f};
};

/// A quad with the plane constants its intersection test needs, precomputed once.
struct QuadPrim {
    Vec3 q, u, v;
    Vec3 normal;  ///< unit, along cross(u, v)
    float plane_d;  ///< dot(normal, q)
    Vec3 w;  ///< cross(u, v) / |cross(u, v)|^2, maps plane offsets to (a, b)

    static QuadPrim make(const Quad& quad) {
        Vec3 n = cross(quad.u, quad.v);
        Vec3 unit = safe_normalize(n);
        return {quad.q, quad.u, quad.v, unit, dot(unit, quad.q), n / dot(n, n)};
    }
};

inline Aabb quad_bounds(const Quad& quad) {
    Aabb b = Aabb::of_point(quad.q);
    b.expand(quad.q + quad.u);
    b.expand(quad.q + quad.v);
    b.expand(quad.q + quad.u + quad.v);
    return b.padded(1e-4f);
}

/// Distance in (t_min, t_max) where the ray meets the quad, with its (a, b) coordinates in `uv`.
inline bool intersect_quad(const QuadPrim& quad, const Ray& ray, float t_min, float t_max, float* t, Vec2* uv) {
    float denom = dot(quad.normal, ray.direction);
    // Parallel to the plane: |denom| < 1e-12 |direction|, squared to spare a square root per test.
    if (denom * denom < 1e-24f * dot(ray.direction, ray.direction)) return false;
    float th = (quad.plane_d - dot(quad.normal, ray.origin)) / denom;
    if (!(th > t_min && th < t_max)) return false;
    Vec3 offset = ray.at(th) - quad.q;
    float a = dot(quad.w, cross(offset, quad.v));
    float b = dot(quad.w, cross(quad.u, offset));
    if (a < 0.0f || a > 1.0f || b < 0.0f || b > 1.0f) return false;
    *t = th;
    *uv = Vec2(a, b);
    return true;
}

}  // namespace glint
