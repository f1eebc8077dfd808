#pragma once
// Robust ray spawning: a new ray leaves a surface point from an origin pushed just past the point's
// floating-point error bound along the geometric normal, on the side the ray goes, so that it can never
// re-hit the surface it leaves, at any scale or distance from the origin (pbrt-v4, "Physically Based
// Rendering", 4th ed., section 6.8.6). No fixed epsilon: the offset is a few ulps of the point's coordinates.

#include "math/float_error.h"

namespace glint {

/// Origin for a ray leaving surface point `p` along `direction`. `p_error` bounds, per axis, how far the
/// computed `p` may lie from the true surface point; `normal` is the geometric normal (either side, any
/// length). A zero error gives `p` itself: the point is exactly on the surface.
[[gnu::always_inline]] inline Vec3 offset_ray_origin(Vec3 p, Vec3 p_error, Vec3 normal, Vec3 direction) {
    float d = dot(abs(normal), p_error);
    Vec3 offset = d * normal;
    if (dot(direction, normal) < 0.0f) offset = -offset;
    Vec3 po = p + offset;
    // Round away from p, so that the rounding of the addition cannot undo the offset.
    for (int i = 0; i < 3; ++i) {
        if (offset[i] > 0.0f)
            po[i] = next_float_up(po[i]);
        else if (offset[i] < 0.0f)
            po[i] = next_float_down(po[i]);
    }
    return po;
}

}  // namespace glint
