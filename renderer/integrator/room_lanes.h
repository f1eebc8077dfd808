#pragma once
// The commonest steps of a path in a room (a packet_ready() scene, the Cornell box), a register of paths at
// a time: a ray that meets one of the room's quads or boxes, Lambertian in a solid colour, is shaded there,
// scattered, spawned and weighted in SIMD lanes (trace_stream_room), each lane computing the same
// operations in the same order as shading_point_room() / shading_point_kernel() and the books' Lambertian
// scatter do for one path (-ffp-contract=off), so the same bits.

#include "math/wide_sampling.h"
#include "scene/compiled_scene.h"

namespace glint {

/// The room's quads (CompiledScene::packet_quads) and boxes (CompiledScene::oriented_boxes) as tables of
/// one register each, read per lane by the hit's item (PacketHitLanes::item: quad i is item i, box b item
/// packet_first_box + b, so that the item's low bits index either table): what shading a hit there reads, the
/// colour a Lambertian scatter multiplies by, and whether the lane is shaded here at all (a Lambertian
/// material with a solid texture, on an axis-aligned quad of the identity instance or a box of a
/// transformed one: the cases of shading_point_room() and shading_point_kernel() computed below).
struct alignas(lane_align) RoomLanes {
    static constexpr int W = lane_width;
    // Quads: corner, edges, unit normal, the axes quad_surface_point()'s bound spans.
    float qx[W], qy[W], qz[W], ux[W], uy[W], uz[W], vx[W], vy[W], vz[W];
    float nx[W], ny[W], nz[W], sx[W], sy[W], sz[W];
    float quad_albedo[3][W];
    float quad_shaded[W];  ///< all bits set where the quad is shaded in lanes, else 0
    // Boxes: their instances' transforms ([column * 3 + row] for the linear parts, as OrientedBoxBlock),
    // the box in object space, and each face's unit world normal at [axis][box * 6 + face].
    float to_object[9][W], to_object_t[3][W], to_object_abs[9][W];
    float to_world[9][W], to_world_t[3][W], to_world_abs[9][W];
    float lower[3][W], upper[3][W];
    float box_albedo[3][W];
    float box_shaded[W];
    float box_normal[3][6 * W];
    /// The instance and primitive a hit on each item names (CompiledScene::packet_hit), and its material.
    uint32_t item_instance[2 * W], item_prim[2 * W], item_material[2 * W];

