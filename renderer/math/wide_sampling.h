#pragma once
// The books' Lambertian scatter and the spawn of the ray it turns into, a register of paths at a time:
// each lane computes what sample_uniform_sphere(), safe_normalize() and offset_ray_origin() compute for
// one path, the same operations in the same order (-ffp-contract=off), so the same bits.

#include "math/float_error.h"
#include "math/sampling.h"
#include "math/simd.h"

namespace glint {

/// cos_sin_small() per lane: (cos, sin) of x in [-pi/4, pi/4].
template <class F>
GLINT_HOT_INLINE void cos_sin_small_wide(F x, F& c, F& s) {
    F y = x * x;
    s = x + x * y * (F(-0.16666654609549894f) + y * (F(0.008332160761922438f) + y * F(-0.00019515283199114043f)));
    c = F(1.0f) + y * (F(-0.499999997251234f) +
                       y * (F(0.04166662332561918f) + y * (F(-0.001388676382632705f) + y * F(2.4390453190232325e-05f))));
}

/// cos_sin_turn() per lane: (cos, sin) of 2 pi u.
template <class F>
GLINT_HOT_INLINE void cos_sin_turn_wide(F u, F& cos_out, F& sin_out) {
    F quarters = F(4.0f) * u;
    F q = (quarters + F(0x1p23f)) - F(0x1p23f);
    F c, s;
    cos_sin_small_wide((quarters - q) * F(pi / 2.0f), c, s);
    F k = bits_and(truncate_to_int(q), F::int_splat(3));
    typename F::Mask odd = int_equal(bits_and(k, F::int_splat(1)), F::int_splat(1));
    F cx = select(odd, s, c), sy = select(odd, c, s);
    cos_out = bits_xor(cx, int_shift_left<30>(bits_and(int_add(k, F::int_splat(1)), F::int_splat(2))));
    sin_out = bits_xor(sy, int_shift_left<30>(bits_and(k, F::int_splat(2))));
}

/// offset_ray_origin(p, error, n, direction) per lane.
template <class F>
GLINT_HOT_INLINE V3<F> offset_ray_origin_wide(const V3<F>& p, const V3<F>& error, const V3<F>& n, const V3<F>& direction) {
    F along = dot(abs(n), error);
    V3<F> offset = along * n;
    typename F::Mask inward = dot(direction, n) < F(0.0f);
    offset = {select(inward, -offset.x, offset.x), select(inward, -offset.y, offset.y), select(inward, -offset.z, offset.z)};
    V3<F> po = p + offset;
    auto away = [](F q, F off) {
        F zero(0.0f);
        return select(off > zero, next_float_up_wide(q), select(off < zero, next_float_down_wide(q), q));
    };
    return {away(po.x, offset.x), away(po.y, offset.y), away(po.z, offset.z)};
}

/// Paths at Lambertian surfaces, structure of arrays: per lane the unit normal facing the incoming ray, the
/// point and its error bound, and the two numbers drawn for the direction (PathSampler::get2d).
struct alignas(lane_align) LambertianLanes {
    float nx[lane_width], ny[lane_width], nz[lane_width];
    float px[lane_width], py[lane_width], pz[lane_width];
    float ex[lane_width], ey[lane_width], ez[lane_width];
    float ux[lane_width], uy[lane_width];
    /// What each lane turns into: the new ray's unit direction and its origin.
    float dx[lane_width], dy[lane_width], dz[lane_width];
    float ox[lane_width], oy[lane_width], oz[lane_width];

    void set(int lane, Vec3 n, Vec3 p, Vec3 error, Vec2 u) {
        nx[lane] = n.x, ny[lane] = n.y, nz[lane] = n.z;
        px[lane] = p.x, py[lane] = p.y, pz[lane] = p.z;
        ex[lane] = error.x, ey[lane] = error.y, ez[lane] = error.z;
        ux[lane] = u.x, uy[lane] = u.y;
    }
    Vec3 normal(int lane) const { return Vec3(nx[lane], ny[lane], nz[lane]); }
    Vec3 point(int lane) const { return Vec3(px[lane], py[lane], pz[lane]); }
    Vec3 error(int lane) const { return Vec3(ex[lane], ey[lane], ez[lane]); }
    Vec3 direction(int lane) const { return Vec3(dx[lane], dy[lane], dz[lane]); }
    Vec3 origin(int lane) const { return Vec3(ox[lane], oy[lane], oz[lane]); }

    /// For every lane: the direction safe_normalize(n + sample_uniform_sphere(u), n), as the Lambertian case of
    /// sample_scatter() draws it, and offset_ray_origin(p, error, n, direction).
    GLINT_HOT_INLINE void scatter_and_spawn() {
        using F = LaneF;
        using V = V3<F>;
        V n = V::load(nx, ny, nz);
        F u0 = F::load(ux), u1 = F::load(uy);
        // sample_uniform_sphere
        F z = F(1.0f) - F(2.0f) * u0;
        F r = sqrt(max_or_second(F(1.0f) - z * z, F(0.0f)));  // std::max(0, x): x when x > 0, else 0
        F c, s;
        cos_sin_turn_wide(u1, c, s);
        V d = n + V{r * c, r * s, z};
        // safe_normalize(d, n)
        F l2 = dot(d, d);
        typename F::Mask ok = l2 > F(1e-30f);
        F length = sqrt(l2);
        V dir{select(ok, d.x / length, n.x), select(ok, d.y / length, n.y), select(ok, d.z / length, n.z)};
        dir.x.store(dx), dir.y.store(dy), dir.z.store(dz);
        V o = offset_ray_origin_wide(V::load(px, py, pz), V::load(ex, ey, ez), n, dir);
        o.x.store(ox), o.y.store(oy), o.z.store(oz);
    }
};

}  // namespace glint
