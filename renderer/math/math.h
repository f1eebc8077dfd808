#pragma once
// Glint's vocabulary for vectors and small geometric helpers. GLM stays behind this header.

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace glint {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Mat3 = glm::mat3;
/// Double precision, for positions in a scene description: a small object a million units from the origin
/// keeps its shape there, and compile_scene() rounds to float only after moving it near the render origin.
using DVec3 = glm::dvec3;
using DMat3 = glm::dmat3;

/// The float nearest to each component.
inline Vec3 to_float(DVec3 v) { return Vec3(v); }
/// Linear RGB radiance or reflectance.
using Color = glm::vec3;

inline constexpr float pi = 3.14159265358979323846f;
inline constexpr float inv_pi = 1.0f / pi;
inline constexpr float infinity = std::numeric_limits<float>::infinity();

using glm::cross;
using glm::dot;
using glm::length;
using glm::normalize;

/// Component i (0, 1 or 2) of v, without the branches of glm's operator[], which switches on the index (a
/// branch or three where the index is only known at run time: a plane's axis, a box's face). Reading is one
/// indexed load.
static_assert(sizeof(Vec3) == 3 * sizeof(float));
inline float component(const Vec3& v, int i) {
    float c;
    std::memcpy(&c, reinterpret_cast<const char*>(&v) + sizeof(float) * static_cast<size_t>(i), sizeof c);
    return c;
}
/// Sets component i of v to c, by a select per component rather than a store at a computed offset: callers
/// read the whole vector next, and a load that spans a narrower store still on its way to the cache waits
/// for it (a failed store-to-load forward: perf put 15% of cover's shading samples just after that load).
inline void set_component(Vec3& v, int i, float c) {
    v.x = i == 0 ? c : v.x;
    v.y = i == 1 ? c : v.y;
    v.z = i == 2 ? c : v.z;
}
inline float length_squared(Vec3 v) { return dot(v, v); }
/// `a` where `take`, else `b`, in bit operations: GCC turns a plain `take ? a : b` in a loop back into a
/// branch, which mispredicts where `take` is random (a scattered ray's plane hit).
template <class T>
    requires(sizeof(T) == 4)
inline T select_bits(bool take, T a, T b) {
    const uint32_t mask = 0u - static_cast<uint32_t>(take);
    return std::bit_cast<T>((std::bit_cast<uint32_t>(a) & mask) | (std::bit_cast<uint32_t>(b) & ~mask));
}
/// v where `keep`, else -v (each sign bit flipped: exactly what negation gives, zeros and NaNs included),
/// without a branch: for a normal turned to face a ray, a side that half the rays take at random.
inline Vec3 negate_unless(bool keep, Vec3 v) {
    uint32_t flip = static_cast<uint32_t>(!keep) << 31;
    auto f = [flip](float c) { return std::bit_cast<float>(std::bit_cast<uint32_t>(c) ^ flip); };
    return Vec3(f(v.x), f(v.y), f(v.z));
}
inline float max_component(Vec3 v) { return std::fmax(v.x, std::fmax(v.y, v.z)); }
inline float min_component(Vec3 v) { return std::fmin(v.x, std::fmin(v.y, v.z)); }
inline float radians(float degrees) { return degrees * (pi / 180.0f); }
/// Degrees to radians in double precision, for descriptions (cameras, instance rotations).
inline double radians_double(double degrees) { return degrees * (3.14159265358979323846 / 180.0); }
inline bool is_finite(Vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
inline bool is_finite(DVec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
/// Rec. 709 luminance of linear RGB, in any precision.
template <class T>
T luminance(T r, T g, T b) {
    return T(0.2126) * r + T(0.7152) * g + T(0.0722) * b;
}
inline float luminance(Color c) { return luminance(c.r, c.g, c.b); }

/// Unit vector along v, or `fallback` when v has (near) zero length.
[[gnu::always_inline]] inline Vec3 safe_normalize(Vec3 v, Vec3 fallback = Vec3(0, 0, 1)) {
    float l2 = length_squared(v);
    return l2 > 1e-30f ? v / std::sqrt(l2) : fallback;
}

/// Mirror direction of `d` about the unit normal `n`; `d` points towards the surface and so does not the result.
inline Vec3 reflect(Vec3 d, Vec3 n) { return d - 2.0f * dot(d, n) * n; }

/// Refracts the unit direction `d` (pointing towards the surface) through the unit normal `n` (on d's side,
/// dot(d, n) <= 0) with relative index `eta` = eta_incident / eta_transmitted. Returns false under total
/// internal reflection, leaving `out` untouched.
inline bool refract(Vec3 d, Vec3 n, float eta, Vec3* out) {
    float cos_i = std::fmin(-dot(d, n), 1.0f);
    float sin2_t = eta * eta * (1.0f - cos_i * cos_i);
    if (sin2_t > 1.0f) return false;
    float cos_t = std::sqrt(1.0f - sin2_t);
    *out = eta * d + (eta * cos_i - cos_t) * n;
    return true;
}

/// Schlick's approximation of Fresnel reflectance for the cosine of the incident angle and relative index `eta`.
inline float schlick_reflectance(float cos_i, float eta) {
    float r0 = (1.0f - eta) / (1.0f + eta);
    r0 *= r0;
    float m = 1.0f - cos_i;
    return r0 + (1.0f - r0) * (m * m) * (m * m) * m;
}

/// An orthonormal basis around a unit vector `n` (Duff et al. 2017, "Building an orthonormal basis, revisited").
struct Frame {
    Vec3 s, t, n;
    static Frame from_normal(Vec3 n) {
        float sign = std::copysign(1.0f, n.z);
        float a = -1.0f / (sign + n.z);
        float b = n.x * n.y * a;
        return {Vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3(b, sign + n.y * n.y * a, -n.y), n};
    }
    /// Local coordinates of a world vector.
    Vec3 to_local(Vec3 v) const { return Vec3(dot(v, s), dot(v, t), dot(v, n)); }
    /// World vector from local coordinates.
    Vec3 from_local(Vec3 v) const { return v.x * s + v.y * t + v.z * n; }
};

}  // namespace glint
