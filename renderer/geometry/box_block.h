#pragma once
// Boxes laid out for one SIMD test: a leaf of the wide BVH (simd_width of them).

#include "geometry/box.h"
#include "math/simd.h"

namespace glint {

/// Up to simd_width boxes, structure of arrays. An unused lane has NaN bounds, which fail every test.
struct alignas(32) BoxBlock {
    float lower[3][simd_width], upper[3][simd_width];
    uint32_t prim[simd_width];  ///< the owner's primitive index of each lane

    void set(int lane, const Aabb& b, uint32_t prim_index) {
        for (int a = 0; a < 3; ++a) lower[a][lane] = b.lower[a], upper[a][lane] = b.upper[a];
        prim[lane] = prim_index;
    }
    static BoxBlock make_empty() {
        BoxBlock b{};
        for (int i = 0; i < simd_width; ++i) {
            for (int a = 0; a < 3; ++a) b.lower[a][i] = b.upper[a][i] = std::numeric_limits<float>::quiet_NaN();
            b.prim[i] = ~0u;
        }
        return b;
    }
};

/// One axis of a slab test a register at a time: each lane's interval [enter, exit] narrowed by its near and
/// far plane distances t0, t1 (faces f0, f1); a NaN distance fails its comparison and leaves the lane as it is.
template <class F>
GLINT_HOT_INLINE void narrow_slabs(F t0, F t1, F f0, F f1, F& enter, F& exit, F& near_face, F& far_face) {
    typename F::Mask m0 = t0 > enter, m1 = t1 < exit;
    enter = select(m0, t0, enter);
    near_face = select(m0, f0, near_face);
    exit = select(m1, t1, exit);
    far_face = select(m1, f1, far_face);
}

/// The lane of the nearest box surface in (t_min, t_max) once every axis has narrowed [enter, exit], or -1:
/// its entry if that lies in the range, else its exit; distance in `t`, face in `face`, the lowest lane on a tie.
template <class F>
GLINT_HOT_INLINE int nearest_slab_hit(F enter, F exit, F near_face, F far_face, float t_min, float t_max, float* t, int* face) {
    using Mask = typename F::Mask;
    Mask real = enter <= exit;
    F tmin(t_min), tmax(t_max);
    Mask near_ok = (enter > tmin) & (enter < tmax), far_ok = (exit > tmin) & (exit < tmax);
    Mask hit = real & (near_ok | far_ok);
    if (!hit.any()) return -1;
    int best = nearest_lane(hit, select(near_ok, enter, exit), t);
    *face = static_cast<int>(select(near_ok, near_face, far_face)[best]);
    return best;
}

/// The lane of the nearest box of the block whose surface the ray meets in (t_min, t_max), or -1, with its
/// distance in `t` and face in `face`. Computes exactly what intersect_box() does for each box: the near and
/// far planes of an axis follow the sign bit of the reciprocal direction, the same for every lane, and a NaN
/// slab distance fails the comparisons that would take it.
GLINT_HOT_INLINE int intersect_box_block(const BoxBlock& k, const Ray& ray, float t_min, float t_max, float* t, int* face) {
    using F = WideF;
    F enter(-infinity), exit(infinity), near_face(0.0f), far_face(0.0f);
    for (int axis = 0; axis < 3; ++axis) {
        float inv = 1.0f / ray.direction[axis];
        bool negative = std::signbit(inv);
        F o(ray.origin[axis]), iv(inv);
        F t0 = (F::load(k.lower[axis]) - o) * iv, t1 = (F::load(k.upper[axis]) - o) * iv;
        F f0(static_cast<float>(2 * axis)), f1(static_cast<float>(2 * axis + 1));
        if (negative) {
            std::swap(t0, t1);
            std::swap(f0, f1);
        }
        narrow_slabs(t0, t1, f0, f1, enter, exit, near_face, far_face);
    }
    return nearest_slab_hit(enter, exit, near_face, far_face, t_min, t_max, t, face);
}

}  // namespace glint
