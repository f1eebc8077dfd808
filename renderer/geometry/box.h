#pragma once
// Axis-aligned boxes as primitives: a closed surface (six faces under one slab test) or a medium's boundary.
// One slab test for the whole box makes it watertight: a ray that crosses the box's boundary always finds
// the face it crosses, edges and corners included, which six separate quads cannot promise.

#include "geometry/aabb.h"
#include "math/float_error.h"

namespace glint {

/// Both distances where the ray's line crosses the box's slabs, t_near <= t_far, and the faces they cross
/// (face = 2 axis + (1 for the upper side)). Robust to zero direction components: a ray parallel to a slab
/// gives +-infinity for it, or NaN when it lies in the slab's plane, which the comparisons drop.
inline bool box_line_interval(const Aabb& box, const Ray& ray, float* t_near, float* t_far, int* face_near,
                              int* face_far) {
    float enter = -infinity, exit = infinity;
    int fn = 0, ff = 0;
    for (int axis = 0; axis < 3; ++axis) {
        float inv = 1.0f / ray.direction[axis];
        float t0 = (box.lower[axis] - ray.origin[axis]) * inv;
        float t1 = (box.upper[axis] - ray.origin[axis]) * inv;
        int f0 = 2 * axis, f1 = 2 * axis + 1;
        // By the sign bit, so that a -0 component (inv = -inf) enters through the upper plane as any other
        // negative one does, and a ray lying in that plane gives NaN there, not for the plane it leaves by.
        if (std::signbit(inv)) {
            std::swap(t0, t1);
            std::swap(f0, f1);
        }
        // NaN (origin in the slab's plane, direction parallel to it) fails both comparisons: no constraint.
        if (t0 > enter) {
            enter = t0;
            fn = f0;
        }
        if (t1 < exit) {
            exit = t1;
            ff = f1;
        }
    }
    if (!(enter <= exit)) return false;
    *t_near = enter;
    *t_far = exit;
    *face_near = fn;
    *face_far = ff;
    return true;
}

/// Nearest distance in (t_min, t_max) where the ray meets the box's surface, and the face hit. Each slab
/// distance is the product of an exactly signed difference (plane - origin) and a reciprocal, so a ray
/// spawned just off a face, on the side it leaves to, never re-hits that face.
inline bool intersect_box(const Aabb& box, const Ray& ray, float t_min, float t_max, float* t, int* face) {
    float t0, t1;
    int f0, f1;
    if (!box_line_interval(box, ray, &t0, &t1, &f0, &f1)) return false;
    if (t0 > t_min && t0 < t_max) {
        *t = t0;
        *face = f0;
        return true;
    }
    if (t1 > t_min && t1 < t_max) {
        *t = t1;
        *face = f1;
        return true;
    }
    return false;
}

/// Outward unit normal of a box face.
inline Vec3 box_face_normal(int face) {
    Vec3 n(0.0f);
    set_component(n, face >> 1, (face & 1) ? 1.0f : -1.0f);
    return n;
}

/// The hit point of `ray` at distance `t` on `face`, exactly on the box's surface: the face's coordinate set
/// exactly, the others clamped into the face. Its error from the surface is therefore zero.
inline Vec3 box_surface_point(const Aabb& box, const Ray& ray, float t, int face) {
    Vec3 p = glm::clamp(ray.at(t), box.lower, box.upper);
    int axis = face >> 1;
    set_component(p, axis, component((face & 1) ? box.upper : box.lower, axis));
    return p;
}

/// Texture coordinates of a point on a box face: the (a, b) coordinates of the books' six quads, whose
/// corner and edges are listed beside each case.
inline Vec2 box_face_uv(const Aabb& box, Vec3 p, int face) {
    Vec3 r = (p - box.lower) / box.extent();  // 0..1 across the box per axis
    switch (face) {
        case 5: return Vec2(r.x, r.y);  // front (+z): corner (min.x, min.y, max.z), u = +x, v = +y
        case 1: return Vec2(1.0f - r.z, r.y);  // right (+x): corner (max.x, min.y, max.z), u = -z, v = +y
        case 4: return Vec2(1.0f - r.x, r.y);  // back (-z): corner (max.x, min.y, min.z), u = -x, v = +y
        case 0: return Vec2(r.z, r.y);  // left (-x): corner min, u = +z, v = +y
        case 3: return Vec2(r.x, 1.0f - r.z);  // top (+y): corner (min.x, max.y, max.z), u = +x, v = -z
        default: return Vec2(r.x, r.z);  // bottom (-y): corner min, u = +x, v = +z
    }
}

}  // namespace glint
