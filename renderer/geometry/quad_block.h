#pragma once
// Quads laid out for one SIMD test: a leaf of the wide BVH (simd_width of them).

#include "geometry/quad.h"
#include "geometry/sphere_block.h"

namespace glint {

/// Up to simd_width quads with their plane constants, structure of arrays. An unused lane has a NaN
/// normal, whose distance test fails.
struct alignas(32) QuadBlock {
    float qx[simd_width], qy[simd_width], qz[simd_width], ux[simd_width], uy[simd_width], uz[simd_width];
    float vx[simd_width], vy[simd_width], vz[simd_width], nx[simd_width], ny[simd_width], nz[simd_width];
    float wx[simd_width], wy[simd_width], wz[simd_width];
    uint32_t prim[simd_width];  ///< the owner's primitive index of each lane

    void set(int lane, const QuadPrim& p, uint32_t prim_index) {
        qx[lane] = p.q.x, qy[lane] = p.q.y, qz[lane] = p.q.z;
        ux[lane] = p.u.x, uy[lane] = p.u.y, uz[lane] = p.u.z;
        vx[lane] = p.v.x, vy[lane] = p.v.y, vz[lane] = p.v.z;
        nx[lane] = p.normal.x, ny[lane] = p.normal.y, nz[lane] = p.normal.z;
        wx[lane] = p.w.x, wy[lane] = p.w.y, wz[lane] = p.w.z;
        prim[lane] = prim_index;
    }
    static QuadBlock make_empty() {
        QuadBlock b{};
        for (int i = 0; i < simd_width; ++i)
            b.nx[i] = b.ny[i] = b.nz[i] = std::numeric_limits<float>::quiet_NaN(), b.prim[i] = ~0u;
        return b;
    }
};

/// The lane of the nearest quad of the block that the ray meets in (t_min, t_max), or -1, with its
/// distance in `t` and (a, b) coordinates in `uv`. Computes exactly what intersect_quad() does for each quad;
/// a tie goes to the lower lane.
GLINT_HOT_INLINE int intersect_quad_block(const QuadBlock& k, const Ray& ray, float t_min, float t_max, float* t, Vec2* uv) {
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
    F lo(-quad_edge_margin), hi(1.0f + quad_edge_margin);
    Mask outside = (a < lo) | (a > hi) | (b < lo) | (b > hi);
    int hits = (ok & ~outside).bits();
    if (!hits) return -1;
    int best = nearest_lane(hits, th, t_max, t);
    *uv = Vec2(a[best], b[best]);
    return best;
}

}  // namespace glint
