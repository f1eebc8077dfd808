#pragma once
// Floating-point error bounds for single precision, after Higham ("Accuracy and Stability of Numerical
// Algorithms", 2002, section 3.1) as pbrt-v4 uses them (Pharr, Jakob, Humphreys, "Physically Based Rendering",
// 4th ed., section 6.8): a result computed with n roundings lies within gamma(n) |exact| of the exact value.

#include "math/math.h"
#include "math/simd.h"

#include <bit>
#include <cstdint>

namespace glint {

/// Unit roundoff of float: half an ulp of 1.
inline constexpr float float_unit_roundoff = 0x1p-24f;

/// The bound n u / (1 - n u) on the relative error of n successive roundings.
inline constexpr float gamma_bound(int n) {
    return (static_cast<float>(n) * float_unit_roundoff) / (1.0f - static_cast<float>(n) * float_unit_roundoff);
}

/// The next float above v (v itself for +infinity); -0 and +0 both step to the smallest positive float.
inline float next_float_up(float v) {
    if (std::isinf(v) && v > 0.0f) return v;
    if (v == -0.0f) v = 0.0f;
    uint32_t bits = std::bit_cast<uint32_t>(v);
    bits = v >= 0.0f ? bits + 1 : bits - 1;
    return std::bit_cast<float>(bits);
}

/// The next float below v (v itself for -infinity); +0 and -0 both step to the smallest negative float.
inline float next_float_down(float v) {
    if (std::isinf(v) && v < 0.0f) return v;
    if (v == 0.0f) v = -0.0f;
    uint32_t bits = std::bit_cast<uint32_t>(v);
    bits = v > 0.0f ? bits - 1 : bits + 1;
    return std::bit_cast<float>(bits);
}

/// next_float_up() and next_float_down() per lane.
template <class F>
GLINT_HOT_INLINE F next_float_up_wide(F v) {
    F zero(0.0f);
    F w = select(v == zero, zero, v);
    F stepped = int_add(w, select(w >= zero, F::int_splat(1), F::int_splat(-1)));
    return select(v == F(infinity), v, stepped);
}
template <class F>
GLINT_HOT_INLINE F next_float_down_wide(F v) {
    F zero(0.0f);
    F w = select(v == zero, F(-0.0f), v);
    F stepped = int_add(w, select(w > zero, F::int_splat(-1), F::int_splat(1)));
    return select(v == F(-infinity), v, stepped);
}

/// Componentwise |v|. std::fabs is one instruction (a sign mask); glm::abs compiles to compare and branch.
inline Vec3 abs(Vec3 v) { return Vec3(std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)); }

/// The signed distance dot(normal, offset) of a point from a plane, where `offset` runs from the point to
/// the plane's own point (q - origin: exact for nearby points, by Sterbenz), and whether its sign is certain:
/// false when the value lies within the dot product's rounding bound gamma(4) |normal| . |offset|. A ray
/// from an origin whose side of the plane is uncertain must not report that plane: it may be the one the
/// ray leaves (quads, planes).
inline bool plane_distance_is_certain(Vec3 normal, Vec3 offset, float* distance) {
    *distance = dot(normal, offset);
    return std::fabs(*distance) > gamma_bound(4) * dot(abs(normal), abs(offset));
}

}  // namespace glint
