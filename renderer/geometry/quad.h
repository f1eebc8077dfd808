#pragma once

#include "geometry/aabb.h"
#include "math/float_error.h"

namespace glint {

/// The parallelogram q + a u + b v for a, b in [0, 1]. Its geometric normal is normalize(cross(u, v)).
struct Quad {
    Vec3 q{0.0f}, u{1.0f, 0.0f, 0.0f}, v{0.0f, 1.0f, 0.0f};
};

/// A quad with the plane constants its intersection test needs, precomputed once.
struct QuadPrim {
    Vec3 q, u, v;
    Vec3 normal;  ///< unit, along cross(u, v)
    Vec3 w;  ///< cross(u, v) / |cross(u, v)|^2, maps plane offsets to (a, b)
    /// u and v each lie along a coordinate axis: the quad's points are then rounded monotonically and its
    /// edges exactly where they are given, so it needs no inset from its edges (quad_surface_point).
    bool axis_aligned = false;
    /// 1 on each axis along which u or v has a component, 0 on the others (where the quad's points are
    /// exactly q's coordinate): quad_surface_point's error bound is multiplied by it.
    Vec3 spanned{1.0f};

    static QuadPrim make(const Quad& quad) {
        Vec3 n = cross(quad.u, quad.v);
        auto on_axis = [](Vec3 e) { return (e.x != 0.0f) + (e.y != 0.0f) + (e.z != 0.0f) == 1; };
        Vec3 spanned;
        for (int i = 0; i < 3; ++i) spanned[i] = quad.u[i] == 0.0f && quad.v[i] == 0.0f ? 0.0f : 1.0f;
        return {quad.q, quad.u, quad.v, safe_normalize(n), n / dot(n, n), on_axis(quad.u) && on_axis(quad.v), spanned};
    }
};

/// How far past its edges, relative to the edge lengths, a quad's test accepts a hit. Quads that share an
/// edge then overlap by this much, so that rounding cannot open a gap between them that a ray slips through.
inline constexpr float quad_edge_margin = 0x1p-16f;

inline Aabb quad_bounds(const Quad& quad) {
    Vec3 mu = quad_edge_margin * quad.u, mv = quad_edge_margin * quad.v;
    Aabb b = Aabb::of_point(quad.q - mu - mv);
    b.expand(quad.q + quad.u + mu - mv);
    b.expand(quad.q + quad.v - mu + mv);
    b.expand(quad.q + quad.u + quad.v + mu + mv);
    return b.padded(0.0f);
}

/// Distance in (t_min, t_max) where the ray meets the quad, with its (a, b) coordinates in `uv`. A hit is
/// only reported when the origin lies off the quad's plane by more than the rounding error of that test, so
/// a ray can never re-hit the quad it leaves.
inline bool intersect_quad(const QuadPrim& quad, const Ray& ray, float t_min, float t_max, float* t, Vec2* uv) {
    float denom = dot(quad.normal, ray.direction);
    // Parallel to the plane: |denom| < 1e-12 |direction|, squared to spare a square root per test.
    if (denom * denom < 1e-24f * dot(ray.direction, ray.direction)) return false;
    // The signed distance from the plane is taken from q - origin, exact for nearby points (Sterbenz), so
    // its error scales with the distance to the quad rather than with the coordinates' size.
    float num;
    if (!plane_distance_is_certain(quad.normal, quad.q - ray.origin, &num)) return false;
    float th = num / denom;
    if (!(th > t_min && th < t_max)) return false;
    Vec3 offset = ray.at(th) - quad.q;
    float a = dot(quad.w, cross(offset, quad.v));
    float b = dot(quad.w, cross(quad.u, offset));
    constexpr float lo = -quad_edge_margin, hi = 1.0f + quad_edge_margin;
    if (a < lo || a > hi || b < lo || b > hi) return false;
    *t = th;
    *uv = Vec2(a, b);
    return true;
}

/// The point q + a u + b v of a hit with coordinates `ab` (clamped to the quad), on the quad's plane up to
/// the rounding bounded per axis by `error`; exact on the axes along which u and v are both zero, so a quad
/// in the plane y = c gives points with y exactly c.
inline Vec3 quad_surface_point(const QuadPrim& quad, Vec2 ab, Vec3* error) {
    float a = std::min(std::max(ab.x, 0.0f), 1.0f), b = std::min(std::max(ab.y, 0.0f), 1.0f);  // minss / maxss
    Vec3 p = quad.q + a * quad.u + b * quad.v;
    // The bound is finite and not negative, so the product with `spanned` is it or +0 exactly.
    *error = gamma_bound(7) * (abs(quad.q) + abs(a * quad.u) + abs(b * quad.v)) * quad.spanned;
    return p;
}

}  // namespace glint
