#pragma once
// lane_width rays side by side, one a lane, tested together against primitives one at a time: the other way
// round from the BVH's blocks, which test one ray against simd_width primitives. It pays where every ray
// meets the same few primitives (a room of quads and a few boxes), so that no traversal separates the rays.

#include "geometry/box_block.h"
#include "geometry/oriented_box_block.h"
#include "geometry/quad_block.h"
#include "geometry/ray.h"
#include "math/simd.h"

#include <bit>
#include <cstdint>

namespace glint {

/// The rays of a packet, structure of arrays.
struct alignas(lane_align) RayPacket {
    float ox[lane_width], oy[lane_width], oz[lane_width], dx[lane_width], dy[lane_width], dz[lane_width];
    void set(int lane, const Ray& r) {
        ox[lane] = r.origin.x, oy[lane] = r.origin.y, oz[lane] = r.origin.z;
        dx[lane] = r.direction.x, dy[lane] = r.direction.y, dz[lane] = r.direction.z;
    }
};

/// One lane of an axis-aligned QuadBlock (QuadBlock::Axis), with the axes its masks select as indices: the
/// terms intersect_axis_quad_block() reads for that lane.
struct PacketQuad {
    int axis = 2, a_axis = 0, b_axis = 1;  ///< the normal's axis; the components of the offset a and b read
    float n = 0, abs_n = 0, w = 0, q = 0, a_coef = 0, b_coef = 0;
    float corner[3] = {0, 0, 0};  ///< the quad's corner q
    uint32_t prim = 0;

