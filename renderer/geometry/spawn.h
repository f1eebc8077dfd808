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
    // Round away from p, so that the rounding of the addition cannot undo the offset: next_float_up() where
    // the offset is positive, next_float_down() where negative. The three axes in one register, without a
    // branch each: the offsets' signs follow the scattered directions, and those branches missed often.
    F4 off(_mm_setr_ps(offset.x, offset.y, offset.z, 0.0f)), q(_mm_setr_ps(po.x, po.y, po.z, 0.0f));
    F4 zero(0.0f);
    F4 away = select(off > zero, next_float_up_wide(q), select(off < zero, next_float_down_wide(q), q));
    alignas(16) float out[4];
    away.store(out);
    return Vec3(out[0], out[1], out[2]);
}

}  // namespace glint
