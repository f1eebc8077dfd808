#pragma once

#include "geometry/ray.h"

#include <algorithm>

namespace glint {

/// Axis-aligned bounding box; empty when lower > upper on any axis.
struct Aabb {
    Vec3 lower{infinity};
    Vec3 upper{-infinity};

    static Aabb of_point(Vec3 p) { return {p, p}; }
    bool empty() const { return lower.x > upper.x || lower.y > upper.y || lower.z > upper.z; }
    void expand(Vec3 p) {
        lower = glm::min(lower, p);
        upper = glm::max(upper, p);
    }
    void expand(const Aabb& b) {
        lower = glm::min(lower, b.lower);
        upper = glm::max(upper, b.upper);
    }
    Vec3 extent() const { return upper - lower; }
    Vec3 centroid() const { return 0.5f * (lower + upper); }
    /// Surface area (0 for an empty box).
    float area() const {
        if (empty()) return 0.0f;
        Vec3 e = extent();
        return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
    }
    /// Grows the box by a relative and absolute margin, to cover rounding in the shapes' own tests.
    Aabb padded(float absolute) const {
        Vec3 pad = Vec3(absolute) + 1e-6f * glm::max(glm::abs(lower), glm::abs(upper));
        return {lower - pad, upper + pad};
    }
};

inline Aabb merge(Aabb a, const Aabb& b) {
    a.expand(b);
    return a;
}

/// max(a, b) that returns b when a is NaN; one maxss, where std::fmax is a library call.
inline float max_or_second(float a, float b) { return a > b ? a : b; }
/// min(a, b) that returns b when a is NaN.
inline float min_or_second(float a, float b) { return a < b ? a : b; }

/// Slab test of a ray (given its reciprocal direction) against a box over (t_min, t_max).
/// Returns the entry distance, or +infinity when the ray misses.
inline float intersect_aabb(const Aabb& box, Vec3 origin, Vec3 inv_dir, float t_min, float t_max) {
    // Near and far planes by the sign bit of the reciprocal, so that -0 (inv = -inf) counts as negative. A
    // ray lying in a slab's plane, parallel to it, gives 0 * inf = NaN for that plane, which max_or_second /
    // min_or_second drop: the closed slab holds the ray for every t, as it should (pbrt-v4's
    // Bounds3::IntersectP drops the NaN the same way). The wide BVH's node test does exactly this, a register of boxes at a time.
    float enter = t_min, exit = t_max;
    for (int axis = 2; axis >= 0; --axis) {
        bool negative = std::signbit(inv_dir[axis]);
        float near = negative ? box.upper[axis] : box.lower[axis], far = negative ? box.lower[axis] : box.upper[axis];
        enter = max_or_second((near - origin[axis]) * inv_dir[axis], enter);
        exit = min_or_second((far - origin[axis]) * inv_dir[axis], exit);
    }
    // Conservative rounding (Ize 2013): widen the exit by 2 ulps' worth.
    return enter <= exit * 1.00000024f ? enter : infinity;
}

}  // namespace glint