    /// The tables of a packet_ready() scene.
    static RoomLanes of(const CompiledScene& scene) {
        RoomLanes r{};
        auto solid_lambertian = [&](uint32_t material, Color* albedo) {
            const Material& m = scene.materials[material];
            if (m.type != MaterialType::lambertian || !material_uses_texture(m)) return false;
            const Texture& texture = scene.textures[m.texture];
            *albedo = texture.color;
            return texture.type == TextureType::solid;
        };
        const InstancePrim& room = scene.instances[scene.box_scene_root];
        const Blas& room_blas = scene.blases[room.blas];
        for (int i = 0; i < scene.packet_quad_count; ++i) {
            const uint32_t prim_index = scene.packet_quads[i].prim;
            const Primitive& prim = room_blas.prims[prim_index];
            r.item_instance[i] = scene.box_scene_root, r.item_prim[i] = prim_index, r.item_material[i] = prim.material;
            Color albedo;
            if (prim.type != PrimType::quad || !solid_lambertian(prim.material, &albedo)) continue;
            const QuadPrim& q = room_blas.quads[prim.index];
            if (!room.identity || !q.axis_aligned) continue;
            r.qx[i] = q.q.x, r.qy[i] = q.q.y, r.qz[i] = q.q.z;
            r.ux[i] = q.u.x, r.uy[i] = q.u.y, r.uz[i] = q.u.z;
            r.vx[i] = q.v.x, r.vy[i] = q.v.y, r.vz[i] = q.v.z;
            r.nx[i] = q.normal.x, r.ny[i] = q.normal.y, r.nz[i] = q.normal.z;
            r.sx[i] = q.spanned.x, r.sy[i] = q.spanned.y, r.sz[i] = q.spanned.z;
            for (int c = 0; c < 3; ++c) r.quad_albedo[c][i] = albedo[c];
            r.quad_shaded[i] = std::bit_cast<float>(~0u);
        }
        for (int b = 0; b < scene.oriented_boxes.count; ++b) {
            const InstancePrim& inst = scene.instances[scene.oriented_boxes.instance[b]];
            const Blas& blas = scene.blases[inst.blas];
            const Primitive& prim = blas.prims[scene.oriented_boxes.prim[b]];
            r.item_instance[packet_first_box + b] = scene.oriented_boxes.instance[b];
            r.item_prim[packet_first_box + b] = scene.oriented_boxes.prim[b];
            r.item_material[packet_first_box + b] = prim.material;
            Color albedo;
            if (prim.type != PrimType::box || inst.identity || !solid_lambertian(prim.material, &albedo)) continue;
            const Aabb& box = blas.boxes[prim.index];
            for (int c = 0; c < 3; ++c)
                for (int row = 0; row < 3; ++row) {
                    r.to_object[c * 3 + row][b] = inst.object_from_world.linear[c][row];
                    r.to_object_abs[c * 3 + row][b] = inst.object_from_world.abs_linear[c][row];
                    r.to_world[c * 3 + row][b] = inst.world_from_object.linear[c][row];
                    r.to_world_abs[c * 3 + row][b] = inst.world_from_object.abs_linear[c][row];
                }
            for (int a = 0; a < 3; ++a) {
                r.to_object_t[a][b] = inst.object_from_world.translation[a];
                r.to_world_t[a][b] = inst.world_from_object.translation[a];
                r.lower[a][b] = box.lower[a], r.upper[a][b] = box.upper[a];
                r.box_albedo[a][b] = albedo[a];
            }
            for (int face = 0; face < 6; ++face) {
                Vec3 n = safe_normalize(inst.world_from_object.normal(box_face_normal(face)));  // as shading_point_kernel
                for (int a = 0; a < 3; ++a) r.box_normal[a][b * 6 + face] = n[a];
            }
            r.box_shaded[b] = std::bit_cast<float>(~0u);
        }
        return r;
    }

    /// Which lanes' hits (found by nearest_packet_hits) are shaded here, on a quad and on a box, with every
    /// lane's item as an int32 index into the tables.
    GLINT_HOT_INLINE void classify(const PacketHitLanes& hits, LaneF* index, LaneF::Mask* quad, LaneF::Mask* box) const {
        using F = LaneF;
        using M = typename F::Mask;
        F item = F::load(hits.item);
        *index = truncate_to_int(item);
        const F first_box(static_cast<float>(packet_first_box));
        M on_quad = (item >= F(0.0f)) & (item < first_box), on_box = item >= first_box;
        *quad = on_quad & as_mask(lookup(F::load(quad_shaded), *index));
        *box = on_box & as_mask(lookup(F::load(box_shaded), *index));
    }

