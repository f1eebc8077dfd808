#pragma once
// Four spheres laid out for one 4-wide test: a leaf of the wide BVH.

#include "geometry/sphere.h"
#include "math/simd.h"

namespace glint {

/// Up to four spheres, structure of arrays. An unused lane has a NaN radius, which no ray hits.
struct alignas(16) SphereBlock {
    float cx[4], cy[4], cz[4], radius[4];
    float mx[4], my[4], mz[4];  ///< motion over the shutter: centre(time) = c + time * m
    uint32_t prim[4];  ///< the owner's primitive index of each lane

    void set(int lane, const Sphere& s, uint32_t prim_index) {
        cx[lane] = s.center.x, cy[lane] = s.center.y, cz[lane] = s.center.z, radius[lane] = s.radius;
        mx[lane] = s.motion.x, my[lane] = s.motion.y, mz[lane] = s.motion.z;
        prim[lane] = prim_index;
    }
    static SphereBlock make_empty() {
        SphereBlock b{};
        for (int i = 0; i < 4; ++i) b.radius[i] = std::numeric_limits<float>::quiet_NaN(), b.prim[i] = ~0u;
        return b;
    }
};

/// The lane of the nearest sphere of the block that the ray meets in (t_min, t_max), or -1, with its
/// distance in `t`. Computes exactly what intersect_sphere() does for each sphere, four at a time; a tie
/// goes to the lower lane, as a scalar loop over the lanes would. `motion` false skips the motion terms,
/// which for a static sphere (motion 0) changes nothing: c + time * 0 is c.
template <bool motion>
GLINT_HOT_INLINE int intersect_sphere_block(const SphereBlock& s, const Ray& ray, float t_min, float t_max, float* t) {
    V4 c{F4::load(s.cx), F4::load(s.cy), F4::load(s.cz)};
    if constexpr (motion) {
        F4 time(ray.time);
        c = c + V4{time * F4::load(s.mx), time * F4::load(s.my), time * F4::load(s.mz)};
    }
    V4 d{F4(ray.direction.x), F4(ray.direction.y), F4(ray.direction.z)};
    V4 f = V4{F4(ray.origin.x), F4(ray.origin.y), F4(ray.origin.z)} - c;
    F4 r = F4::load(s.radius);
    F4 a(dot(ray.direction, ray.direction));
    F4 b = dot(f, d);
    F4 rr = r * r;
    F4 cc = dot(f, f) - rr;
    V4 l = f - (b / a) * d;
    F4 disc = a * (rr - dot(l, l));
    Mask4 real = disc >= F4(0.0f);
    if (!real.any()) return -1;
    F4 q = -(b + copysign(sqrt(disc), b));
    Mask4 tangent = q == F4(0.0f);
    F4 t0 = select(tangent, F4(0.0f), cc / q), t1 = select(tangent, F4(0.0f), q / a);
    Mask4 swap = t0 > t1;
    F4 lo = select(swap, t1, t0), hi = select(swap, t0, t1);
    F4 tmin(t_min), tmax(t_max);
    Mask4 lo_ok = (lo > tmin) & (lo < tmax), hi_ok = (hi > tmin) & (hi < tmax);
    int hits = (real & (lo_ok | hi_ok)).bits();
    if (!hits) return -1;
    return nearest_lane(hits, select(lo_ok, lo, hi), t_max, t);
}

}  // namespace glint
