#pragma once
// The commonest step of a path in a room (a packet_ready() scene, the Cornell box), a register of paths at
// a time: a ray that meets one of the room's quads, Lambertian in a solid colour, is shaded there, scattered,
// spawned and weighted in SIMD lanes (trace_stream_room), each lane computing the same operations in the
// same order as shading_point_room() and the books' Lambertian scatter do for one path (-ffp-contract=off),
// so the same bits.

#include "math/wide_sampling.h"
#include "scene/compiled_scene.h"

namespace glint {

/// The room's quads (CompiledScene::packet_quads) as tables of one register each, indexed by the item of a
/// hit (PacketHitLanes::item, 0..simd_width - 1 for a quad): the corner, edges, unit normal and spanned axes
/// that quad_surface_point() and the normal read, the colour a Lambertian scatter multiplies by, and
/// whether the quad is shaded in lanes at all (`lanes_shaded`: a Lambertian material with a solid texture, on an
/// identity instance's axis-aligned quad, as shading_point_room() requires).
struct alignas(32) RoomQuads {
    float qx[simd_width], qy[simd_width], qz[simd_width];
    float ux[simd_width], uy[simd_width], uz[simd_width];
    float vx[simd_width], vy[simd_width], vz[simd_width];
    float nx[simd_width], ny[simd_width], nz[simd_width];
    float sx[simd_width], sy[simd_width], sz[simd_width];
    float albedo_r[simd_width], albedo_g[simd_width], albedo_b[simd_width];
    float lanes_shaded[simd_width];  ///< all bits set where the quad is shaded in lanes, else 0
    uint32_t prim[simd_width];  ///< the quad's primitive in the room's BLAS, as its hits name it

    /// The tables of a packet_ready() scene.
    static RoomQuads of(const CompiledScene& scene) {
        RoomQuads r{};
        const InstancePrim& inst = scene.instances[scene.box_scene_root];
        const Blas& blas = scene.blases[inst.blas];
        for (int i = 0; i < scene.packet_quad_count; ++i) {
            const uint32_t prim_index = scene.packet_quads[i].prim;
            const Primitive& prim = blas.prims[prim_index];
            r.prim[i] = prim_index;
            if (prim.type != PrimType::quad) continue;
            const QuadPrim& q = blas.quads[prim.index];
            const Material& m = scene.materials[prim.material];
            if (!inst.identity || !q.axis_aligned || m.type != MaterialType::lambertian || !material_uses_texture(m)) continue;
            const Texture& texture = scene.textures[m.texture];
            if (texture.type != TextureType::solid) continue;
            r.qx[i] = q.q.x, r.qy[i] = q.q.y, r.qz[i] = q.q.z;
            r.ux[i] = q.u.x, r.uy[i] = q.u.y, r.uz[i] = q.u.z;
            r.vx[i] = q.v.x, r.vy[i] = q.v.y, r.vz[i] = q.v.z;
            r.nx[i] = q.normal.x, r.ny[i] = q.normal.y, r.nz[i] = q.normal.z;
            r.sx[i] = q.spanned.x, r.sy[i] = q.spanned.y, r.sz[i] = q.spanned.z;
            r.albedo_r[i] = texture.color.r, r.albedo_g[i] = texture.color.g, r.albedo_b[i] = texture.color.b;
            r.lanes_shaded[i] = std::bit_cast<float>(~0u);
        }
        return r;
    }

    /// The lanes whose hit (`found` by nearest_packet_hits) is on a quad shaded in lanes, and every lane's
    /// item as an int32 index into the tables.
    GLINT_HOT_INLINE WideF::Mask fast_lanes(const PacketHitLanes& hits, WideF* index) const {
        using F = WideF;
        F item = F::load(hits.item);
        *index = truncate_to_int(item);
        return (item >= F(0.0f)) & (item < F(static_cast<float>(simd_width))) & typename F::Mask(lookup(F::load(lanes_shaded), *index).v);
    }

    /// For the lanes `fast`: the shading point that shading_point_room() gives for the hit (the point
    /// quad_surface_point() re-projects, its error bound, the normal turned to face the ray), into those
    /// lanes' rows of `lanes` (the others keep theirs).
    GLINT_HOT_INLINE void shade(const RayPacket& rays, const PacketHitLanes& hits, WideF::Mask fast, WideF index,
                                LambertianLanes& lanes) const {
        using F = WideF;
        using V = V3<F>;
        auto at = [index](const float* table) { return lookup(F::load(table), index); };
        // std::min(std::max(x, 0), 1), as minss / maxss order their operands.
        F a = min_or_second(F(1.0f), max_or_second(F(0.0f), F::load(hits.a)));
        F b = min_or_second(F(1.0f), max_or_second(F(0.0f), F::load(hits.b)));
        V q{at(qx), at(qy), at(qz)}, u{at(ux), at(uy), at(uz)}, v{at(vx), at(vy), at(vz)};
        V au = a * u, bv = b * v;
        V p = (q + au) + bv;
        F g(gamma_bound(7));
        V e{(g * ((abs(q.x) + abs(au.x)) + abs(bv.x))) * at(sx), (g * ((abs(q.y) + abs(au.y)) + abs(bv.y))) * at(sy),
            (g * ((abs(q.z) + abs(au.z)) + abs(bv.z))) * at(sz)};
        V n{at(nx), at(ny), at(nz)};
        typename F::Mask front = dot(V::load(rays.dx, rays.dy, rays.dz), n) < F(0.0f);
        F flip = select(front, F(0.0f), F(-0.0f));  // negate_unless(front, n): the sign bits flipped
        auto put = [fast](float* row, F value) { select(fast, value, F::load(row)).store(row); };
        put(lanes.nx, bits_xor(n.x, flip)), put(lanes.ny, bits_xor(n.y, flip)), put(lanes.nz, bits_xor(n.z, flip));
        put(lanes.px, p.x), put(lanes.py, p.y), put(lanes.pz, p.z);
        put(lanes.ex, e.x), put(lanes.ey, e.y), put(lanes.ez, e.z);
    }

    /// For the lanes `fast`, once `lanes` has scattered and spawned them: the throughput times the quad's
    /// colour, and the packet's rays turned into the new ones. Returns the lanes whose throughput is now
    /// zero in every channel (their paths end).
    GLINT_HOT_INLINE int weigh_and_turn(const LambertianLanes& lanes, WideF::Mask fast, WideF index, float (*throughput)[simd_width],
                                        RayPacket& rays) const {
        using F = WideF;
        auto at = [index](const float* table) { return lookup(F::load(table), index); };
        auto put = [fast](float* row, F value) { select(fast, value, F::load(row)).store(row); };
        F r = F::load(throughput[0]) * at(albedo_r), g = F::load(throughput[1]) * at(albedo_g), b = F::load(throughput[2]) * at(albedo_b);
        put(throughput[0], r), put(throughput[1], g), put(throughput[2], b);
        put(rays.ox, F::load(lanes.ox)), put(rays.oy, F::load(lanes.oy)), put(rays.oz, F::load(lanes.oz));
        put(rays.dx, F::load(lanes.dx)), put(rays.dy, F::load(lanes.dy)), put(rays.dz, F::load(lanes.dz));
        F zero(0.0f);
        return ((r == zero) & (g == zero) & (b == zero) & fast).bits();
    }
};

}  // namespace glint
