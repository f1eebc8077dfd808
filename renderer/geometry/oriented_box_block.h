#pragma once
// Boxes placed each by its own transform (rotated and moved, as the Cornell box's two), tested a register
// at a time without a TLAS: each lane carries the ray into its box's object space and runs the slab test
// of intersect_box() there. The lane's products are those of Transform::point and Transform::vector in the
// same order, and its slab test that of intersect_box_block(), so a hit has the same distance and face bit
// for bit as the instance holding the box would give.

#include "geometry/box_block.h"
#include "math/simd.h"
#include "math/transform.h"

#include <limits>

namespace glint {

/// Up to simd_width boxes with the transforms into their object spaces, structure of arrays. An unused lane
/// has NaN bounds, which fail every test.
struct alignas(32) OrientedBoxBlock {
    float linear[9][simd_width];  ///< object_from_world's linear part, [column * 3 + row]
    float translation[3][simd_width];
    float lower[3][simd_width], upper[3][simd_width];  ///< the box in its object space
    uint32_t instance[simd_width];  ///< the instance each lane stands for
    uint32_t prim[simd_width];  ///< the box's primitive index in that instance's BLAS
    int count = 0;

    static OrientedBoxBlock make_empty() {
        OrientedBoxBlock b{};
        for (int i = 0; i < simd_width; ++i) {
            for (int a = 0; a < 3; ++a) b.lower[a][i] = b.upper[a][i] = std::numeric_limits<float>::quiet_NaN();
            b.instance[i] = b.prim[i] = ~0u;
        }
        return b;
    }
    void set(int lane, const Transform& object_from_world, const Aabb& box, uint32_t instance_index, uint32_t prim_index) {
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) linear[c * 3 + r][lane] = object_from_world.linear[c][r];
        for (int a = 0; a < 3; ++a) {
            translation[a][lane] = object_from_world.translation[a];
            lower[a][lane] = box.lower[a];
            upper[a][lane] = box.upper[a];
        }
        instance[lane] = instance_index;
        prim[lane] = prim_index;
    }
};

/// The lane of the nearest box whose surface the ray meets in (t_min, t_max), or -1, with its distance in
/// `t` and face in `face` (as intersect_box_block: the lowest lane on a tie).
GLINT_HOT_INLINE int intersect_oriented_box_block(const OrientedBoxBlock& k, const Ray& ray, float t_min, float t_max,
                                                  float* t, int* face) {
    using F = WideF;
    using Mask = typename F::Mask;
    F ox(ray.origin.x), oy(ray.origin.y), oz(ray.origin.z);
    F dx(ray.direction.x), dy(ray.direction.y), dz(ray.direction.z);
    F origin[3], direction[3];
    for (int r = 0; r < 3; ++r) {
        F m0 = F::load(k.linear[r]), m1 = F::load(k.linear[3 + r]), m2 = F::load(k.linear[6 + r]);
        // linear * p + translation, summed left to right as glm's matrix product does.
        origin[r] = ((m0 * ox + m1 * oy) + m2 * oz) + F::load(k.translation[r]);
        direction[r] = (m0 * dx + m1 * dy) + m2 * dz;
    }
    F enter(-infinity), exit(infinity), near_face(0.0f), far_face(0.0f);
    for (int axis = 0; axis < 3; ++axis) {
        F inv = F(1.0f) / direction[axis];
        Mask negative = sign_mask(inv);
        F t0 = (F::load(k.lower[axis]) - origin[axis]) * inv, t1 = (F::load(k.upper[axis]) - origin[axis]) * inv;
        F f0(static_cast<float>(2 * axis)), f1(static_cast<float>(2 * axis + 1));
        F n0 = select(negative, t1, t0), n1 = select(negative, t0, t1);
        F g0 = select(negative, f1, f0), g1 = select(negative, f0, f1);
        narrow_slabs(n0, n1, g0, g1, enter, exit, near_face, far_face);
    }
    return nearest_slab_hit(enter, exit, near_face, far_face, t_min, t_max, t, face);
}

}  // namespace glint
