#pragma once
// Quads laid out for one SIMD test: a leaf of the wide BVH (simd_width of them).

#include "geometry/quad.h"
#include "geometry/sphere_block.h"

#include <bit>
#include <cmath>

namespace glint {

/// Up to simd_width quads with their plane constants, structure of arrays. An unused lane has a NaN
/// normal, whose distance test fails.
struct alignas(32) QuadBlock {
    float qx[simd_width], qy[simd_width], qz[simd_width], ux[simd_width], uy[simd_width], uz[simd_width];
    float vx[simd_width], vy[simd_width], vz[simd_width], nx[simd_width], ny[simd_width], nz[simd_width];
    float wx[simd_width], wy[simd_width], wz[simd_width];
    uint32_t prim[simd_width];  ///< the owner's primitive index of each lane
    /// When every quad of the block is axis-aligned (QuadPrim::axis_aligned): each lane's terms along the one
    /// axis its normal and w lie on (intersect_axis_quad_block). Masks are all-ones words where set.
    struct Axis {
        float normal_x[simd_width], normal_y[simd_width];  ///< masks: the normal lies along x / along y (else z)
        float n[simd_width], abs_n[simd_width], w[simd_width], q[simd_width];  ///< normal, |normal|, w, q on that axis
        float a_x[simd_width], a_y[simd_width], a_coef[simd_width];  ///< a's offset component (masks, else z) and factor
        float b_x[simd_width], b_y[simd_width], b_coef[simd_width];  ///< the same for b
    } axis;
    bool axis_aligned = true;

