#pragma once
// Spheres laid out for one SIMD test: a leaf of the wide BVH, as many as the widest register holds
// (simd_width: 8 with AVX2, else 4).

#include "geometry/sphere.h"
#include "math/simd.h"

namespace glint {

/// Up to simd_width spheres, structure of arrays. An unused lane has a NaN radius, which no ray hits.
struct alignas(32) SphereBlock {
    float cx[simd_width], cy[simd_width], cz[simd_width], radius[simd_width];
    float mx[simd_width], my[simd_width], mz[simd_width];  ///< motion over the shutter: centre(time) = c + time * m
    uint32_t prim[simd_width];  ///< the owner's primitive index of each lane

    void set(int lane, const Sphere& s, uint32_t prim_index) {
        cx[lane] = s.center.x, cy[lane] = s.center.y, cz[lane] = s.center.z, radius[lane] = s.radius;
        mx[lane] = s.motion.x, my[lane] = s.motion.y, mz[lane] = s.motion.z;
        prim[lane] = prim_index;
    }
    static SphereBlock make_empty() {
        SphereBlock b{};
        for (int i = 0; i < simd_width; ++i) b.radius[i] = std::numeric_limits<float>::quiet_NaN(), b.prim[i] = ~0u;
        return b;
    }
};

/// The lane of the nearest sphere of the block that the ray meets in (t_min, t_max), or -1, with its
/// distance in `t`. Computes exactly what intersect_sphere() does for each sphere, a register at a time; a
/// tie goes to the lower lane, as a scalar loop over the lanes would. `motion` false skips the motion terms,
/// which for a static sphere (motion 0) changes nothing: c + time * 0 is c.
template <bool motion>
GLINT_HOT_INLINE int intersect_sphere_block(const SphereBlock& s, const Ray& ray, float t_min, float t_max, float* t) {
    using F = WideF;
    using V = V3<F>;
    V c = V::load(s.cx, s.cy, s.cz);
    if constexpr (motion) c = c + F(ray.time) * V::load(s.mx, s.my, s.mz);
    V d = V::broadcast(ray.direction.x, ray.direction.y, ray.direction.z);
    V f = V::broadcast(ray.origin.x, ray.origin.y, ray.origin.z) - c;
    F r = F::load(s.radius);
    F a(dot(ray.direction, ray.direction));
    F b = dot(f, d);
    F rr = r * r;
    F cc = dot(f, f) - rr;
    V x = cross(f, d);
    F disc = a * rr - dot(x, x);
    typename F::Mask real = disc >= F(0.0f);
    if (!real.any()) return -1;
    F q = -(b + copysign(sqrt(disc), b));
    typename F::Mask tangent = q == F(0.0f);
    F t0 = select(tangent, F(0.0f), cc / q), t1 = select(tangent, F(0.0f), q / a);
    typename F::Mask swap = t0 > t1;
    F lo = select(swap, t1, t0), hi = select(swap, t0, t1);
    F tmin(t_min), tmax(t_max);
    typename F::Mask lo_ok = (lo > tmin) & (lo < tmax), hi_ok = (hi > tmin) & (hi < tmax);
    typename F::Mask hit = real & (lo_ok | hi_ok);
    if (!hit.any()) return -1;
    return nearest_lane(hit, select(lo_ok, lo, hi), t);
}

}  // namespace glint