    /// For the lanes `quad` and `box`: the shading point of the hit (the point re-projected onto the surface,
    /// its error bound, the normal turned to face the ray) into those lanes' rows of `lanes`, the others
    /// keeping theirs. Returns the lanes whose ray arrived on the front side (ShadingPoint::front_face).
    GLINT_HOT_INLINE LaneF::Mask shade(const RayPacket& rays, const PacketHitLanes& hits, LaneF index, LaneF::Mask quad,
                                       LaneF::Mask box, bool any_box, LambertianLanes& lanes) const {
        using F = LaneF;
        using V = V3<F>;
        auto at = [index](const float* table) { return lookup(F::load(table), index); };
        const V d = V::load(rays.dx, rays.dy, rays.dz);
        // A quad: quad_surface_point() and the quad's normal (std::min(std::max(x, 0), 1) is minps(1, maxps(0, x))).
        F a = min_or_second(F(1.0f), max_or_second(F(0.0f), F::load(hits.a)));
        F b = min_or_second(F(1.0f), max_or_second(F(0.0f), F::load(hits.b)));
        V q{at(qx), at(qy), at(qz)}, u{at(ux), at(uy), at(uz)}, v{at(vx), at(vy), at(vz)};
        V au = a * u, bv = b * v;
        V p = (q + au) + bv;
        F g7(gamma_bound(7));
        V e{(g7 * ((abs(q.x) + abs(au.x)) + abs(bv.x))) * at(sx), (g7 * ((abs(q.y) + abs(au.y)) + abs(bv.y))) * at(sy),
            (g7 * ((abs(q.z) + abs(au.z)) + abs(bv.z))) * at(sz)};
        V n{at(nx), at(ny), at(nz)};
        if (any_box) {
            V bp, be, bn;
            shade_box(rays, hits, index, box, bp, be, bn);
            p = {select(box, bp.x, p.x), select(box, bp.y, p.y), select(box, bp.z, p.z)};
            e = {select(box, be.x, e.x), select(box, be.y, e.y), select(box, be.z, e.z)};
            n = {select(box, bn.x, n.x), select(box, bn.y, n.y), select(box, bn.z, n.z)};
        }
        typename F::Mask front = dot(d, n) < F(0.0f);
        F flip = select(front, F(0.0f), F(-0.0f));  // n or -n: the sign bits flipped
        typename F::Mask shaded = quad | box;
        auto put = [shaded](float* row, F value) { select(shaded, value, F::load(row)).store(row); };
        put(lanes.nx, bits_xor(n.x, flip)), put(lanes.ny, bits_xor(n.y, flip)), put(lanes.nz, bits_xor(n.z, flip));
        put(lanes.px, p.x), put(lanes.py, p.y), put(lanes.pz, p.z);
        put(lanes.ex, e.x), put(lanes.ey, e.y), put(lanes.ez, e.z);
        return front;
    }

