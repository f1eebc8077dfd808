#pragma once

#include "geometry/aabb.h"
#include "math/float_error.h"

namespace glint {

/// A sphere whose centre moves linearly with shutter time: centre(time) = center + time * motion.
struct Sphere {
    Vec3 center{0.0f};
    Vec3 motion{0.0f};
    float radius = 1.0f;

    Vec3 center_at(float time) const { return center + time * motion; }
};

/// Bounds of the sphere over shutter times [time0, time1].
inline Aabb sphere_bounds(const Sphere& s, float time0, float time1) {
    Vec3 r(std::fabs(s.radius));
    Aabb b{s.center_at(time0) - r, s.center_at(time0) + r};
    b.expand(Aabb{s.center_at(time1) - r, s.center_at(time1) + r});
    return b;
}

/// Both distances where the ray's line meets the sphere, t_near <= t_far (either may be negative).
/// The discriminant (a quarter of the usual one) is a r^2 - |f x d|^2, f the offset of the origin from the
/// centre: by Lagrange's identity it equals a c' - b^2 (c' = |f|^2 - r^2), without that difference's
/// cancellation, which loses a small sphere far from the origin. It is as accurate as the form of Haines et
/// al., "Precision improvements for ray/sphere intersection" (Ray Tracing Gems ch. 7), a (r^2 - |f - (b/a)
/// d|^2), whose perpendicular f - (b/a) d it gives without that form's division on the way: a shorter chain
/// of dependent operations, which is what the sphere tests of the BVH's leaves wait on. Each component of
/// f x d errs by a few ulps of its two products, which for a ray aimed near the centre are small.
inline bool sphere_line_interval(const Sphere& s, const Ray& ray, float* t_near, float* t_far) {
    Vec3 f = ray.origin - s.center_at(ray.time);
    Vec3 d = ray.direction;
    float a = dot(d, d);
    float b = dot(f, d);  // half of the usual b
    float rr = s.radius * s.radius;
    float c = dot(f, f) - rr;
    Vec3 x = cross(f, d);
    float disc = a * rr - dot(x, x);
    if (!(disc >= 0.0f)) return false;
    float q = -(b + std::copysign(std::sqrt(disc), b));
    float t0, t1;
    if (q == 0.0f) {
        t0 = t1 = 0.0f;  // tangent ray starting on the sphere
    } else {
        t0 = c / q;
        t1 = q / a;
    }
    if (t0 > t1) std::swap(t0, t1);
    *t_near = t0;
    *t_far = t1;
    return true;
}

/// Nearest distance in (t_min, t_max) where the ray meets the sphere's surface. A ray spawned with
/// offset_ray_origin() from a point of this sphere starts on the side it leaves to, so the root it left from
/// comes out negative and is never taken.
inline bool intersect_sphere(const Sphere& s, const Ray& ray, float t_min, float t_max, float* t) {
    float t0, t1;
    if (!sphere_line_interval(s, ray, &t0, &t1)) return false;
    if (t0 > t_min && t0 < t_max) {
        *t = t0;
        return true;
    }
    if (t1 > t_min && t1 < t_max) {
        *t = t1;
        return true;
    }
    return false;
}

/// The surface point where `ray` meets the sphere at distance `t`, re-projected onto the sphere (centre plus
/// radius times the unit offset), with `error` bounding per axis how far it may lie from the true surface and
/// `normal` the outward unit normal. All in the sphere's own space.
inline Vec3 sphere_surface_point(const Sphere& s, const Ray& ray, float t, Vec3* error, Vec3* normal) {
    Vec3 c = s.center_at(ray.time);
    Vec3 n = safe_normalize(ray.at(t) - c);
    *normal = n;
    // c carries up to two roundings of |center| + |time * motion|; radius * n and the sum add a few ulps of
    // the radius and of the result (pbrt-v4 bounds its origin-centred sphere by gamma(5) |p|).
    *error = gamma_bound(7) * (abs(s.center) + abs(ray.time * s.motion) + Vec3(s.radius));
    return c + s.radius * n;
}

/// Texture coordinates of a point on the unit sphere given by its outward unit normal: u from the angle about
/// +y starting at -x, v from the south pole (the books' convention).
inline Vec2 sphere_uv(Vec3 n) {
    float theta = std::acos(std::fmin(1.0f, std::fmax(-1.0f, -n.y)));
    float phi = std::atan2(-n.z, n.x) + pi;
    return Vec2(phi / (2.0f * pi), theta / pi);
}

}  // namespace glint