    void set(int lane, const QuadPrim& p, uint32_t prim_index) {
        qx[lane] = p.q.x, qy[lane] = p.q.y, qz[lane] = p.q.z;
        ux[lane] = p.u.x, uy[lane] = p.u.y, uz[lane] = p.u.z;
        vx[lane] = p.v.x, vy[lane] = p.v.y, vz[lane] = p.v.z;
        nx[lane] = p.normal.x, ny[lane] = p.normal.y, nz[lane] = p.normal.z;
        wx[lane] = p.w.x, wy[lane] = p.w.y, wz[lane] = p.w.z;
        prim[lane] = prim_index;
        axis_aligned = axis_aligned && p.axis_aligned;
        if (!p.axis_aligned) return;
        // u and v each lie along one axis, so cross(u, v), the normal and w lie along the third, k, with exact
        // zeros elsewhere. Then a = dot(w, cross(offset, v)) is w[k] times cross(offset, v)[k], which is
        // offset[k + 1] v[k + 2] - v[k + 1] offset[k + 2] with one product an exact zero: the other, or its
        // negation. The same for b = dot(w, cross(u, offset)), whose term is u[k + 1] offset[k + 2] -
        // offset[k + 1] u[k + 2].
        int k = p.normal.x != 0.0f ? 0 : p.normal.y != 0.0f ? 1 : 2;
        int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
        const float all = std::bit_cast<float>(~0u);
        auto select_mask = [&](float* on_x, float* on_y, int component) {
            on_x[lane] = component == 0 ? all : 0.0f;
            on_y[lane] = component == 1 ? all : 0.0f;
        };
        select_mask(axis.normal_x, axis.normal_y, k);
        axis.n[lane] = p.normal[k], axis.abs_n[lane] = std::fabs(p.normal[k]), axis.w[lane] = p.w[k], axis.q[lane] = p.q[k];
        bool v_on_k2 = p.v[k2] != 0.0f, u_on_k1 = p.u[k1] != 0.0f;
        select_mask(axis.a_x, axis.a_y, v_on_k2 ? k1 : k2);
        axis.a_coef[lane] = v_on_k2 ? p.v[k2] : -p.v[k1];
        select_mask(axis.b_x, axis.b_y, u_on_k1 ? k2 : k1);
        axis.b_coef[lane] = u_on_k1 ? p.u[k1] : -p.u[k2];
    }
    static QuadBlock make_empty() {
        QuadBlock b{};
        for (int i = 0; i < simd_width; ++i) {
            b.nx[i] = b.ny[i] = b.nz[i] = std::numeric_limits<float>::quiet_NaN(), b.prim[i] = ~0u;
            b.axis.n[i] = b.axis.abs_n[i] = std::numeric_limits<float>::quiet_NaN();  // fails the distance test
        }
        return b;
    }
};

/// The nearest lane among those whose plane distance `th` is `ok` and whose (a, b) lie on the quad (with the
/// edge margin), or -1; its distance in `t` and coordinates in `uv`.
template <class F>
GLINT_HOT_INLINE int nearest_quad_lane(typename F::Mask ok, F th, F a, F b, float* t, Vec2* uv) {
    F lo(-quad_edge_margin), hi(1.0f + quad_edge_margin);
    typename F::Mask outside = (a < lo) | (a > hi) | (b < lo) | (b > hi);
    typename F::Mask hit = ok & ~outside;
    if (!hit.any()) return -1;
    int best = nearest_lane(hit, th, t);
    *uv = Vec2(a[best], b[best]);
    return best;
}

/// intersect_quad_block() for a block of axis-aligned quads (QuadBlock::axis_aligned), from each lane's terms
/// on its normal's axis: the dot products of the general test add exact zeros to them, so the distance and
/// the answer are the same bit for bit for a ray without a NaN, and (a, b) the same up to the sign of a zero.
GLINT_HOT_INLINE int intersect_axis_quad_block(const QuadBlock& k, const Ray& ray, float t_min, float t_max, float* t, Vec2* uv) {
    using F = WideF;
    using V = V3<F>;
    using Mask = typename F::Mask;
    const QuadBlock::Axis& x = k.axis;
    auto mask = [](const float* m) { return as_mask(F::load(m)); };
    auto pick = [&](const float* on_x, const float* on_y, F a, F b, F c) { return select(mask(on_x), a, select(mask(on_y), b, c)); };
    V d = V::broadcast(ray.direction.x, ray.direction.y, ray.direction.z);
    V o = V::broadcast(ray.origin.x, ray.origin.y, ray.origin.z);
    F n = F::load(x.n);
    F denom = n * pick(x.normal_x, x.normal_y, d.x, d.y, d.z);
    Mask parallel = denom * denom < F(1e-24f * dot(ray.direction, ray.direction));
    F to_q = F::load(x.q) - pick(x.normal_x, x.normal_y, o.x, o.y, o.z);
    F num = n * to_q;
    Mask certain = abs(num) > F(gamma_bound(4)) * (F::load(x.abs_n) * abs(to_q));
    F th = num / denom;
    Mask ok = ~parallel & certain & (th > F(t_min)) & (th < F(t_max));
    if (!ok.any()) return -1;
    V offset = (o + th * d) - V::load(k.qx, k.qy, k.qz);
    F w = F::load(x.w);
    F a = w * (pick(x.a_x, x.a_y, offset.x, offset.y, offset.z) * F::load(x.a_coef));
    F b = w * (F::load(x.b_coef) * pick(x.b_x, x.b_y, offset.x, offset.y, offset.z));
    return nearest_quad_lane(ok, th, a, b, t, uv);
}

/// The lane of the nearest quad of the block that the ray meets in (t_min, t_max), or -1, with its
/// distance in `t` and (a, b) coordinates in `uv`. Computes exactly what intersect_quad() does for each quad;
/// a tie goes to the lower lane.
GLINT_HOT_INLINE int intersect_quad_block(const QuadBlock& k, const Ray& ray, float t_min, float t_max, float* t, Vec2* uv) {
    if (k.axis_aligned) return intersect_axis_quad_block(k, ray, t_min, t_max, t, uv);
    using F = WideF;
    using V = V3<F>;
    using Mask = typename F::Mask;
    V n = V::load(k.nx, k.ny, k.nz);
    V d = V::broadcast(ray.direction.x, ray.direction.y, ray.direction.z);
    V o = V::broadcast(ray.origin.x, ray.origin.y, ray.origin.z);
    V q = V::load(k.qx, k.qy, k.qz);
    F denom = dot(n, d);
    Mask parallel = denom * denom < F(1e-24f * dot(ray.direction, ray.direction));
    V to_q = q - o;
    F num = dot(n, to_q);
    Mask certain = abs(num) > F(gamma_bound(4)) * dot(abs(n), abs(to_q));
    F th = num / denom;
    Mask ok = ~parallel & certain & (th > F(t_min)) & (th < F(t_max));
    if (!ok.any()) return -1;
    V offset = (o + th * d) - q;
    F a = dot(V::load(k.wx, k.wy, k.wz), cross(offset, V::load(k.vx, k.vy, k.vz)));
    F b = dot(V::load(k.wx, k.wy, k.wz), cross(V::load(k.ux, k.uy, k.uz), offset));
    return nearest_quad_lane(ok, th, a, b, t, uv);
}

}  // namespace glint
