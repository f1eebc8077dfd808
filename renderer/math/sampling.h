#pragma once
// Warps from the unit square to common domains. Each takes uniform samples in [0,1)^2.

#include "math/math.h"

#include <algorithm>

namespace glint {

/// Uniform direction on the unit sphere; pdf 1 / (4 pi) per steradian.
inline Vec3 sample_uniform_sphere(Vec2 u) {
    float z = 1.0f - 2.0f * u.x;
    float r = std::sqrt(std::max(0.0f, 1.0f - z * z));  // std::max: one instruction, fmax is a call
    float phi = 2.0f * pi * u.y;
    return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}
inline constexpr float uniform_sphere_pdf() { return 1.0f / (4.0f * pi); }

/// Uniform point on the unit disk (Shirley-Chiu concentric map); pdf 1 / pi per unit area.
inline Vec2 sample_uniform_disk(Vec2 u) {
    Vec2 o = 2.0f * u - Vec2(1.0f);
    if (o.x == 0.0f && o.y == 0.0f) return Vec2(0.0f);
    float r, theta;
    if (std::fabs(o.x) > std::fabs(o.y)) {
        r = o.x;
        theta = (pi / 4.0f) * (o.y / o.x);
    } else {
        r = o.y;
        theta = (pi / 2.0f) - (pi / 4.0f) * (o.x / o.y);
    }
    return r * Vec2(std::cos(theta), std::sin(theta));
}

}  // namespace glint