    /// shading_point_kernel() at a box of a transformed instance, for the lanes `box`: the point on the face
    /// in object space (box_surface_point), taken to world space with its error bound (Transform::point,
    /// rounding_error_seen_from), kept inside its face by that error and taken to world space again; the
    /// face's world normal from the table.
    GLINT_HOT_INLINE void shade_box(const RayPacket& rays, const PacketHitLanes& hits, LaneF index, LaneF::Mask box, V3<LaneF>& p_world,
                                    V3<LaneF>& error, V3<LaneF>& normal) const {
        using F = LaneF;
        using M = typename F::Mask;
        auto at = [index](const float* table) { return lookup(F::load(table), index); };
        // Matrix [column * 3 + row] times vector, summed as glm does: (m0 x + m1 y) + m2 z per row.
        auto times = [&](const float (*m)[W], const F* x, F* out) {
            for (int row = 0; row < 3; ++row) out[row] = (at(m[row]) * x[0] + at(m[3 + row]) * x[1]) + at(m[6 + row]) * x[2];
        };
        const F o[3] = {F::load(rays.ox), F::load(rays.oy), F::load(rays.oz)};
        const F d[3] = {F::load(rays.dx), F::load(rays.dy), F::load(rays.dz)};
        const F t = F::load(hits.t), face = F::load(hits.face);
        F ro[3], rd[3], p[3];
        times(to_object, o, ro);
        times(to_object, d, rd);
        M on_axis[3], upper_face = (face == F(1.0f)) | (face == F(3.0f)) | (face == F(5.0f));
        for (int c = 0; c < 3; ++c) {
            ro[c] = ro[c] + at(to_object_t[c]);
            F lo = at(lower[c]), hi = at(upper[c]);
            // glm::clamp(o + t d, lower, upper): min(max(x, lo), hi) with glm's (x < lo ? lo : x), (hi < m ? hi : m).
            F clamped = min_or_second(hi, max_or_second(lo, ro[c] + t * rd[c]));
            on_axis[c] = (face == F(static_cast<float>(2 * c))) | (face == F(static_cast<float>(2 * c + 1)));
            p[c] = select(on_axis[c], select(upper_face, hi, lo), clamped);
        }
        const F g3(gamma_bound(3)), g4(gamma_bound(4));
        F ap[3] = {abs(p[0]), abs(p[1]), abs(p[2])}, pw[3], err[3], apw[3], s[3], extra[3], margin[3];
        times(to_world, p, pw);
        times(to_world_abs, ap, err);
        for (int c = 0; c < 3; ++c) {
            pw[c] = pw[c] + at(to_world_t[c]);
            // Transform::point with a zero error in: (1 + g3) * 0 + g3 * (|L| |p| + |t|), the zero adding nothing.
            err[c] = g3 * (err[c] + abs(at(to_world_t[c])));
            apw[c] = abs(pw[c]);
        }
        // + object_from_world.rounding_error_seen_from(p, world_from_object)
        times(to_object_abs, apw, s);
        for (int c = 0; c < 3; ++c) s[c] = g4 * (s[c] + abs(at(to_object_t[c])));
        times(to_world_abs, s, extra);
        for (int c = 0; c < 3; ++c) err[c] = err[c] + extra[c];
        // Inside the face by the error's size in object space (std::clamp on the other two axes).
        times(to_object_abs, err, margin);
        for (int c = 0; c < 3; ++c) {
            F lo = at(lower[c]) + margin[c], hi = at(upper[c]) - margin[c];
            p[c] = select(~on_axis[c] & (lo < hi), min_or_second(hi, max_or_second(lo, p[c])), p[c]);
        }
        times(to_world, p, pw);
        for (int c = 0; c < 3; ++c) pw[c] = pw[c] + at(to_world_t[c]);
        p_world = {pw[0], pw[1], pw[2]};
        error = {err[0], err[1], err[2]};
        F normal_index = truncate_to_int(select(box, (F::load(hits.item) - F(static_cast<float>(packet_first_box))) * F(6.0f) + face, F(0.0f)));
        normal = {gather(box_normal[0], normal_index), gather(box_normal[1], normal_index), gather(box_normal[2], normal_index)};
    }

    /// For the lanes `quad` and `box`, once `lanes` has scattered and spawned them: the throughput times the
    /// surface's colour, and the packet's rays turned into the new ones. Returns in bits the lanes whose
    /// throughput is now zero in every channel (their paths end), and in `outward` those whose new ray
    /// leaves through the outer side ((dot(direction, n) > 0) == front_face, as SelfHitTracker::on_leave).
    GLINT_HOT_INLINE int weigh_and_turn(const LambertianLanes& lanes, LaneF index, LaneF::Mask quad, LaneF::Mask box, LaneF::Mask front,
                                        float (*throughput)[W], RayPacket& rays, int* outward) const {
        using F = LaneF;
        typename F::Mask shaded = quad | box;
        auto put = [shaded](float* row, F value) { select(shaded, value, F::load(row)).store(row); };
        F channel[3];
        for (int c = 0; c < 3; ++c) {
            F albedo = select(box, lookup(F::load(box_albedo[c]), index), lookup(F::load(quad_albedo[c]), index));
            channel[c] = F::load(throughput[c]) * albedo;
            put(throughput[c], channel[c]);
        }
        V3<F> dir = V3<F>::load(lanes.dx, lanes.dy, lanes.dz);
        put(rays.ox, F::load(lanes.ox)), put(rays.oy, F::load(lanes.oy)), put(rays.oz, F::load(lanes.oz));
        put(rays.dx, dir.x), put(rays.dy, dir.y), put(rays.dz, dir.z);
        typename F::Mask out = dot(dir, V3<F>::load(lanes.nx, lanes.ny, lanes.nz)) > F(0.0f);
        *outward = ((out & front) | (~out & ~front)).bits();
        F zero(0.0f);
        return ((channel[0] == zero) & (channel[1] == zero) & (channel[2] == zero) & shaded).bits();
    }
};

}  // namespace glint