    /// Lane `lane` of `block`, which is axis_aligned.
    static PacketQuad of(const QuadBlock& block, int lane) {
        const QuadBlock::Axis& x = block.axis;
        auto set = [](float m) { return std::bit_cast<uint32_t>(m) != 0; };
        auto axis_of = [&](const float* on_x, const float* on_y) { return set(on_x[lane]) ? 0 : set(on_y[lane]) ? 1 : 2; };
        PacketQuad p;
        p.axis = axis_of(x.normal_x, x.normal_y);
        p.a_axis = axis_of(x.a_x, x.a_y);
        p.b_axis = axis_of(x.b_x, x.b_y);
        p.n = x.n[lane], p.abs_n = x.abs_n[lane], p.w = x.w[lane], p.q = x.q[lane];
        p.a_coef = x.a_coef[lane], p.b_coef = x.b_coef[lane];
        p.corner[0] = block.qx[lane], p.corner[1] = block.qy[lane], p.corner[2] = block.qz[lane];
        p.prim = block.prim[lane];
        return p;
    }
};

/// The item a packet's hit names for box b of a room (quad i is item i, no hit -1): the quads and boxes each
/// fill at most a block, so items below this are quads, and an item's low bits index a table of lane_width
/// entries for either kind (RoomLanes).
inline constexpr int packet_first_box = lane_width;
static_assert(packet_first_box >= simd_width, "a block of quads fits below the first box's item");

/// The nearest hit so far of each ray of a packet: distance, what was hit (an owner's index, -1 for
/// nothing), quad coordinates and box face.
struct PacketHits {
    LaneF t, item, a, b, face;
};

/// PacketHits stored, a float per lane: what a caller reads lane by lane (CompiledScene::packet_hit) or
/// loads back into registers.
struct alignas(lane_align) PacketHitLanes {
    float t[lane_width], item[lane_width], a[lane_width], b[lane_width], face[lane_width];
};

/// Narrows each lane's nearest hit by quad `q` in (0, hits.t), computing for every lane exactly what
/// intersect_axis_quad_block() computes for the ray and the quad's lane (-ffp-contract=off: the same
/// operations in the same order give the same bits); `item` names the quad in hits.item. A tie keeps the
/// earlier hit, as a block's lowest lane wins one. The quad's axes (q.axis, q.a_axis, q.b_axis) are the
/// template's: each component read is a register, not an index into them.
template <int axis, int a_axis, int b_axis>
GLINT_HOT_INLINE void intersect_packet_quad(const PacketQuad& q, const V3<LaneF>& o, const V3<LaneF>& d,
                                            LaneF parallel_bound, float item, PacketHits& hits) {
    using F = LaneF;
    using Mask = typename F::Mask;
    auto pick = [](const V3<F>& v, int c) { return c == 0 ? v.x : c == 1 ? v.y : v.z; };
    F n(q.n);
    F denom = n * pick(d, axis);
    Mask parallel = denom * denom < parallel_bound;
    F to_q = F(q.q) - pick(o, axis);
    F num = n * to_q;
    Mask certain = abs(num) > F(gamma_bound(4)) * (F(q.abs_n) * abs(to_q));
    F th = num / denom;
    // th < hits.t stands for the block's th < t_max and its nearest-lane choice together.
    Mask ok = ~parallel & certain & (th > F(0.0f)) & (th < hits.t);
    F w(q.w);
    F a = w * (((pick(o, a_axis) + th * pick(d, a_axis)) - F(q.corner[a_axis])) * F(q.a_coef));
    F b = w * (F(q.b_coef) * ((pick(o, b_axis) + th * pick(d, b_axis)) - F(q.corner[b_axis])));
    F lo(-quad_edge_margin), hi(1.0f + quad_edge_margin);
    Mask take = ok & ~((a < lo) | (a > hi) | (b < lo) | (b > hi));
    hits.t = select(take, th, hits.t);
    hits.a = select(take, a, hits.a);
    hits.b = select(take, b, hits.b);
    hits.item = select(take, F(item), hits.item);
}

/// intersect_packet_quad for any quad: one of the six orders of axes, chosen by a jump that repeats from
/// packet to packet (a room's quads come in the same order each time).
GLINT_HOT_INLINE void intersect_packet_quad(const PacketQuad& q, const V3<LaneF>& o, const V3<LaneF>& d,
                                            LaneF parallel_bound, float item, PacketHits& hits) {
    switch (q.axis * 3 + q.a_axis) {
        case 0 * 3 + 1: return intersect_packet_quad<0, 1, 2>(q, o, d, parallel_bound, item, hits);
        case 0 * 3 + 2: return intersect_packet_quad<0, 2, 1>(q, o, d, parallel_bound, item, hits);
        case 1 * 3 + 0: return intersect_packet_quad<1, 0, 2>(q, o, d, parallel_bound, item, hits);
        case 1 * 3 + 2: return intersect_packet_quad<1, 2, 0>(q, o, d, parallel_bound, item, hits);
        case 2 * 3 + 0: return intersect_packet_quad<2, 0, 1>(q, o, d, parallel_bound, item, hits);
        default: return intersect_packet_quad<2, 1, 0>(q, o, d, parallel_bound, item, hits);
    }
}

/// Narrows each lane's nearest hit by lane `box` of `k`, tested against `t_max` (the distances the room's
/// quads left): for every lane exactly what intersect_oriented_box_block() computes for the ray and that box.
GLINT_HOT_INLINE void intersect_packet_oriented_box(const OrientedBoxBlock& k, int box, const V3<LaneF>& o,
                                                    const V3<LaneF>& d, LaneF t_max, float item, PacketHits& hits) {
    using F = LaneF;
    using Mask = typename F::Mask;
    F origin[3], direction[3];
    for (int r = 0; r < 3; ++r) {
        F m0(k.linear[r][box]), m1(k.linear[3 + r][box]), m2(k.linear[6 + r][box]);
        origin[r] = ((m0 * o.x + m1 * o.y) + m2 * o.z) + F(k.translation[r][box]);
        direction[r] = (m0 * d.x + m1 * d.y) + m2 * d.z;
    }
    F enter(-infinity), exit(infinity), near_face(0.0f), far_face(0.0f);
    for (int axis = 0; axis < 3; ++axis) {
        F inv = F(1.0f) / direction[axis];
        Mask negative = sign_mask(inv);
        F t0 = (F(k.lower[axis][box]) - origin[axis]) * inv, t1 = (F(k.upper[axis][box]) - origin[axis]) * inv;
        F f0(static_cast<float>(2 * axis)), f1(static_cast<float>(2 * axis + 1));
        narrow_slabs(select(negative, t1, t0), select(negative, t0, t1), select(negative, f1, f0), select(negative, f0, f1),
                     enter, exit, near_face, far_face);
    }
    F zero(0.0f);
    Mask near_ok = (enter > zero) & (enter < t_max), far_ok = (exit > zero) & (exit < t_max);
    F t = select(near_ok, enter, exit);
    Mask take = (enter <= exit) & (near_ok | far_ok) & (t < hits.t);
    hits.t = select(take, t, hits.t);
    hits.face = select(take, select(near_ok, near_face, far_face), hits.face);
    hits.item = select(take, F(item), hits.item);
}

}  // namespace glint
