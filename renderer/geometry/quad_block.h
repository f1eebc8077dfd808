#pragma once
// Four quads laid out for one 4-wide test: a leaf of the wide BVH.

#include "geometry/quad.h"
#include "math/simd.h"

namespace glint {

/// Up to four quads with their plane constants, structure of arrays. An unused lane has a NaN normal,
/// whose distance test fails.
struct alignas(16) QuadBlock {
    float qx[4], qy[4], qz[4], ux[4], uy[4], uz[4], vx[4], vy[4], vz[4];
    float nx[4], ny[4], nz[4], wx[4], wy[4], wz[4];
    uint32_t prim[4];  ///< the owner's primitive index of each lane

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
        for (int i = 0; i < 4; ++i) b.nx[i] = b.ny[i] = b.nz[i] = std::numeric_limits<float>::quiet_NaN(), b.prim[i] = ~0u;
        return b;
    }
};

/// The lane of the nearest quad of the block that the ray meets in (t_min, t_max), or -1, with its
/// distance in `t` and (a, b) coordinates in `uv`. Computes exactly what intersect_quad() does for each quad;
/// a tie goes to the lower lane.
GLINT_HOT_INLINE int intersect_quad_block(const QuadBlock& k, const Ray& ray, float t_min, float t_max, float* t, Vec2* uv) {
    V4 n{F4::load(k.nx), F4::load(k.ny), F4::load(k.nz)};
    V4 d{F4(ray.direction.x), F4(ray.direction.y), F4(ray.direction.z)};
    V4 o{F4(ray.origin.x), F4(ray.origin.y), F4(ray.origin.z)};
    V4 q{F4::load(k.qx), F4::load(k.qy), F4::load(k.qz)};
    F4 denom = dot(n, d);
    Mask4 parallel = denom * denom < F4(1e-24f * dot(ray.direction, ray.direction));
    V4 to_q = q - o;
    F4 num = dot(n, to_q);
    Mask4 certain = abs(num) > F4(gamma_bound(4)) * dot(V4{abs(n.x), abs(n.y), abs(n.z)},
                                                         V4{abs(to_q.x), abs(to_q.y), abs(to_q.z)});
    F4 th = num / denom;
    Mask4 ok = ~parallel & certain & (th > F4(t_min)) & (th < F4(t_max));
    if (!ok.any()) return -1;
    V4 offset = (o + th * d) - q;
    V4 u{F4::load(k.ux), F4::load(k.uy), F4::load(k.uz)};
    V4 v{F4::load(k.vx), F4::load(k.vy), F4::load(k.vz)};
    V4 w{F4::load(k.wx), F4::load(k.wy), F4::load(k.wz)};
    F4 a = dot(w, cross(offset, v));
    F4 b = dot(w, cross(u, offset));
    F4 lo(-quad_edge_margin), hi(1.0f + quad_edge_margin);
    Mask4 outside = (a < lo) | (a > hi) | (b < lo) | (b > hi);
    int hits = (ok & ~outside).bits();
    if (!hits) return -1;
    int best = nearest_lane(hits, th, t_max, t);
    *uv = Vec2(a[best], b[best]);
    return best;
}

}  // namespace glint
