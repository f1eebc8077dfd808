#include "scene/compiled_scene.h"

#include "math/rng.h"

#include <cstdio>
#include <functional>
#include <map>
#include <new>
#include <type_traits>

namespace glint {
namespace {

/// 33554432 as "33,554,432".
std::string with_thousands(uint64_t n) {
    std::string digits = std::to_string(n), out;
    for (size_t i = 0; i < digits.size(); ++i) {
        if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
        out += digits[i];
    }
    return out;
}

/// The books' constant medium: a free-flight distance -ln(1 - U) / density from where the ray enters the
/// boundary (or from t_min when it starts inside), a hit when that falls before the exit. U is hashed from
/// the ray's key and the primitive's identity, so the test is a pure function of its inputs and two media
/// along one ray draw independent flights.
/// -ln(1 - u) >= u, so a free flight cannot end within `length` (world units) when u is at least
/// length * density: that answer needs no logarithm. The margin of 2^-20 is far above the rounding of the
/// logarithm and the divisions, so the early answer is always the one the full test gives.
inline bool flight_surely_beyond(float u, float length, float density) { return u >= length * density * (1.0f + 0x1p-20f); }

/// A medium's identity: its primitive and the instance it is met in.
inline uint32_t medium_identity(uint32_t instance, uint32_t prim_index) { return instance * 0x9e3779b9u + prim_index; }
/// The medium's random number for this ray, hash32(key, identity), from mix64(identity) (`mixed`), which a
/// medium tested by every ray keeps (FillingMedium).
inline float medium_u_mixed(const Ray& ray, uint64_t mixed) { return unit_float(static_cast<uint32_t>(mix64(ray.key ^ mixed) >> 32)); }
inline float medium_u(const Ray& ray, uint32_t identity) { return medium_u_mixed(ray, mix64(identity)); }

/// Whether the flight ends inside the medium decides on the whole of its part of the ray past t_min, and
/// the hit is then kept only before t_max: so the decision is the same whatever t_max a query has come
/// down to when it tests the medium, and a query may test media in any order, before its surfaces or after.
/// t_max serves only to stop early, where the flight surely ends beyond it.
bool intersect_medium(float t_enter, float t_exit, float density, float u, float world_length, float t_min,
                      float t_max, float* t) {
    t_enter = max_or_second(t_enter, t_min);  // std::fmax and fmin, without their library calls
    const float reach = min_or_second(t_exit, t_max);
    if (!(t_enter < reach)) return false;
    if (flight_surely_beyond(u, (reach - t_enter) * world_length, density)) return false;
    // u is a multiple of 2^-24 below 1, so 1 - u is exact and logf(1 - u) is as accurate as log1pf(-u),
    // at half its cost in glibc (34 instructions a call against 68).
    float flight = -std::log(1.0f - u) / density;
    if (!(flight < (t_exit - t_enter) * world_length)) return false;
    *t = t_enter + flight / world_length;
    return *t > t_min && *t < t_max;
}

/// Quad coordinates moved inside the quad by at least `margin` (object space, per axis) from each edge,
/// where the quad is wide enough: the parameter step along u that moves the point by |margin| . |u| / |u|.
Vec2 inset_from_edges(const QuadPrim& q, Vec2 ab, Vec3 margin) {
    float ma = dot(margin, abs(q.u)) / dot(q.u, q.u), mb = dot(margin, abs(q.v)) / dot(q.v, q.v);
    if (ma < 0.5f) ab.x = std::clamp(ab.x, ma, 1.0f - ma);
    if (mb < 0.5f) ab.y = std::clamp(ab.y, mb, 1.0f - mb);
    return ab;
}

SurfaceKind kind_of(PrimType type) {
    switch (type) {
        case PrimType::quad: return SurfaceKind::planar;
        case PrimType::sphere:
        case PrimType::box: return SurfaceKind::closed;
        case PrimType::medium_sphere:
        case PrimType::medium_box: return SurfaceKind::medium;
    }
    return SurfaceKind::closed;
}

/// Where the line of `ray` (in the BLAS's space) enters and leaves the boundary of the medium `prim` of
/// `blas`, if it meets it. (intersect_medium_prim makes the same choice in its own branches: through this
/// call GCC 12 made final's renders 0.37% more instructions, 513,292,450 against 511,384,789.)
GLINT_HOT_INLINE bool medium_interval(const Blas& blas, const Primitive& prim, const Ray& ray, float* t0, float* t1) {
    if (prim.type == PrimType::medium_sphere) return sphere_line_interval(blas.spheres[prim.index], ray, t0, t1);
    int f0, f1;
    return box_line_interval(blas.boxes[prim.index], ray, t0, t1, &f0, &f1);
}

/// intersect_prim() for a medium `prim` of `blas`, `u` being its random number for the ray (medium_u).
GLINT_HOT_INLINE bool intersect_medium_prim(const Blas& blas, const Primitive& prim, float u, const Ray& ray,
                                            float world_length, float t_min, float t_max, float* t) {
    // The part of the ray inside the medium is at most (t_max - t_min) long (both rounded monotonically),
    // so a flight surely beyond that needs no boundary test at all: once the surfaces have shortened t_max
    // (thin media are tested after them), that is most rays through thin fog.
    if (flight_surely_beyond(u, (t_max - t_min) * world_length, prim.density)) return false;
    float t0, t1;
    if (prim.type == PrimType::medium_sphere) {
        if (!sphere_line_interval(blas.spheres[prim.index], ray, &t0, &t1)) return false;
    } else {
        int f0, f1;
        if (!box_line_interval(blas.boxes[prim.index], ray, &t0, &t1, &f0, &f1)) return false;
    }
    return intersect_medium(t0, t1, prim.density, u, world_length, t_min, t_max, t);
}

bool intersect_prim(const Blas& blas, uint32_t prim_index, uint32_t instance, const Ray& ray, float world_length,
                    float t_min, float t_max, float* t, Vec2* uv, uint8_t* face) {
    const Primitive& prim = blas.prims[prim_index];
    switch (prim.type) {
        case PrimType::sphere: return intersect_sphere(blas.spheres[prim.index], ray, t_min, t_max, t);
        case PrimType::quad: return intersect_quad(blas.quads[prim.index], ray, t_min, t_max, t, uv);
        case PrimType::box: {
            int f = 0;
            if (!intersect_box(blas.boxes[prim.index], ray, t_min, t_max, t, &f)) return false;
            *face = static_cast<uint8_t>(f);
            return true;
        }
        case PrimType::medium_sphere:
        case PrimType::medium_box:
            return intersect_medium_prim(blas, prim, medium_u(ray, medium_identity(instance, prim_index)), ray, world_length, t_min,
                                         t_max, t);
    }
    return false;
}

Ray to_object(const InstancePrim& inst, const Ray& ray) {
    if (inst.identity) return ray;
    Ray r = ray;
    r.origin = inst.object_from_world.point(ray.origin);
    r.direction = inst.object_from_world.vector(ray.direction);
    return r;
}

GLINT_HOT_INLINE bool intersect_planes(const std::vector<PlanePrim>& planes, const Ray& ray, float t_min, float& t_max, Hit* hit) {
    if (planes.empty()) return false;
    bool any = false;
    uint32_t nearest = 0;
    for (uint32_t i = 0; i < planes.size(); ++i) {
        float t;
        const PlanePrim& plane = planes[i];
        const bool take = plane.axis >= 0 ? axis_plane_candidate(plane.plane, plane.axis, ray, t_min, t_max, &t)
                                          : plane_candidate(plane.plane, ray, t_min, t_max, &t);
        // Taken in selects on registers, not a branch: whether a scattered ray meets the floor is a coin
        // toss, and the branch measured 1.05x slower on cover.
        t_max = select_bits(take, t, t_max);
        nearest = select_bits(take, i, nearest);
        any |= take;
    }
    // Written whole whether or not a plane was taken, so that no store waits on the test: the planes come
    // first in every query, so the record holds nothing of this query yet, and a query that finds nothing
    // leaves it unspecified (no caller reads the record of a miss).
    hit->set(t_max, plane_hit, nearest, Vec2(0.0f), 0, SurfaceKind::planar);
    return any;
}

}  // namespace

namespace {

/// Media leaves met during a traversal, tested only once every surface has been: a medium's free flight
/// is then compared with the distance to the nearest surface rather than to the far side of the medium, so
/// the test can mostly stop before its logarithm (intersect_medium). The nearest hit is the same whatever
/// the order. Leaves beyond its capacity are tested at once.
struct DeferredMedia {
    static constexpr int capacity = 8;
    /// `query_ray`: the query's ray, which outlives the traversal, so that an entry of a BLAS it goes through
    /// unchanged (a scene of one group, an identity instance) points to it rather than copying it.
    explicit DeferredMedia(const Ray* query_ray = nullptr) : world(query_ray) {}
    // A copy's entries would point into the original's `copies`.
    DeferredMedia(const DeferredMedia&) = delete;
    DeferredMedia& operator=(const DeferredMedia&) = delete;
    // No member initialisers in the buffers: they must not be filled on every query.
    struct Entry {
        const Blas* blas;
        uint32_t instance, block;
        const Ray* ray;  ///< in the BLAS's space: the query's ray, or a copy in `copies`
    };
    /// Adds the media leaf `block` of `blas` (instance `instance`) met by `r`, the ray in the BLAS's space.
    /// Precondition: count < capacity.
    GLINT_HOT_INLINE void add(const Blas& blas, uint32_t instance, uint32_t block, const Ray& r) {
        const Ray* kept = &r;
        if (kept != world) kept = new (copies[count]) Ray(r);  // carried into an instance's space: gone after its walk
        entries[count++] = {&blas, instance, block, kept};
    }
    /// Whether the query tested medium `prim` of `instance` already (its StartMedium), so that it skips it.
    GLINT_HOT_INLINE bool tested(uint32_t instance, uint32_t prim) const { return instance == start.instance && prim == start.prim; }
    Entry entries[capacity];
    alignas(Ray) unsigned char copies[capacity][sizeof(Ray)];
    int count = 0;
    const Ray* world;
    StartMedium start;  ///< the medium the query tested first, if any
};
static_assert(std::is_trivially_copyable_v<Ray> && std::is_trivially_destructible_v<Ray>);

/// Tests the media leaf `block` of `blas`, shortening t_max on a hit.
template <bool any_hit>
bool intersect_media_leaf(const Blas& blas, uint32_t inst_index, uint32_t block_index, const Ray& r, float world_length,
                          float t_min, float& t_max, Hit* hit) {
    const ItemBlock& block = blas.item_blocks[block_index];
    bool found = false;
    for (uint32_t prim_index : block.item) {  // media only: the BLAS's leaves of items are its media
        if (prim_index == ~0u) break;
        float t;
        if (!intersect_medium_prim(blas, blas.prims[prim_index], medium_u(r, medium_identity(inst_index, prim_index)), r,
                                   world_length, t_min, t_max, &t))
            continue;
        t_max = t;
        hit->set(t, inst_index, prim_index, Vec2(0.0f), 0, SurfaceKind::medium);
        found = true;
        if constexpr (any_hit) break;
    }
    return found;
}

/// The media leaves a query deferred (DeferredMedia), tested once its surfaces have shortened t_max; `found`
/// says whether the query has a hit already (with `any_hit`, then none is tested). Returns whether it has
/// one after them.
template <bool any_hit>
bool intersect_deferred_media(const DeferredMedia& deferred, float world_length, float t_min, float& t_max, Hit* hit,
                              bool found) {
    for (int i = 0; i < deferred.count && !(any_hit && found); ++i) {
        const DeferredMedia::Entry& e = deferred.entries[i];
        found |= intersect_media_leaf<any_hit>(*e.blas, e.instance, e.block, *e.ray, world_length, t_min, t_max, hit);
    }
    return found;
}

/// The scene's filling media (CompiledScene::filling_media), tested as intersect_deferred_media tests the
/// deferred ones: after every surface, the ray being in render space, which is their identity instances'.
template <bool any_hit>
GLINT_HOT_INLINE bool intersect_filling_media(const CompiledScene& scene, const Ray& ray, float world_length, float t_min,
                                              float& t_max, Hit* hit, bool found) {
    for (const FillingMedium& m : scene.filling_media) {
        if (any_hit && found) break;
        const Blas& blas = scene.blases[scene.instances[m.instance].blas];
        float t;
        if (!intersect_medium_prim(blas, blas.prims[m.prim], medium_u_mixed(ray, m.mixed_identity), ray, world_length, t_min,
                                   t_max, &t))
            continue;
        t_max = t;
        hit->set(t, m.instance, m.prim, Vec2(0.0f), 0, SurfaceKind::medium);
        found = true;
    }
    return found;
}

/// The leaf test of one BLAS's traversal (intersect_blas_inline): the nearest hit in a leaf block of the ray
/// `r` (in the BLAS's space), shortening `tmax` to it; media leaves go to `deferred` while it has room. With
/// `spheres_only`, for a BLAS whose every leaf is a sphere block (Blas::spheres_only), the leaf's kind is
/// not read.
template <bool any_hit, uint32_t K, bool spheres_only = false>
struct BlasLeafTest {
    const Blas& blas;
    uint32_t inst_index;
    const Ray& r;
    float world_length, t_min;
    Hit* hit;
    DeferredMedia& deferred;

    GLINT_HOT_INLINE bool operator()(WideRef leaf, float& tmax) const {
        constexpr bool motion = (K & kernel_feature::motion) != 0;
        float t;
        Vec2 uv(0.0f);
        int face = 0;
        // A block's nearest lane, or -1: it becomes the hit, and t_max shrinks to it.
        auto take = [&](int lane, const uint32_t* prims, SurfaceKind kind) {
            if (lane < 0) return false;
            tmax = t;
            hit->set(t, inst_index, prims[lane], uv, static_cast<uint8_t>(face), kind);
            return true;
        };
        if constexpr (spheres_only) {
            const SphereBlock& block = blas.sphere_blocks[leaf.index];
            return take(intersect_sphere_block<motion>(block, r, t_min, tmax, &t), block.prim, SurfaceKind::closed);
        }
        switch (leaf.kind) {
            case leaf_spheres: {
                const SphereBlock& block = blas.sphere_blocks[leaf.index];
                return take(intersect_sphere_block<motion>(block, r, t_min, tmax, &t), block.prim, SurfaceKind::closed);
            }
            case leaf_boxes: {
                const BoxBlock& block = blas.box_blocks[leaf.index];
                return take(intersect_box_block(block, r, t_min, tmax, &t, &face), block.prim, SurfaceKind::closed);
            }
            case leaf_quads: {
                const QuadBlock& block = blas.quad_blocks[leaf.index];
                return take(intersect_quad_block(block, r, t_min, tmax, &t, &uv), block.prim, SurfaceKind::planar);
            }
            default: {  // media: only scenes with them have such leaves
                if constexpr ((K & kernel_feature::media) == 0) return false;
                // Media leaves hold one medium each; the query's start medium was tested first.
                if (deferred.tested(inst_index, blas.item_blocks[leaf.index].item[0])) return false;
                if (leaf.kind == leaf_items && deferred.count < DeferredMedia::capacity) {
                    deferred.add(blas, inst_index, leaf.index, r);
                    return false;
                }
                // A dense medium (or one past the deferral's room) at once: a ray through it mostly scatters
                // there, and its flight then bounds the rest of the walk. A surface met later at exactly the
                // flight's distance still wins, as it does over a deferred medium: t_max goes one step past.
                if (!intersect_media_leaf<any_hit>(blas, inst_index, leaf.index, r, world_length, t_min, tmax, hit)) return false;
                tmax = std::bit_cast<float>(std::bit_cast<uint32_t>(tmax) + 1u);  // tmax > t_min >= 0: the next float
                return true;
            }
        }
    }
};

/// The nearest hit in one BLAS of a ray in its object space, or with `any_hit` the first found; K holds
/// the kernel_feature bits compiled in. Media leaves go to `deferred` while it has room. With `leaf_root`,
/// a BLAS small enough for one leaf block (a box, a room of quads) is tested inline, without a call into
/// the traversal: for the TLAS's leaves, where an instance is often one. `wide`, when given, is `r` prepared
/// for the traversal (a TLAS's, shared with its identity instances).
template <bool any_hit, uint32_t K, bool leaf_root = false>
GLINT_HOT_INLINE bool intersect_blas_inline(const Blas& blas, uint32_t inst_index, const Ray& r, float world_length, float t_min, float& t_max,
                    Hit* hit, DeferredMedia& deferred, const WideRay* wide = nullptr) {
    const BlasLeafTest<any_hit, K> test_leaf{blas, inst_index, r, world_length, t_min, hit, deferred};
    if (leaf_root && blas.bvh.root.kind != wide_node) return blas.bvh.root.kind != wide_empty && test_leaf(blas.bvh.root, t_max);
    if (wide) return traverse_wide_bvh<any_hit>(blas.bvh, *wide, t_min, t_max, test_leaf);
    return traverse_wide_bvh<any_hit>(blas.bvh, r, t_min, t_max, test_leaf);
}

/// intersect_blas_inline as a call, with `r` prepared in `wide` (unread when the BLAS's root is a leaf): for
/// the TLAS's leaves, where inlining it would only grow the loop.
template <bool any_hit, uint32_t K, bool leaf_root = false>
bool intersect_blas(const Blas& blas, uint32_t inst_index, const Ray& r, const WideRay& wide, float world_length, float t_min,
                    float& t_max, Hit* hit, DeferredMedia& deferred) {
    return intersect_blas_inline<any_hit, K, leaf_root>(blas, inst_index, r, world_length, t_min, t_max, hit, deferred, &wide);
}

/// Calls test(blas, r, wide_r) for instance `inst` of a TLAS leaf and the world ray `ray` (prepared in
/// `wide`): an identity instance takes both as they are; a transformed one takes the ray carried into its
/// space, prepared only when its BLAS is more than a leaf (else `wide`, which a leaf root never reads).
template <uint32_t K, class Test>
GLINT_HOT_INLINE auto with_object_ray(const CompiledScene& scene, const InstancePrim& inst, const Ray& ray, const WideRay& wide,
                                      Test&& test) {
    const Blas& blas = scene.blases[inst.blas];
    if ((K & kernel_feature::transforms) == 0 || inst.identity) return test(blas, ray, wide);
    Ray object_ray = to_object(inst, ray);
    if (blas.bvh.root.kind != wide_node) return test(blas, object_ray, wide);
    return test(blas, object_ray, WideRay(object_ray));
}

/// What the shortcuts out of an isolated medium read: the BLAS it lies in, its own primitive there, and its
/// neighbours (prim indices into that BLAS, spheres all).
struct IsolatedMediumView {
    const CompiledScene& scene;
    const IsolatedMedium& medium;
    const Blas& blas;
    const Primitive& prim;
    IsolatedMediumView(const CompiledScene& s, const IsolatedMedium& m)
        : scene(s), medium(m), blas(s.blases[s.instances[m.instance].blas]), prim(blas.prims[m.prim]) {}
    /// The prim index of neighbour k < medium.count.
    uint32_t neighbour(uint32_t k) const { return scene.isolated_neighbours[medium.first + k]; }
    const Sphere& sphere(uint32_t prim_index) const { return blas.spheres[blas.prims[prim_index].index]; }
};

/// The shortcut out of an isolated medium (IsolatedMedium) for a closest-hit query whose ray starts in it
/// (StartMedium), before the query's BVH. The medium first: a hit there shortens t_max to one step past its
/// distance, as a dense medium met in the traversal does, so that a surface at exactly that distance still
/// wins, and so does a filling medium tested after it; `deferred` keeps it, so that the traversal skips it.
/// (Its test is intersect_medium_prim's without the early answer, which is always the full test's.) Then
/// its spheres as the BVH's leaves test them, its shell from the medium's own roots (sphere_line_interval of
/// the same sphere). Returns whether the ray starts inside the medium and the nearest hit so far lies
/// before its exit, so that nothing else can be nearer: the query then skips its BVH. Else it goes on from
/// what it found.
GLINT_HOT_INLINE bool leave_isolated_medium(const CompiledScene& scene, const IsolatedMedium& medium, const Ray& ray,
                                            float world_length, float t_min, float& t_max, Hit* hit, bool& any,
                                            DeferredMedia& deferred) {
    deferred.start = {medium.instance, medium.prim};
    const IsolatedMediumView view(scene, medium);
    float t0, t1, t;
    if (!medium_interval(view.blas, view.prim, ray, &t0, &t1)) return false;  // the medium's test finds nothing either
    if (intersect_medium(t0, t1, view.prim.density, medium_u(ray, medium_identity(medium.instance, medium.prim)), world_length,
                         t_min, t_max, &t)) {
        hit->set(t, medium.instance, medium.prim, Vec2(0.0f), 0, SurfaceKind::medium);
        t_max = std::bit_cast<float>(std::bit_cast<uint32_t>(t) + 1u);  // t > t_min >= 0: the next float
        any = true;
    }
    auto take = [&](uint32_t prim_index, float t_hit) {
        t_max = t_hit;
        hit->set(t_hit, medium.instance, prim_index, Vec2(0.0f), 0, SurfaceKind::closed);
        any = true;
    };
    if (medium.shell != IsolatedMedium::no_shell) {  // intersect_sphere() on the same roots
        if (t0 > t_min && t0 < t_max) take(medium.shell, t0);
        else if (t1 > t_min && t1 < t_max) take(medium.shell, t1);
    }
    for (uint32_t k = 0; k < medium.count; ++k) {
        const uint32_t prim_index = view.neighbour(k);
        if (intersect_sphere(view.sphere(prim_index), ray, t_min, t_max, &t)) take(prim_index, t);
    }
    return t0 <= t_min && t_max <= t1;
}

template <bool any_hit, uint32_t K>
bool intersect_scene(const CompiledScene& scene, const Ray& ray, float t_min, float t_max, Hit* hit, StartMedium start = {}) {
    // Unbounded planes first: a plane hit shortens t_max before the BVH is entered.
    bool any = intersect_planes(scene.planes, ray, t_min, t_max, hit);
    if (any_hit && any) return true;
    // Only media read the ray's length in world units (their density is per world unit).
    float world_length = (K & kernel_feature::media) ? length(ray.direction) : 1.0f;
    DeferredMedia deferred(&ray);
    // Media met on the way, tested once the surfaces have shortened t_max.
    auto finish = [&](bool found) __attribute__((always_inline)) {
        if constexpr ((K & kernel_feature::media) != 0) {
            found = intersect_deferred_media<any_hit>(deferred, world_length, t_min, t_max, hit, found);
            found = intersect_filling_media<any_hit>(scene, ray, world_length, t_min, t_max, hit, found);
        }
        return found;
    };
    // A ray that starts inside an isolated medium: that medium and its spheres first, and where their
    // nearest hit lies before the medium's exit, nothing else.
    if constexpr (!any_hit && (K & kernel_feature::media) != 0)
        if (start.any())
            if (const IsolatedMedium* medium = scene.isolated_medium(start)) {
                if (leave_isolated_medium(scene, *medium, ray, world_length, t_min, t_max, hit, any, deferred)) return finish(any);
            }
    // A scene of one group placed once, untransformed (no instances at all), has nothing for a TLAS to
    // choose: its BLAS is the whole scene, and its own root box culls as well as the TLAS's would. (A scene
    // with transformed instances never is one.)
    if constexpr ((K & kernel_feature::transforms) == 0)
        if (scene.instances.size() == 1)
            return finish(intersect_blas_inline<any_hit, K>(scene.blases[scene.instances[0].blas], 0, ray, world_length, t_min,
                                                     t_max, hit, deferred) ||
                          any);
    if constexpr ((K & kernel_feature::transforms) != 0)
        if (scene.oriented_boxes.count > 0) {
            // One identity instance and boxes each placed by its own transform: the instance's BLAS with the
            // ray as it is, then every box in one block.
            const uint32_t root = scene.box_scene_root;
            any |= intersect_blas_inline<any_hit, K, true>(scene.blases[scene.instances[root].blas], root, ray, world_length,
                                                           t_min, t_max, hit, deferred);
            if (any_hit && any) return true;
            float t;
            int face = 0;
            const OrientedBoxBlock& boxes = scene.oriented_boxes;
            int lane = intersect_oriented_box_block(boxes, ray, t_min, t_max, &t, &face);
            if (lane >= 0) {
                t_max = t;
                hit->set(t, boxes.instance[lane], boxes.prim[lane], Vec2(0.0f), static_cast<uint8_t>(face), SurfaceKind::closed);
                any = true;
                if (any_hit) return true;
            }
            return finish(any);
        }
    if (scene.tlas.root.kind == wide_empty) return finish(any);
    const WideRay wide(ray);
    any |= traverse_wide_bvh<any_hit>(scene.tlas, wide, t_min, t_max, [&](WideRef leaf, float& tmax) {
        bool found = false;
        for (uint32_t inst_index : scene.tlas_blocks[leaf.index].item) {
            if (inst_index == ~0u) break;
            found |= with_object_ray<K>(scene, scene.instances[inst_index], ray, wide, [&](const Blas& blas, const Ray& r, const WideRay& w) {
                return intersect_blas<any_hit, K, true>(blas, inst_index, r, w, world_length, t_min, tmax, hit, deferred);
            });
            if (any_hit && found) break;
        }
        return found;
    });
    if (any_hit && any) return true;
    return finish(any);
}

/// intersect_scene<false, K> over (0, infinity) for two rays at once, their traversals stepped in turn
/// (traverse_wide_bvh_pair) in a scene of one untransformed group, else one after the other: each finds
/// what it finds alone. Returns whether each found a hit, in bits 0 and 1.
template <uint32_t K>
int intersect_scene_pair(const CompiledScene& scene, const Ray& ra, Hit* ha, const Ray& rb, Hit* hb, StartMedium start_a = {},
                         StartMedium start_b = {}) {
    if constexpr ((K & kernel_feature::transforms) == 0)
        if (scene.instances.size() == 1) {
            constexpr bool media = (K & kernel_feature::media) != 0;
            float t_max_a = infinity, t_max_b = infinity;
            const bool planes_a = intersect_planes(scene.planes, ra, 0.0f, t_max_a, ha);
            const bool planes_b = intersect_planes(scene.planes, rb, 0.0f, t_max_b, hb);
            const float length_a = media ? length(ra.direction) : 1.0f, length_b = media ? length(rb.direction) : 1.0f;
            DeferredMedia deferred_a(&ra), deferred_b(&rb);
            const Blas& blas = scene.blases[scene.instances[0].blas];
            auto walk = [&]<bool spheres_only>() __attribute__((always_inline)) {
                const BlasLeafTest<false, K, spheres_only> leaf_a{blas, 0, ra, length_a, 0.0f, ha, deferred_a};
                const BlasLeafTest<false, K, spheres_only> leaf_b{blas, 0, rb, length_b, 0.0f, hb, deferred_b};
                return traverse_wide_bvh_pair<false>(blas.bvh, ra, 0.0f, t_max_a, leaf_a, rb, 0.0f, t_max_b, leaf_b);
            };
            const int found = blas.spheres_only ? walk.template operator()<true>() : walk.template operator()<false>();
            bool found_a = (found & 1) || planes_a, found_b = (found & 2) || planes_b;
            if constexpr (media) {  // as intersect_scene's finish()
                found_a = intersect_deferred_media<false>(deferred_a, length_a, 0.0f, t_max_a, ha, found_a);
                found_b = intersect_deferred_media<false>(deferred_b, length_b, 0.0f, t_max_b, hb, found_b);
                found_a = intersect_filling_media<false>(scene, ra, length_a, 0.0f, t_max_a, ha, found_a);
                found_b = intersect_filling_media<false>(scene, rb, length_b, 0.0f, t_max_b, hb, found_b);
            }
            return int(found_a) | int(found_b) << 1;
        }
    const bool found_a = intersect_scene<false, K>(scene, ra, 0.0f, infinity, ha, start_a);
    return int(found_a) | int(intersect_scene<false, K>(scene, rb, 0.0f, infinity, hb, start_b)) << 1;
}

/// Whether intersect_scene_bundle<K> can trace the scene's rays as bundles: a scene of one untransformed
/// group (no TLAS) whose BLAS is more than a leaf, in a kernel without motion or media (every lane then
/// meets the same static surfaces, and no free flight depends on the ray).
template <uint32_t K>
bool bundle_ready(const CompiledScene& scene) {
    if constexpr ((K & (kernel_feature::transforms | kernel_feature::motion | kernel_feature::media)) != 0) return false;
    return scene.instances.size() == 1 && scene.blases[scene.instances[0].blas].bvh.root.kind == wide_node;
}

/// intersect_scene<false, K> over (0, infinity) for bundle_width rays at once that go nearly the same way (a
/// pixel's camera rays): one traversal of the BLAS for all of them, its nodes tested with the bundle's
/// interval (Boulos et al. 2006) rather than ray by ray, and its sphere leaves a sphere at a time against
/// every lane. Lanes from `count` on repeat ray 0; only hits[0, count) are written. Returns the lanes with
/// a hit.
///
/// Each lane finds what it finds alone: the interval test enters every child that any lane's own slab test
/// would (the lanes' origins and reciprocals bound, and IEEE operations are monotonic in each operand, so
/// the interval's near distance is at most each lane's and its far one at least), and a leaf's lanes run
/// the one-ray test's arithmetic per lane, so every lane meets every primitive it would alone, and keeps
/// the nearest (a tie within a block to the lower lane, as alone). A bundle whose lanes differ in an axis's
/// direction sign, or with a zero direction component, has no such interval: its rays go two at a time.
template <uint32_t K>
int intersect_scene_bundle(const CompiledScene& scene, const Ray* rays, int count, Hit* hits) {
    using F = BundleF;  // a ray a lane
    using C = WideF;  // a node's children a lane
    using V = V3<F>;
    constexpr int W = bundle_width;
    auto two_at_a_time = [&] {
        int found = 0;
        for (int i = 0; i < count; i += 2) {
            if (i + 1 < count)
                found |= intersect_scene_pair<K>(scene, rays[i], &hits[i], rays[i + 1], &hits[i + 1]) << i;
            else if (intersect_scene<false, K>(scene, rays[i], 0.0f, infinity, &hits[i]))
                found |= 1 << i;
        }
        return found;
    };
    if (!bundle_ready<K>(scene)) return two_at_a_time();
    alignas(64) float o[3][W], d[3][W], tmax[W];
    for (int i = 0; i < W; ++i) {
        const Ray& r = rays[i < count ? i : 0];
        for (int axis = 0; axis < 3; ++axis) o[axis][i] = r.origin[axis], d[axis][i] = r.direction[axis];
    }
    const V O = V::load(o[0], o[1], o[2]), D = V::load(d[0], d[1], d[2]);
    // Per axis: the direction's sign (the same in every lane, else no interval) and the bounds of the lanes'
    // origins and reciprocals (1 / d, as WideRay takes them).
    const V inv{F(1.0f) / D.x, F(1.0f) / D.y, F(1.0f) / D.z};
    // The least or greatest of the lanes.
    auto fold = [](F v, auto pick) {
        alignas(64) float x[W];
        v.store(x);
        float m = x[0];
        for (int i = 1; i < W; ++i) m = pick(m, x[i]);
        return m;
    };
    auto least_of = [&](F v) { return fold(v, [](float a, float b) { return std::min(a, b); }); };
    auto greatest_of = [&](F v) { return fold(v, [](float a, float b) { return std::max(a, b); }); };
    const F* inv_axis[3] = {&inv.x, &inv.y, &inv.z};
    const F* o_axis[3] = {&O.x, &O.y, &O.z};
    const F* d_axis[3] = {&D.x, &D.y, &D.z};
    C o_near[3], o_far[3], inv_small[3], inv_large[3];
    int near_row[3], far_row[3];
    for (int axis = 0; axis < 3; ++axis) {
        const F v = *inv_axis[axis];
        // Every lane's reciprocal finite (no zero component) and of one sign.
        const int negative = sign_mask(v).bits();
        if ((negative != 0 && negative != (1 << W) - 1) || (abs(v) < F(infinity)).bits() != (1 << W) - 1 ||
            (abs(*o_axis[axis]) < F(infinity)).bits() != (1 << W) - 1)
            return two_at_a_time();
        // The near plane's distance is least from the origin farthest along the direction, the far plane's
        // greatest from the nearest one; each is then scaled by the reciprocal that makes it least or greatest.
        const bool positive = negative == 0;
        const float o_lo = least_of(*o_axis[axis]), o_hi = greatest_of(*o_axis[axis]);
        near_row[axis] = positive ? axis : axis + 3;
        far_row[axis] = positive ? axis + 3 : axis;
        o_near[axis] = C(positive ? o_hi : o_lo);
        o_far[axis] = C(positive ? o_lo : o_hi);
        inv_small[axis] = C(least_of(v));
        inv_large[axis] = C(greatest_of(v));
    }
    // dist * inv is least at inv_lo when dist >= 0 and at inv_hi when dist < 0 (whatever the sign of inv).
    auto least = [&](C dist, int axis) { return dist * select(dist >= C(0.0f), inv_small[axis], inv_large[axis]); };
    auto greatest = [&](C dist, int axis) { return dist * select(dist >= C(0.0f), inv_large[axis], inv_small[axis]); };

    // What each lane's nearest hit so far is: a plane (plane_index), a sphere (prim), or another primitive
    // whose Hit is written already; the bits are exclusive.
    int plane_best = 0, sphere_best = 0, written_best = 0;
    alignas(64) uint32_t prim[W], plane_index[W];
    F T(infinity);
    // The planes first, as intersect_planes(): an axis-aligned one in lanes, with axis_plane_candidate's
    // arithmetic.
    for (uint32_t p = 0; p < scene.planes.size(); ++p) {
        const PlanePrim& plane = scene.planes[p];
        int took = 0;
        if (plane.axis >= 0) {
            const float n = component(plane.plane.normal, plane.axis);
            const F denom = F(n) * *d_axis[plane.axis];
            const F offset = F(component(plane.plane.point, plane.axis)) - *o_axis[plane.axis];
            const F num = F(n) * offset;
            const typename F::Mask certain = abs(num) > F(gamma_bound(4)) * (F(std::fabs(n)) * abs(offset));
            const F th = num / denom;
            const typename F::Mask take = certain & (th > F(0.0f)) & (th < T);
            took = take.bits();
            T = select(take, th, T);
        } else {
            T.store(tmax);
            for (int i = 0; i < W; ++i) {
                float t;
                if (intersect_plane(plane.plane, rays[i < count ? i : 0], 0.0f, tmax[i], &t)) tmax[i] = t, took |= 1 << i;
            }
            T = F::load(tmax);
        }
        for (int lanes = took; lanes; lanes &= lanes - 1) plane_index[std::countr_zero(static_cast<unsigned>(lanes))] = p;
        plane_best |= took;
    }
    const F a = dot(D, D);
    float t_hi = greatest_of(T);  // the largest of the lanes' t_max: what the interval's exit is cut at

    const Blas& blas = scene.blases[scene.instances[0].blas];
    const WideBvh& bvh = blas.bvh;
    WideTraversal walk;  // its stack and current entry; the loop below is the bundle's own
    walk.current = pack_wide_ref(bvh.root);
    for (;;) {
        const uint32_t current = walk.current;
        if ((current >> wide_index_bits) == wide_node) {
            const WideNode& node = bvh.nodes[current & (wide_index_limit - 1)];
            C nx = least(C::load(node.bounds[near_row[0]]) - o_near[0], 0);
            C ny = least(C::load(node.bounds[near_row[1]]) - o_near[1], 1);
            C nz = least(C::load(node.bounds[near_row[2]]) - o_near[2], 2);
            C fx = greatest(C::load(node.bounds[far_row[0]]) - o_far[0], 0);
            C fy = greatest(C::load(node.bounds[far_row[1]]) - o_far[1], 1);
            C fz = greatest(C::load(node.bounds[far_row[2]]) - o_far[2], 2);
            C enter = max_or_second(nx, max_or_second(ny, max_or_second(nz, C(0.0f))));
            C exit = min_or_second(fx, min_or_second(fy, min_or_second(fz, C(t_hi))));
            int mask = (enter <= exit * C(1.00000024f)).bits() & node.occupied;
            if (mask != 0) {
                walk.enter_nearest(node, mask, enter);
                continue;
            }
        } else {
            const WideRef leaf = unpack_wide_ref(current);
            if (leaf.kind == leaf_spheres) {
                const SphereBlock& block = blas.sphere_blocks[leaf.index];
                int updated = 0;
                for (int j = 0; j < simd_width && block.prim[j] != ~0u; ++j) {
                    // intersect_sphere_block's arithmetic for sphere j, a lane per ray.
                    V f = O - V::broadcast(block.cx[j], block.cy[j], block.cz[j]);
                    float r = block.radius[j];
                    F b = dot(f, D);
                    F rr(r * r);
                    F cc = dot(f, f) - rr;
                    V x = cross(f, D);
                    F disc = a * rr - dot(x, x);
                    typename F::Mask real = disc >= F(0.0f);
                    if (!real.any()) continue;
                    F q = -(b + copysign(sqrt(disc), b));
                    typename F::Mask tangent = q == F(0.0f);
                    F t0 = select(tangent, F(0.0f), cc / q), t1 = select(tangent, F(0.0f), q / a);
                    typename F::Mask swap = t0 > t1;
                    F lo = select(swap, t1, t0), hi = select(swap, t0, t1);
                    typename F::Mask lo_ok = (lo > F(0.0f)) & (lo < T), hi_ok = (hi > F(0.0f)) & (hi < T);
                    typename F::Mask take = real & (lo_ok | hi_ok);
                    int bits = take.bits();
                    if (!bits) continue;
                    T = select(take, select(lo_ok, lo, hi), T);
                    updated |= bits;
                    for (int lanes = bits; lanes; lanes &= lanes - 1) prim[std::countr_zero(static_cast<unsigned>(lanes))] = block.prim[j];
                }
                if (updated) {
                    sphere_best |= updated;
                    plane_best &= ~updated, written_best &= ~updated;
                    t_hi = greatest_of(T);
                }
            } else {
                // Quads and boxes: each lane's own block test (they are rare in scenes bundles go through).
                T.store(tmax);
                DeferredMedia unused;
                for (int i = 0; i < W; ++i) {
                    const Ray& r = rays[i < count ? i : 0];
                    Hit h;
                    const BlasLeafTest<false, K> test{blas, 0, r, 1.0f, 0.0f, &h, unused};
                    if (test(leaf, tmax[i])) {
                        written_best |= 1 << i;
                        plane_best &= ~(1 << i), sphere_best &= ~(1 << i);
                        if (i < count) hits[i] = h;
                    }
                }
                T = F::load(tmax);
                t_hi = greatest_of(T);
            }
        }
        // The next entry that starts before some lane's nearest hit so far.
        if (!walk.pop_before(t_hi)) break;
    }
    const int lanes_in = (1 << count) - 1;
    T.store(tmax);
    for (int lanes = sphere_best & lanes_in; lanes; lanes &= lanes - 1) {
        int i = std::countr_zero(static_cast<unsigned>(lanes));
        hits[i].set(tmax[i], 0, prim[i], Vec2(0.0f), 0, SurfaceKind::closed);
    }
    for (int lanes = plane_best & lanes_in; lanes; lanes &= lanes - 1) {
        int i = std::countr_zero(static_cast<unsigned>(lanes));
        hits[i].set(tmax[i], plane_hit, plane_index[i], Vec2(0.0f), 0, SurfaceKind::planar);
    }
    return (sphere_best | plane_best | written_best) & lanes_in;
}

/// The density of the medium `prim` of `blas` times the world length of the part of the ray `r` (in the
/// BLAS's space) inside it over (0, t_max): its optical depth there.
inline float medium_optical_depth(const Blas& blas, const Primitive& prim, const Ray& r, float world_length, float t_max) {
    float t0, t1;
    if (!medium_interval(blas, prim, r, &t0, &t1)) return 0.0f;
    t0 = max_or_second(t0, 0.0f);
    t1 = min_or_second(t1, t_max);
    return t0 < t1 ? prim.density * ((t1 - t0) * world_length) : 0.0f;  // (adding 0 leaves a sum's bits)
}

/// Whether a surface lies along the ray in (0, t_max) in one BLAS (the ray in its object space), adding to
/// `optical_depth` the density times the world length of the ray's part inside each medium before t_max.
/// With `leaf_root`, a BLAS of one leaf block is tested inline (as intersect_blas). `wide`, when given, is `r`
/// prepared for the traversal.
template <uint32_t K, bool leaf_root = false>
bool shadow_blas(const Blas& blas, const Ray& r, float world_length, float t_max, float& optical_depth,
                 const WideRay* wide = nullptr) {
    constexpr bool motion = (K & kernel_feature::motion) != 0;
    float tm = t_max;
    auto test_leaf = [&](WideRef leaf, float& tmax) __attribute__((always_inline)) {
        float t;
        Vec2 uv(0.0f);
        int face = 0;
        switch (leaf.kind) {
            case leaf_spheres: return intersect_sphere_block<motion>(blas.sphere_blocks[leaf.index], r, 0.0f, tmax, &t) >= 0;
            case leaf_boxes: return intersect_box_block(blas.box_blocks[leaf.index], r, 0.0f, tmax, &t, &face) >= 0;
            case leaf_quads: return intersect_quad_block(blas.quad_blocks[leaf.index], r, 0.0f, tmax, &t, &uv) >= 0;
            default:
                if constexpr ((K & kernel_feature::media) != 0)
                    for (uint32_t prim_index : blas.item_blocks[leaf.index].item) {
                        if (prim_index == ~0u) break;
                        optical_depth += medium_optical_depth(blas, blas.prims[prim_index], r, world_length, tmax);
                    }
                return false;  // media attenuate; only surfaces block
        }
    };
    if (leaf_root && blas.bvh.root.kind != wide_node) return blas.bvh.root.kind != wide_empty && test_leaf(blas.bvh.root, tm);
    if (wide) return traverse_wide_bvh<true>(blas.bvh, *wide, 0.0f, tm, test_leaf);
    return traverse_wide_bvh<true>(blas.bvh, r, 0.0f, tm, test_leaf);
}

/// A shadow ray's shortcut out of an isolated medium it starts in (IsolatedMedium, as leave_isolated_medium):
/// 0 when the medium's shell or another of its spheres blocks it; else, when it starts inside the medium and
/// ends before its exit, the medium's optical depth along it in `optical_depth` (nothing else lies along it
/// then, and the query's sum starts at 0) and 1; else -1, for the whole query.
GLINT_HOT_INLINE int shadow_from_isolated_medium(const CompiledScene& scene, const IsolatedMedium& medium, const Ray& ray,
                                                 float world_length, float t_max, float* optical_depth) {
    const IsolatedMediumView view(scene, medium);
    float t0, t1, t;
    for (uint32_t k = 0; k < medium.count; ++k)
        if (intersect_sphere(view.sphere(view.neighbour(k)), ray, 0.0f, t_max, &t)) return 0;
    if (!medium_interval(view.blas, view.prim, ray, &t0, &t1)) return -1;
    // The shell's test on the medium's roots, as intersect_sphere() (the any-hit walk's sphere test) makes it.
    if (medium.shell != IsolatedMedium::no_shell && ((t0 > 0.0f && t0 < t_max) || (t1 > 0.0f && t1 < t_max))) return 0;
    if (!(t0 <= 0.0f && t_max <= t1)) return -1;
    *optical_depth = medium_optical_depth(view.blas, view.prim, ray, world_length, t_max);
    return 1;
}

/// Whether a surface blocks `ray` in (0, t_max), adding to `optical_depth` the media (filling ones aside)
/// met on the way: the walk of scene_transmittance, by the scene's shape as intersect_scene walks it.
template <uint32_t K>
bool shadow_walk(const CompiledScene& scene, const Ray& ray, float world_length, float t_max, float& optical_depth) {
    if ((K & kernel_feature::transforms) == 0 && scene.instances.size() == 1)
        return shadow_blas<K>(scene.blases[scene.instances[0].blas], ray, world_length, t_max, optical_depth);
    if ((K & kernel_feature::transforms) != 0 && scene.oriented_boxes.count > 0) {  // as in intersect_scene
        float t;
        int face;
        return shadow_blas<K, true>(scene.blases[scene.instances[scene.box_scene_root].blas], ray, world_length, t_max,
                                    optical_depth) ||
               intersect_oriented_box_block(scene.oriented_boxes, ray, 0.0f, t_max, &t, &face) >= 0;
    }
    float tm = t_max;
    const WideRay wide(ray);
    return traverse_wide_bvh<true>(scene.tlas, wide, 0.0f, tm, [&](WideRef leaf, float&) {
        for (uint32_t inst_index : scene.tlas_blocks[leaf.index].item) {
            if (inst_index == ~0u) break;
            if (with_object_ray<K>(scene, scene.instances[inst_index], ray, wide, [&](const Blas& blas, const Ray& r, const WideRay& w) {
                    return shadow_blas<K, true>(blas, r, world_length, t_max, optical_depth, &w);
                }))
                return true;
        }
        return false;
    });
}

template <uint32_t K>
float scene_transmittance(const CompiledScene& scene, const Ray& ray, float t_max, StartMedium start = {}) {
    Hit plane;
    float plane_t = t_max;
    if (intersect_planes(scene.planes, ray, 0.0f, plane_t, &plane)) return 0.0f;
    float world_length = (K & kernel_feature::media) ? length(ray.direction) : 1.0f;
    float optical_depth = 0.0f;
    // From inside an isolated medium, its shortcut may settle the ray (0: blocked; 1: it ends inside, and
    // only the filling media are left) or leave it to the walk (-1).
    int shortcut = -1;
    if constexpr ((K & kernel_feature::media) != 0)
        if (start.any())
            if (const IsolatedMedium* medium = scene.isolated_medium(start)) {
                shortcut = shadow_from_isolated_medium(scene, *medium, ray, world_length, t_max, &optical_depth);
                if (shortcut == 0) return 0.0f;
            }
    if (shortcut != 1 && shadow_walk<K>(scene, ray, world_length, t_max, optical_depth)) return 0.0f;
    if constexpr ((K & kernel_feature::media) == 0) return 1.0f;
    for (const FillingMedium& m : scene.filling_media) {
        const Blas& blas = scene.blases[scene.instances[m.instance].blas];
        optical_depth += medium_optical_depth(blas, blas.prims[m.prim], ray, world_length, t_max);
    }
    return std::exp(-optical_depth);
}

}  // namespace

bool CompiledScene::intersect(const Ray& ray, float t_min, float t_max, Hit* hit) const {
    return intersect_scene<false, kernel_feature::all>(*this, ray, t_min, t_max, hit);
}

template <uint32_t K>
bool CompiledScene::intersect_kernel(const Ray& ray, float t_min, float t_max, Hit* hit, StartMedium start) const {
    return intersect_scene<false, K>(*this, ray, t_min, t_max, hit, start);
}

template <uint32_t K>
int CompiledScene::intersect_pair_kernel(const Ray& a, Hit* hit_a, const Ray& b, Hit* hit_b, StartMedium start_a,
                                         StartMedium start_b) const {
    return intersect_scene_pair<K>(*this, a, hit_a, b, hit_b, start_a, start_b);
}

template <uint32_t K>
bool CompiledScene::bundle_ready_kernel() const {
    return bundle_ready<K>(*this);
}

template <uint32_t K>
int CompiledScene::intersect_bundle_kernel(const Ray* rays, int count, Hit* hits) const {
    return intersect_scene_bundle<K>(*this, rays, count, hits);
}

template <uint32_t K>
float CompiledScene::transmittance_kernel(const Ray& ray, float t_max, StartMedium start) const {
    return scene_transmittance<K>(*this, ray, t_max, start);
}

float CompiledScene::transmittance(const Ray& ray, float t_max) const {
    return scene_transmittance<kernel_feature::all>(*this, ray, t_max);
}

// One kernel per subset of kernel_feature bits (kernel_feature::count of them), for select_path_kernel().
#define GLINT_INTERSECT_KERNEL(K)                                                              \
    template bool CompiledScene::intersect_kernel<K>(const Ray&, float, float, Hit*, StartMedium) const;    \
    template int CompiledScene::intersect_pair_kernel<K>(const Ray&, Hit*, const Ray&, Hit*, StartMedium, StartMedium) const; \
    template bool CompiledScene::bundle_ready_kernel<K>() const;                                   \
    template int CompiledScene::intersect_bundle_kernel<K>(const Ray*, int, Hit*) const;           \
    template float CompiledScene::transmittance_kernel<K>(const Ray&, float, StartMedium) const; \
    template ShadingPoint CompiledScene::shading_point_kernel<K>(const Ray&, const Hit&, uint32_t*) const;
GLINT_INTERSECT_KERNEL(0) GLINT_INTERSECT_KERNEL(1) GLINT_INTERSECT_KERNEL(2) GLINT_INTERSECT_KERNEL(3) GLINT_INTERSECT_KERNEL(4) GLINT_INTERSECT_KERNEL(5) GLINT_INTERSECT_KERNEL(6) GLINT_INTERSECT_KERNEL(7)
GLINT_INTERSECT_KERNEL(8) GLINT_INTERSECT_KERNEL(9) GLINT_INTERSECT_KERNEL(10) GLINT_INTERSECT_KERNEL(11) GLINT_INTERSECT_KERNEL(12) GLINT_INTERSECT_KERNEL(13) GLINT_INTERSECT_KERNEL(14) GLINT_INTERSECT_KERNEL(15)
GLINT_INTERSECT_KERNEL(16) GLINT_INTERSECT_KERNEL(17) GLINT_INTERSECT_KERNEL(18) GLINT_INTERSECT_KERNEL(19) GLINT_INTERSECT_KERNEL(20) GLINT_INTERSECT_KERNEL(21) GLINT_INTERSECT_KERNEL(22) GLINT_INTERSECT_KERNEL(23)
GLINT_INTERSECT_KERNEL(24) GLINT_INTERSECT_KERNEL(25) GLINT_INTERSECT_KERNEL(26) GLINT_INTERSECT_KERNEL(27) GLINT_INTERSECT_KERNEL(28) GLINT_INTERSECT_KERNEL(29) GLINT_INTERSECT_KERNEL(30) GLINT_INTERSECT_KERNEL(31)
#undef GLINT_INTERSECT_KERNEL
static_assert(kernel_feature::count == 32, "instantiate a kernel for every subset");

namespace {

/// The nearest hits in (0, t_max) of a packet's rays in a packet_ready() scene: the room's quads first, then
/// the boxes against what they left, as intersect_scene() and scene_transmittance() test them.
GLINT_HOT_INLINE PacketHits nearest_in_packet(const CompiledScene& scene, const RayPacket& rays, LaneF t_max) {
    using F = LaneF;
    using V = V3<F>;
    V o = V::load(rays.ox, rays.oy, rays.oz), d = V::load(rays.dx, rays.dy, rays.dz);
    PacketHits nearest{t_max, F(-1.0f), F(0.0f), F(0.0f), F(0.0f)};
    F parallel_bound = F(1e-24f) * dot(d, d);
    for (int i = 0; i < scene.packet_quad_count; ++i)
        intersect_packet_quad(scene.packet_quads[i], o, d, parallel_bound, static_cast<float>(i), nearest);
    F room_t = nearest.t;
    for (int b = 0; b < scene.oriented_boxes.count; ++b)
        intersect_packet_oriented_box(scene.oriented_boxes, b, o, d, room_t, static_cast<float>(packet_first_box + b), nearest);
    return nearest;
}

}  // namespace

int CompiledScene::occluded_packet(const RayPacket& rays, const float* t_max) const {
    // Something hit below t_max is what the one-ray any-hit query finds first: a quad of the room's block
    // in (0, t_max), or failing that a box in (0, t_max) (the room's distance is still t_max then).
    alignas(lane_align) float limit[lane_width];
    std::copy_n(t_max, lane_width, limit);
    return (nearest_in_packet(*this, rays, LaneF::load(limit)).item >= LaneF(0.0f)).bits();
}

int CompiledScene::nearest_packet_hits(const RayPacket& rays, PacketHitLanes* out) const {
    using F = LaneF;
    PacketHits nearest = nearest_in_packet(*this, rays, F(infinity));
    nearest.t.store(out->t), nearest.item.store(out->item), nearest.a.store(out->a), nearest.b.store(out->b);
    nearest.face.store(out->face);
    return (nearest.item >= F(0.0f)).bits();
}

int CompiledScene::intersect_packet(const RayPacket& rays, Hit* hits) const {
    PacketHitLanes h;
    const int found = nearest_packet_hits(rays, &h);
    for (int m = found; m != 0; m &= m - 1) {
        const int lane = std::countr_zero(static_cast<unsigned>(m));
        hits[lane] = packet_hit(h, lane);
    }
    return found;
}

bool CompiledScene::intersect_planes(const Ray& ray, float t_min, float& t_max, Hit* hit) const {
    return glint::intersect_planes(planes, ray, t_min, t_max, hit);
}

bool intersect_primitive(const Blas& blas, uint32_t prim_index, uint32_t instance, const Ray& ray, float world_length,
                         float t_min, float t_max, float* t, Vec2* uv, uint8_t* face) {
    return intersect_prim(blas, prim_index, instance, ray, world_length, t_min, t_max, t, uv, face);
}

bool CompiledScene::occluded(const Ray& ray, float t_max) const {
    Hit hit;
    return intersect_scene<true, kernel_feature::all>(*this, ray, 0.0f, t_max, &hit);
}

void CompiledScene::refresh_material_features() {
    features.emission = false;
    features.patterned_materials = false;
    for (const Material& m : materials) {
        features.emission |= m.type == MaterialType::diffuse_light;
        if (material_uses_texture(m) && m.texture < textures.size())
            features.patterned_materials |= textures[m.texture].type != TextureType::solid;
    }
    lights = LightSet::build(*this);
}

bool CompiledScene::intersect_brute_force(const Ray& ray, float t_min, float t_max, Hit* hit) const {
    bool any = intersect_planes(ray, t_min, t_max, hit);
    float world_length = length(ray.direction);
    for (uint32_t i = 0; i < instances.size(); ++i) {
        const Blas& blas = blases[instances[i].blas];
        Ray r = to_object(instances[i], ray);
        for (uint32_t p = 0; p < blas.prims.size(); ++p) {
            float t;
            Vec2 uv(0.0f);
            uint8_t face = 0;
            if (intersect_prim(blas, p, i, r, world_length, t_min, t_max, &t, &uv, &face)) {
                t_max = t;
                hit->set(t, i, p, uv, face, kind_of(blas.prims[p].type));
                any = true;
            }
        }
    }
    return any;
}

template <uint32_t K>
ShadingPoint CompiledScene::shading_point_kernel(const Ray& ray, const Hit& hit, uint32_t* material) const {
    constexpr bool transforms = (K & kernel_feature::transforms) != 0;
    // Only patterned textures read uv (a solid colour is the same everywhere): without them it stays 0.
    constexpr bool uv = (K & kernel_feature::textures) != 0;
    ShadingPoint sp;
    Vec3 n_world;
    if (hit.instance == plane_hit) {
        const PlanePrim& plane = planes[hit.prim];
        *material = plane.material;
        sp.p = plane_surface_point(plane.plane, plane.axis, ray, hit.t, &sp.p_error);
        if constexpr (uv) {
            Vec3 offset = sp.p - plane.plane.point;
            Vec2 coords(dot(offset, plane.tangent), dot(offset, plane.bitangent));
            sp.uv = coords - glm::floor(coords);
        }
        n_world = plane.plane.normal;
    } else {
        const InstancePrim& inst = instances[hit.instance];
        const Blas& blas = blases[inst.blas];
        const Primitive& prim = blas.prims[hit.prim];
        *material = prim.material;
        Vec3 n_object, p_object, e_object(0.0f);
        switch (prim.type) {
            case PrimType::sphere: {
                const Sphere& s = blas.spheres[prim.index];
                p_object = sphere_surface_point(s, transforms ? to_object(inst, ray) : ray, hit.t, &e_object, &n_object);
                // Only image textures read a sphere's uv; the inverse trigonometry is skipped for the others.
                if constexpr (uv)
                    if (textures[materials[prim.material].texture].type == TextureType::image) sp.uv = sphere_uv(n_object);
                break;
            }
            case PrimType::quad: {
                const QuadPrim& q = blas.quads[prim.index];
                p_object = quad_surface_point(q, hit.uv, &e_object);
                if (inst.identity && !q.axis_aligned) {
                    // A point within its error of an edge could lie beyond the plane of a quad that shares
                    // the edge, and a ray spawned there would start outside a closed room of quads: keep it
                    // inside by that error (see the instanced case below).
                    p_object = quad_surface_point(q, inset_from_edges(q, hit.uv, e_object), &e_object);
                }
                n_object = q.normal;
                if constexpr (uv) sp.uv = Vec2(std::min(std::max(hit.uv.x, 0.0f), 1.0f), std::min(std::max(hit.uv.y, 0.0f), 1.0f));
                break;
            }
            case PrimType::box: {
                const Aabb& box = blas.boxes[prim.index];
                p_object = box_surface_point(box, transforms ? to_object(inst, ray) : ray, hit.t, hit.face);
                n_object = box_face_normal(hit.face);
                if constexpr (uv) sp.uv = box_face_uv(box, p_object, hit.face);
                break;
            }
            case PrimType::medium_sphere:
            case PrimType::medium_box:
                // Inside a medium there is no surface: the phase function ignores the normal, and a ray
                // scattered here starts at the point itself (a zero error bound means no offset).
                sp.p = ray.at(hit.t);
                sp.n = Vec3(1.0f, 0.0f, 0.0f);
                sp.front_face = true;
                return sp;
        }
        if (!transforms || inst.identity) {
            sp.p = p_object;
            sp.p_error = e_object;
            n_world = n_object;
        } else {
            sp.p = inst.world_from_object.point(p_object, e_object, &sp.p_error);
            // The next ray's origin goes back through object_from_world, which rounds again.
            sp.p_error += inst.object_from_world.rounding_error_seen_from(sp.p, inst.world_from_object);
            // Near an edge, that rounding could carry the next origin out through the neighbouring face of a
            // box, or a quad that shares the edge, which the offset along this face's normal does not guard.
            // Keep the point inside its face by the error's size in object space, a shift far below a pixel.
            if (prim.type == PrimType::box) {
                Vec3 margin = inst.object_from_world.abs_linear_times(sp.p_error);
                const Aabb& box = blas.boxes[prim.index];
                int axis = hit.face >> 1;
                Vec3 lo = box.lower + margin, hi = box.upper - margin;
                for (int i = 0; i < 3; ++i)
                    if (i != axis && lo[i] < hi[i]) p_object[i] = std::clamp(p_object[i], lo[i], hi[i]);
                sp.p = inst.world_from_object.point(p_object);
            } else if (prim.type == PrimType::quad) {
                const QuadPrim& q = blas.quads[prim.index];
                Vec2 ab = inset_from_edges(q, hit.uv, inst.object_from_world.abs_linear_times(sp.p_error));
                Vec3 unused;
                sp.p = inst.world_from_object.point(quad_surface_point(q, ab, &unused));
            }
            n_world = safe_normalize(inst.world_from_object.normal(n_object));
        }
    }
    sp.front_face = dot(ray.direction, n_world) < 0.0f;
    sp.n = sp.front_face ? n_world : -n_world;
    return sp;
}

ObjectRef CompiledScene::object_of(const Hit& hit) const {
    if (hit.instance == plane_hit) return {planes[hit.prim].group, planes[hit.prim].object, plane_hit};
    const Blas& blas = blases[instances[hit.instance].blas];
    return {blas.group, blas.prim_object[hit.prim], hit.instance};
}

void CompiledScene::set_object_density(uint32_t group, uint32_t object, float density) {
    for (Blas& blas : blases) {
        if (blas.group != group) continue;
        for (size_t i = 0; i < blas.prims.size(); ++i)
            if (blas.prim_object[i] == object && blas.prims[i].density > 0.0f) blas.prims[i].density = density;
    }
}

CompiledScene::Memory CompiledScene::memory() const {
    Memory m;
    m.instances = instances.capacity() * sizeof(InstancePrim);
    m.tlas = tlas.nodes.capacity() * sizeof(WideNode) + tlas_blocks.capacity() * sizeof(ItemBlock);
    for (const Blas& b : blases)
        m.blas += b.bvh_bytes() + b.prims.capacity() * sizeof(Primitive) + b.prim_object.capacity() * sizeof(uint32_t) +
                  b.spheres.capacity() * sizeof(Sphere) + b.quads.capacity() * sizeof(QuadPrim) + b.boxes.capacity() * sizeof(Aabb);
    for (const Image& i : images) m.textures += i.texels.capacity() * sizeof(Color);
    for (const PerlinTable& p : perlin_tables) m.textures += sizeof(p);
    m.lights = lights.size() * sizeof(Light);
    return m;
}

size_t CompiledScene::primitive_count() const {
    size_t n = planes.size();
    for (const InstancePrim& inst : instances) n += blases[inst.blas].prims.size();
    return n;
}

Aabb primitive_bounds(const Blas& blas, const Primitive& prim, float time0, float time1) {
    switch (prim.type) {
        case PrimType::sphere:
        case PrimType::medium_sphere: return sphere_bounds(blas.spheres[prim.index], time0, time1).padded(0.0f);
        case PrimType::quad: {
            const QuadPrim& q = blas.quads[prim.index];
            return quad_bounds(Quad{q.q, q.u, q.v});
        }
        case PrimType::box:
        case PrimType::medium_box: return blas.boxes[prim.index].padded(0.0f);
    }
    return {};
}

// ---------------------------------------------------------------------------------------------------------
// Compilation

namespace {

bool finite(Vec3 v) { return is_finite(v); }
bool finite(DVec3 v) { return is_finite(v); }
bool finite(float f) { return std::isfinite(f); }
bool finite(double f) { return std::isfinite(f); }

/// Axis-aligned bounds in double precision, for choosing render and group origins.
struct DBounds {
    DVec3 lower{infinity}, upper{-infinity};
    bool empty() const { return lower.x > upper.x; }
    void expand(DVec3 p) {
        lower = glm::min(lower, p);
        upper = glm::max(upper, p);
    }
};

/// Where coordinates of what `b` bounds are best measured from: 0 when it lies within 16 of its own sizes
/// of the world origin (measuring from there loses at most 4 of float's 24 bits), else its centre rounded
/// to a multiple of the smallest power of two at least as large as its extent, so that coordinates measured
/// from it keep their precision however far away it lies, and round numbers stay exact.
DVec3 working_origin(const DBounds& b) {
    if (b.empty()) return DVec3(0.0);
    DVec3 extent = b.upper - b.lower;
    double size = std::fmax(extent.x, std::fmax(extent.y, extent.z));
    DVec3 centre = 0.5 * (b.lower + b.upper);
    double distance = std::fmax(std::fabs(centre.x), std::fmax(std::fabs(centre.y), std::fabs(centre.z)));
    if (distance <= 16.0 * size || !(size > 0.0)) return DVec3(0.0);
    double step = std::exp2(std::ceil(std::log2(size)));
    return glm::round(centre / step) * step;
}

/// The largest coordinate distance from `origin` to the bounds; NaN when a bound is NaN, so that a caller's
/// `!(reach <= limit)` refuses it.
double farthest(const DBounds& b, DVec3 origin) {
    double m = 0.0;
    for (DVec3 p : {b.lower, b.upper})
        for (int k = 0; k < 3; ++k) {
            double d = std::fabs(p[k] - origin[k]);
            if (std::isnan(d)) return d;
            m = std::fmax(m, d);
        }
    return m;
}

double farthest(DVec3 p, DVec3 origin) {
    DBounds b;
    b.expand(p);
    return farthest(b, origin);
}

/// The end of every message refusing a far coordinate: how far, and the limit.
std::string beyond_limit(const std::string& lies, double reach) {
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, " %s %.3g from the %s centre; at most %.0e is supported (single precision)",
                  lies.c_str(), reach, lies == "reach" ? "group's" : "scene's", max_coordinate);
    return buffer;
}

/// The bounds in a group's own space of one object's shape (planes have none).
void expand_bounds(DBounds& b, const Shape& shape) {
    std::visit(
        [&](const auto& sh) {
            using T = std::decay_t<decltype(sh)>;
            if constexpr (std::is_same_v<T, SphereShape>) {
                DVec3 r(std::fabs(sh.radius));
                b.expand(sh.center - r);
                b.expand(sh.center + r);
                if (sh.center1) {
                    b.expand(*sh.center1 - r);
                    b.expand(*sh.center1 + r);
                }
            } else if constexpr (std::is_same_v<T, QuadShape>) {
                DVec3 u(sh.u), v(sh.v);
                for (DVec3 p : {sh.q, sh.q + u, sh.q + v, sh.q + u + v}) b.expand(p);
            } else if constexpr (std::is_same_v<T, BoxShape>) {
                b.expand(sh.min);
                b.expand(sh.max);
            }
        },
        shape);
}

class Compiler {
public:
    Compiler(const Scene& scene, const CompileOptions& options) : m_scene(scene), m_options(options) {}

    Result<CompiledScene> run() {
        const Scene& s = m_scene;
        if (s.groups.empty()) return Error{"scene has no root group"};
        if (!check_camera()) return Error{m_error};
        m_time0 = std::fmin(0.0f, s.camera.shutter_open);
        m_time1 = std::fmax(1.0f, s.camera.shutter_close);
        m_out.time0 = m_time0;
        m_out.time1 = m_time1;
        if (!compile_textures() || !compile_materials()) return Error{m_error};
        m_out.background = s.background;
        if (s.background.kind == Background::Kind::solid && !(finite(s.background.color) && min_component(s.background.color) >= 0.0f))
            return Error{"background: colour must be finite and non-negative"};
        if (!check_expansion()) return Error{m_error};
        m_visiting.assign(s.groups.size(), false);
        if (!collect(0, DTransform{}, 0)) return Error{m_error};
        if (!place_everything()) return Error{m_error};

        std::vector<Aabb> instance_bounds;
        for (const InstancePrim& inst : m_out.instances) {
            Aabb ob = m_out.blases[inst.blas].bvh.bounds;
            Aabb wb;
            for (int c = 0; c < 8; ++c) {
                Vec3 corner((c & 1) ? ob.upper.x : ob.lower.x, (c & 2) ? ob.upper.y : ob.lower.y,
                            (c & 4) ? ob.upper.z : ob.lower.z);
                wb.expand(inst.world_from_object.point(corner));
            }
            instance_bounds.push_back(inst.identity ? ob : wb.padded(0.0f));
            m_out.features.transformed_instances |= !inst.identity;
        }
        std::vector<uint8_t> kinds(instance_bounds.size(), leaf_items);
        // One instance per leaf when any is transformed: carrying a ray into an instance costs far more than
        // the box test that can spare it. Identity instances cost nothing to enter and share leaves.
        uint32_t tlas_leaf_items = m_out.features.transformed_instances ? 1u : static_cast<uint32_t>(simd_width);
        m_out.tlas = build_wide_bvh(instance_bounds, kinds, [&](uint8_t, std::span<const uint32_t> items) {
            m_out.tlas_blocks.push_back(ItemBlock::of(items));
            return static_cast<uint32_t>(m_out.tlas_blocks.size() - 1);
        }, tlas_leaf_items);
        collect_oriented_boxes();
        find_isolated_media(instance_bounds);
        m_out.features.planes = !m_out.planes.empty();
        m_out.refresh_material_features();
        return std::move(m_out);
    }

private:
    /// CompiledScene::isolated_media: every medium of an identity instance, static and not filling, whose
    /// region padded by a thousandth of its size meets no primitive's bounds (over the shutter) but those of
    /// a few spheres of its own instance. `instance_bounds` are the TLAS's (world space, filling media left
    /// out). The first max_candidates media are examined, each against every primitive, so that compiling
    /// stays linear in the primitives.
    void find_isolated_media(const std::vector<Aabb>& instance_bounds) {
        // Two spheres of the same centre, motion and radius: the same surface at every time.
        auto same_sphere = [](const Sphere& a, const Sphere& b) {
            return a.center == b.center && a.motion == b.motion && a.radius == b.radius;
        };
        constexpr size_t max_candidates = 8, max_neighbours = 4;
        size_t candidates = 0;
        for (uint32_t i = 0; i < m_out.instances.size(); ++i) {
            if (!m_out.instances[i].identity) continue;
            const Blas& blas = m_out.blases[m_out.instances[i].blas];
            auto filling = [](const Blas& b, uint32_t p) { return std::find(b.filling.begin(), b.filling.end(), p) != b.filling.end(); };
            for (uint32_t p = 0; p < blas.prims.size() && candidates < max_candidates; ++p) {
                const Primitive& prim = blas.prims[p];
                if ((prim.type != PrimType::medium_sphere && prim.type != PrimType::medium_box) || filling(blas, p)) continue;
                ++candidates;
                const bool sphere = prim.type == PrimType::medium_sphere;
                if (sphere && blas.spheres[prim.index].motion != Vec3(0.0f)) continue;
                const Aabb region = primitive_bounds(blas, prim, m_time0, m_time1);
                const float pad = 1e-3f * (max_component(region.extent()) +
                                           max_component(glm::max(glm::abs(region.lower), glm::abs(region.upper))));
                // Whether a primitive with bounds `b` may reach into the padded region.
                auto meets = [&](const Aabb& b) {
                    if (b.empty()) return false;
                    if (!sphere) return !(b.lower.x > region.upper.x + pad || b.upper.x < region.lower.x - pad ||
                                          b.lower.y > region.upper.y + pad || b.upper.y < region.lower.y - pad ||
                                          b.lower.z > region.upper.z + pad || b.upper.z < region.lower.z - pad);
                    const Sphere& s = blas.spheres[prim.index];
                    Vec3 nearest = glm::clamp(s.center, b.lower, b.upper);
                    float reach = std::fabs(s.radius) + pad;
                    return length_squared(nearest - s.center) <= reach * reach;
                };
                std::vector<uint32_t> neighbours;
                bool isolated = true;
                for (uint32_t j = 0; j < m_out.instances.size() && isolated; ++j) {
                    if (!meets(instance_bounds[j])) continue;
                    if (j != i) {
                        // Another group: isolated only if none of its primitives comes near, which for a
                        // transformed one its bounds already fail to show.
                        const Blas& other = m_out.blases[m_out.instances[j].blas];
                        isolated = m_out.instances[j].identity;
                        for (uint32_t q = 0; q < other.prims.size() && isolated; ++q)
                            isolated = filling(other, q) || !meets(primitive_bounds(other, other.prims[q], m_time0, m_time1));
                        continue;
                    }
                    for (uint32_t q = 0; q < blas.prims.size(); ++q) {
                        if (q == p || filling(blas, q) || !meets(primitive_bounds(blas, blas.prims[q], m_time0, m_time1))) continue;
                        if (blas.prims[q].type != PrimType::sphere || neighbours.size() == max_neighbours) {
                            isolated = false;
                            break;
                        }
                        neighbours.push_back(q);
                    }
                }
                // Two spheres alike would tie at every distance, which the BVH's order breaks: not listed.
                for (size_t a = 0; a < neighbours.size() && isolated; ++a)
                    for (size_t b = a + 1; b < neighbours.size() && isolated; ++b) {
                        isolated = !same_sphere(blas.spheres[blas.prims[neighbours[a]].index],
                                                blas.spheres[blas.prims[neighbours[b]].index]);
                    }
                if (!isolated) continue;
                // A sphere of the medium's own shape (its glass) is met where the medium's roots say.
                uint32_t shell = IsolatedMedium::no_shell;
                for (size_t k = 0; k < neighbours.size() && sphere; ++k) {
                    if (same_sphere(blas.spheres[blas.prims[neighbours[k]].index], blas.spheres[prim.index])) {
                        shell = neighbours[k];
                        neighbours.erase(neighbours.begin() + static_cast<std::ptrdiff_t>(k));
                        break;
                    }
                }
                m_out.isolated_media.push_back({i, p, static_cast<uint32_t>(m_out.isolated_neighbours.size()),
                                                static_cast<uint32_t>(neighbours.size()), shell});
                m_out.isolated_neighbours.insert(m_out.isolated_neighbours.end(), neighbours.begin(), neighbours.end());
            }
        }
    }

    /// CompiledScene::oriented_boxes, when the instances allow it.
    void collect_oriented_boxes() {
        const auto& instances = m_out.instances;
        if (instances.size() < 2 || instances.size() > static_cast<size_t>(simd_width) + 1) return;
        int identities = 0;
        for (uint32_t i = 0; i < instances.size(); ++i) {
            const InstancePrim& inst = instances[i];
            const Blas& blas = m_out.blases[inst.blas];
            if (inst.identity) {
                ++identities;
                m_out.box_scene_root = i;
            } else if (blas.prims.size() != 1 || blas.prims[0].type != PrimType::box) {
                return;
            }
        }
        if (identities != 1) return;
        OrientedBoxBlock block = OrientedBoxBlock::make_empty();
        for (uint32_t i = 0; i < instances.size(); ++i) {
            const InstancePrim& inst = instances[i];
            if (inst.identity) continue;
            const Blas& blas = m_out.blases[inst.blas];
            block.set(block.count++, inst.object_from_world, blas.boxes[blas.prims[0].index], i, 0);
        }
        m_out.oriented_boxes = block;
        collect_packet_quads();
    }

    /// CompiledScene::packet_quads, for a box scene whose room is one block of axis-aligned quads.
    void collect_packet_quads() {
        const Blas& room = m_out.blases[m_out.instances[m_out.box_scene_root].blas];
        if (!m_out.planes.empty() || !m_out.filling_media.empty()) return;  // rays would meet more than the block
        int count = 0;
        if (room.bvh.root.kind == leaf_quads) {
            const QuadBlock& block = room.quad_blocks[room.bvh.root.index];
            if (!block.axis_aligned) return;
            for (int lane = 0; lane < simd_width; ++lane)
                if (block.prim[lane] != ~0u) {
                    PacketQuad q = PacketQuad::of(block, lane);
                    // The packet test is compiled per order of the three axes (intersect_packet_quad).
                    if (q.axis == q.a_axis || q.axis == q.b_axis || q.a_axis == q.b_axis) return;
                    m_out.packet_quads[count++] = q;
                }
        } else if (room.bvh.root.kind != wide_empty) {
            return;
        }
        m_out.packet_quad_count = count;
    }

    bool fail(std::string message) {
        m_error = std::move(message);
        return false;
    }

    /// What the description expands to, counted per group (each once, saturating) before any placement is
    /// made: instances, planes after instancing, and the objects stored. Refuses, naming the first group
    /// beyond a limit, anything beyond m_options.limits; also cycles and nesting beyond 32 levels.
    bool check_expansion() {
        const Scene& s = m_scene;
        const ResourceLimits& lim = m_options.limits;
        struct Count {
            uint64_t instances = 0, planes = 0;
        };
        enum : uint8_t { unseen, visiting, done };
        std::vector<uint8_t> state(s.groups.size(), unseen);
        std::vector<Count> count(s.groups.size());
        auto add = [](uint64_t a, uint64_t b) { return std::min(uint64_t{1} << 62, a + b); };
        uint64_t stored = 0;
        std::function<bool(uint32_t, int)> visit = [&](uint32_t g, int depth) -> bool {
            const Group& group = s.groups[g];
            std::string where = "group '" + group.name + "'";
            if (state[g] == visiting) return fail(where + " instances itself");
            if (state[g] == done) return true;
            if (depth > 32) return fail(where + ": instances nest deeper than 32 levels");
            state[g] = visiting;
            Count c;
            uint64_t planes_here = 0;
            for (const Object& o : group.objects) planes_here += std::holds_alternative<PlaneShape>(o.shape);
            c.planes = planes_here;
            c.instances = group.objects.empty() ? 0 : 1;
            stored += group.objects.size() - planes_here;
            for (size_t i = 0; i < group.instances.size(); ++i) {
                uint32_t child = group.instances[i].group;
                if (child >= s.groups.size()) return fail(where + " instance " + std::to_string(i) + ": group index out of range");
                if (!visit(child, depth + 1)) return false;
                c.instances = add(c.instances, count[child].instances);
                c.planes = add(c.planes, count[child].planes);
            }
            if (c.instances > lim.max_instances)
                return fail(where + " expands to " + with_thousands(c.instances) + " instances; at most " +
                            with_thousands(lim.max_instances) + " are allowed, see --max-instances");
            if (c.planes > lim.max_planes)
                return fail(where + " expands to " + with_thousands(c.planes) + " planes; at most " + with_thousands(lim.max_planes) +
                            " are allowed (every ray tests each plane), see --max-planes");
            if (stored > lim.max_primitives)
                return fail(where + " brings the objects stored to " + with_thousands(stored) + "; at most " +
                            with_thousands(lim.max_primitives) + " are allowed, see --max-primitives");
            count[g] = c;
            state[g] = done;
            return true;
        };
        return visit(0, 0);
    }

    bool check_camera() {
        const CameraDesc& c = m_scene.camera;
        if (!finite(c.look_from) || !finite(c.look_at) || !finite(c.up)) return fail("camera: positions must be finite");
        DVec3 view = c.look_from - c.look_at;
        if (glm::dot(view, view) == 0.0) return fail("camera: look_from equals look_at");
        DVec3 side = glm::cross(DVec3(c.up), view);
        if (glm::dot(side, side) == 0.0)
            return fail("camera: up is parallel to the viewing direction");
        if (!(c.vfov > 0.0f && c.vfov < 180.0f)) return fail("camera: vfov must be in (0, 180) degrees");
        if (!(c.defocus_angle >= 0.0f && c.defocus_angle < 180.0f))
            return fail("camera: defocus_angle must be in [0, 180) degrees");
        if (!(c.focus_distance > 0.0f && finite(c.focus_distance))) return fail("camera: focus_distance must be positive");
        if (!(finite(c.shutter_open) && finite(c.shutter_close) && c.shutter_close >= c.shutter_open))
            return fail("camera: shutter times must be finite with close >= open");
        return true;
    }

    bool compile_textures() {
        std::map<std::string, uint32_t> image_of_path;
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> table_of_stream;
        for (size_t i = 0; i < m_scene.textures.size(); ++i) {
            const TextureDesc& desc = m_scene.textures[i];
            Texture t = desc.params;
            std::string where = "texture " + std::to_string(i) + (desc.name.empty() ? "" : " '" + desc.name + "'");
            switch (t.type) {
                case TextureType::solid:
                    if (!finite(t.color)) return fail(where + ": colour must be finite");
                    break;
                case TextureType::checker:
                    if (!(t.scale > 0.0f && finite(t.scale))) return fail(where + ": checker scale must be positive");
                    if (!(desc.frame_scale > 0.0f && finite(desc.frame_scale)) || !finite(desc.frame_origin))
                        return fail(where + ": frame_scale must be positive and frame_origin finite");
                    if (!finite(t.even) || !finite(t.odd)) return fail(where + ": checker colours must be finite");
                    break;
                case TextureType::image: {
                    auto it = image_of_path.find(desc.image_path);
                    if (it == image_of_path.end()) {
                        bool refused = false;
                        Result<Image> image = load_image(desc.image_path, m_options.limits.max_texture_pixels, &refused);
                        if (!image && refused) return fail(where + ": " + image.error());
                        if (!image) {
                            m_out.warnings.push_back(where + ": " + image.error() + "; using a magenta checker instead");
                            m_out.images.push_back(make_missing_texture_image());
                        } else {
                            m_out.images.push_back(std::move(image).value());
                        }
                        it = image_of_path.emplace(desc.image_path, static_cast<uint32_t>(m_out.images.size() - 1)).first;
                    }
                    t.image = it->second;
                    m_out.features.image_textures = true;
                    break;
                }
                case TextureType::noise: {
                    if (!(t.scale > 0.0f && finite(t.scale))) return fail(where + ": noise scale must be positive");
                    if (!(desc.frame_scale > 0.0f && finite(desc.frame_scale)) || !finite(desc.frame_origin))
                        return fail(where + ": frame_scale must be positive and frame_origin finite");
                    auto key = std::make_pair(desc.noise_seed, desc.noise_skip);
                    auto it = table_of_stream.find(key);
                    if (it == table_of_stream.end()) {
                        GlibcRandom random(desc.noise_seed);
                        for (uint32_t k = 0; k < desc.noise_skip; ++k) random.next();
                        m_out.perlin_tables.push_back(make_perlin_table(random));
                        it = table_of_stream.emplace(key, static_cast<uint32_t>(m_out.perlin_tables.size() - 1)).first;
                    }
                    t.perlin = it->second;
                    m_out.features.noise_textures = true;
                    break;
                }
            }
            m_out.textures.push_back(t);
        }
        return true;
    }

    bool compile_materials() {
        for (size_t i = 0; i < m_scene.materials.size(); ++i) {
            const Material& m = m_scene.materials[i].params;
            const std::string& name = m_scene.materials[i].name;
            std::string where = "material " + std::to_string(i) + (name.empty() ? "" : " '" + name + "'");
            if (m.texture >= m_scene.textures.size()) return fail(where + ": texture index " + std::to_string(m.texture) + " out of range");
            if (m.type == MaterialType::metal && !(m.fuzz >= 0.0f && finite(m.fuzz))) return fail(where + ": fuzz must be >= 0");
            if (m.type == MaterialType::dielectric && !(m.eta > 0.0f && finite(m.eta)))
                return fail(where + ": refractive index must be positive");
            if (m.type == MaterialType::diffuse_light) m_out.features.emission = true;
            m_out.materials.push_back(m);
        }
        return true;
    }

    bool check_object(const Object& object, const std::string& where) {
        if (object.material >= m_scene.materials.size())
            return fail(where + ": material index " + std::to_string(object.material) + " out of range");
        if (!(object.density >= 0.0f && finite(object.density))) return fail(where + ": density must be finite and >= 0");
        bool medium = object.density > 0.0f;
        return std::visit(
            [&](const auto& shape) -> bool {
                using T = std::decay_t<decltype(shape)>;
                if constexpr (std::is_same_v<T, SphereShape>) {
                    if (!finite(shape.center) || (shape.center1 && !finite(*shape.center1)))
                        return fail(where + ": sphere centre must be finite");
                    if (!(shape.radius > 0.0f && finite(shape.radius))) return fail(where + ": sphere radius must be positive");
                } else if constexpr (std::is_same_v<T, QuadShape>) {
                    if (!finite(shape.q) || !finite(shape.u) || !finite(shape.v)) return fail(where + ": quad vectors must be finite");
                    if (length_squared(cross(shape.u, shape.v)) == 0.0f) return fail(where + ": quad is degenerate (u parallel to v)");
                    if (medium) return fail(where + ": a medium needs a closed convex boundary (sphere or box), not a quad");
                } else if constexpr (std::is_same_v<T, BoxShape>) {
                    if (!finite(shape.min) || !finite(shape.max)) return fail(where + ": box corners must be finite");
                    if (!(shape.max.x > shape.min.x && shape.max.y > shape.min.y && shape.max.z > shape.min.z))
                        return fail(where + ": box max must exceed min on every axis");
                } else {
                    if (!finite(shape.point) || !finite(shape.normal) || length_squared(shape.normal) == 0.0f)
                        return fail(where + ": plane needs a finite point and a non-zero normal");
                    if (medium) return fail(where + ": a medium needs a closed convex boundary (sphere or box), not a plane");
                }
                return true;
            },
            object.shape);
    }

    void add_prim(Blas& blas, PrimType type, uint32_t index, const Object& object) {
        blas.prims.push_back({type, object.material, index, object.density});
    }

    /// Validates one group's objects (once per group) and its instances, and records where it is placed;
    /// recurses into the instances.
    bool collect(uint32_t group_index, const DTransform& world_from_group, int depth) {
        const Group& group = m_scene.groups[group_index];
        std::string group_where = "group '" + group.name + "'";
        if (m_visiting[group_index]) return fail(group_where + " instances itself");
        if (depth > 32) return fail(group_where + ": instances nest deeper than 32 levels");
        m_visiting[group_index] = true;
        if (m_group_info.empty()) m_group_info.resize(m_scene.groups.size());
        GroupInfo& info = m_group_info[group_index];
        if (!info.checked) {
            if (group.objects.size() >= wide_index_limit)
                return fail(group_where + ": " + std::to_string(group.objects.size()) + " objects; at most " +
                            std::to_string(wide_index_limit - 1) + " fit one group's BVH");
            for (size_t i = 0; i < group.objects.size(); ++i) {
                const Object& object = group.objects[i];
                if (!check_object(object, group_where + " object " + std::to_string(i))) return false;
                if (std::holds_alternative<PlaneShape>(object.shape)) {
                    info.has_planes = true;
                } else {
                    info.has_bounded = true;
                    expand_bounds(info.bounds, object.shape);
                }
                if (object.density > 0.0f) m_out.features.media = true;
            }
            info.origin = m_options.recentre ? working_origin(info.bounds) : DVec3(0.0);
            if (info.has_bounded) {
                double reach = farthest(info.bounds, info.origin);
                if (!(reach <= max_coordinate))
                    return fail(group_where + ": its objects" + beyond_limit("reach", reach));
            }
            // Boxes are kept in float relative to the group's origin: one too thin to survive that rounding is
            // refused rather than rendered as something else.
            for (size_t i = 0; i < group.objects.size(); ++i)
                if (const auto* b = std::get_if<BoxShape>(&group.objects[i].shape)) {
                    Vec3 lo = to_float(b->min - info.origin), hi = to_float(b->max - info.origin);
                    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z))
                        return fail(group_where + " object " + std::to_string(i) +
                                    ": box is too thin to be represented in single precision where it is");
                }
            info.checked = true;
        }
        if (info.has_bounded || info.has_planes) m_placements.push_back({group_index, world_from_group});

        for (size_t i = 0; i < group.instances.size(); ++i) {
            const Instance& instance = group.instances[i];
            if (instance.group >= m_scene.groups.size())
                return fail(group_where + " instance " + std::to_string(i) + ": group index out of range");
            for (const TransformStep& step : instance.transform) {
                bool ok = finite(step.vector) && finite(step.degrees);
                if (step.kind == TransformStep::Kind::rotate) ok = ok && length(step.vector) > 0.0;
                if (step.kind == TransformStep::Kind::scale) ok = ok && step.vector.x != 0.0 && step.vector.y != 0.0 && step.vector.z != 0.0;
                if (!ok) return fail(group_where + " instance " + std::to_string(i) + ": transform step is not finite or is singular");
            }
            DTransform child = then(make_transform(instance.transform), world_from_group);
            if (!collect(instance.group, child, depth + 1)) return false;
        }
        m_visiting[group_index] = false;
        return true;
    }

    /// Chooses the render origin from the world bounds of every placement, then builds each group's BLAS
    /// (once, around the group's own origin), its instances in render space and the planes.
    bool place_everything() {
        DBounds world;
        for (const Placement& pl : m_placements) {
            const GroupInfo& info = m_group_info[pl.group];
            if (info.has_bounded)
                for (int c = 0; c < 8; ++c) {
                    DVec3 corner((c & 1) ? info.bounds.upper.x : info.bounds.lower.x,
                                 (c & 2) ? info.bounds.upper.y : info.bounds.lower.y,
                                 (c & 4) ? info.bounds.upper.z : info.bounds.lower.z);
                    world.expand(pl.world_from_group.point(corner));
                }
        }
        // Planes are unbounded and take no part: a scene of planes alone renders about the world origin.
        m_out.render_origin = m_options.recentre ? working_origin(world) : DVec3(0.0);
        if (!world.empty()) {
            double reach = farthest(world, m_out.render_origin);
            if (!(reach <= max_coordinate))
                return fail("scene: instances" + beyond_limit("place objects", reach));
        }
        if (double reach = farthest(m_scene.camera.look_from, m_out.render_origin); !(reach <= max_coordinate))
            return fail("camera: look_from" + beyond_limit("lies", reach));
        for (Texture& t : m_out.textures) {
            size_t i = static_cast<size_t>(&t - m_out.textures.data());
            const TextureDesc& desc = m_scene.textures[i];
            t.frame_offset = to_float(m_out.render_origin - desc.frame_origin);
            t.inv_frame_scale = 1.0f / desc.frame_scale;
        }

        std::vector<int> blas_of_group(m_scene.groups.size(), -1);
        const DTransform render_from_world = DTransform::translate(-m_out.render_origin);
        auto render_from_object = [&](const Placement& pl) {
            return then(DTransform::translate(m_group_info[pl.group].origin), then(pl.world_from_group, render_from_world));
        };
        // Whether every placement of a group is the identity in render space: only then may its BLAS leave
        // filling media to the scene (FillingMedium), which tests them with the ray in render space.
        std::vector<char> placed_as_is(m_scene.groups.size(), 1);
        for (const Placement& pl : m_placements)
            if (!render_from_object(pl).to_float().is_identity()) placed_as_is[pl.group] = 0;
        for (const Placement& pl : m_placements) {
            const GroupInfo& info = m_group_info[pl.group];
            const Group& group = m_scene.groups[pl.group];
            DTransform render_from_group = then(pl.world_from_group, render_from_world);
            for (size_t i = 0; i < group.objects.size(); ++i) {
                const auto* plane = std::get_if<PlaneShape>(&group.objects[i].shape);
                if (!plane) continue;
                PlanePrim p;
                DVec3 point = render_from_group.point(plane->point);
                if (double reach = farthest(point, DVec3(0.0)); !(reach <= max_coordinate))
                    return fail("group '" + group.name + "' object " + std::to_string(i) + ": plane point" +
                                beyond_limit("lies", reach));
                p.plane.point = to_float(point);
                p.plane.normal = to_float(glm::normalize(render_from_group.normal(DVec3(plane->normal))));
                p.axis = plane_axis(p.plane);
                Frame frame = Frame::from_normal(p.plane.normal);
                p.tangent = frame.s;
                p.bitangent = frame.t;
                p.material = group.objects[i].material;
                p.group = pl.group;
                p.object = static_cast<uint32_t>(i);
                m_out.planes.push_back(p);
            }
            if (!info.has_bounded) continue;
            if (blas_of_group[pl.group] < 0) {
                blas_of_group[pl.group] = static_cast<int>(m_out.blases.size());
                m_out.blases.push_back(build_blas(pl.group, info.origin, m_options.filling_media && placed_as_is[pl.group]));
            }
            DTransform object_to_render = render_from_object(pl);
            InstancePrim inst;
            inst.world_from_object = object_to_render.to_float();
            inst.object_from_world = object_to_render.inverse().to_float();
            inst.blas = static_cast<uint32_t>(blas_of_group[pl.group]);
            inst.identity = inst.world_from_object.is_identity();
            const auto inst_index = static_cast<uint32_t>(m_out.instances.size());
            for (uint32_t prim : m_out.blases[inst.blas].filling)
                m_out.filling_media.push_back({inst_index, prim, mix64(medium_identity(inst_index, prim))});
            m_out.instances.push_back(inst);
        }
        return true;
    }

    /// One group's bounded objects as primitives in float coordinates relative to `origin`, under a BVH; with
    /// `may_leave_filling`, media that fill the group stay out of it (Blas::filling).
    Blas build_blas(uint32_t group_index, DVec3 origin, bool may_leave_filling) {
        const Group& group = m_scene.groups[group_index];
        Blas blas;
        blas.group = group_index;
        auto local = [&](DVec3 p) { return to_float(p - origin); };
        for (uint32_t object_index = 0; object_index < group.objects.size(); ++object_index) {
            const Object& object = group.objects[object_index];
            bool medium = object.density > 0.0f;
            if (const auto* s = std::get_if<SphereShape>(&object.shape)) {
                Vec3 c = local(s->center);
                Sphere sphere{c, s->center1 ? to_float(*s->center1 - s->center) : Vec3(0.0f), s->radius};
                if (sphere.motion != Vec3(0.0f)) m_out.features.motion = true;
                add_prim(blas, medium ? PrimType::medium_sphere : PrimType::sphere,
                         static_cast<uint32_t>(blas.spheres.size()), object);
                blas.spheres.push_back(sphere);
            } else if (const auto* q = std::get_if<QuadShape>(&object.shape)) {
                add_prim(blas, PrimType::quad, static_cast<uint32_t>(blas.quads.size()), object);
                blas.quads.push_back(QuadPrim::make(Quad{local(q->q), q->u, q->v}));
            } else if (const auto* b = std::get_if<BoxShape>(&object.shape)) {
                add_prim(blas, medium ? PrimType::medium_box : PrimType::box, static_cast<uint32_t>(blas.boxes.size()),
                         object);
                blas.boxes.push_back(Aabb{local(b->min), local(b->max)});
            }
            blas.prim_object.resize(blas.prims.size(), object_index);
        }
        std::vector<Aabb> bounds;
        bounds.reserve(blas.prims.size());
        std::vector<uint8_t> kinds;
        kinds.reserve(blas.prims.size());
        for (const Primitive& prim : blas.prims) {
            bounds.push_back(primitive_bounds(blas, prim, m_time0, m_time1));
            // A medium whose optical depth along its box's diagonal is 2 or more scatters most rays that
            // cross it: it is dense, tested as soon as met.
            const bool dense = prim.density * length(bounds.back().extent()) >= 2.0f;
            kinds.push_back(prim.type == PrimType::sphere ? leaf_spheres
                            : prim.type == PrimType::quad ? leaf_quads
                            : prim.type == PrimType::box  ? leaf_boxes
                            : dense                       ? leaf_dense_media
                                                          : leaf_items);
        }
        if (may_leave_filling) leave_filling_media(blas, bounds);
        // Media one per leaf: a medium's test hashes the ray and solves for its boundary, so a small one
        // (the subsurface of final's glass ball) is better culled by its own box than tested beside fog
        // that fills the scene.
        static_assert(leaf_items < 32 && leaf_dense_media < 32);
        blas.bvh = build_wide_bvh(bounds, kinds, [&](uint8_t kind, std::span<const uint32_t> items) {
            return make_leaf_block(blas, kind, items);
        }, simd_width, 1u << leaf_items | 1u << leaf_dense_media);
        blas.spheres_only = !blas.sphere_blocks.empty() && blas.quad_blocks.empty() && blas.box_blocks.empty() &&
                            blas.item_blocks.empty();
        return blas;
    }

    /// Moves to blas.filling the media whose bounds hold those of every other primitive of the BLAS (there
    /// being at least one other), emptying their `bounds` so that the BVH skips them.
    static void leave_filling_media(Blas& blas, std::vector<Aabb>& bounds) {
        const size_t n = bounds.size();
        if (n < 2) return;
        std::vector<Aabb> after(n + 1);  // after[i]: the union of bounds[i..n)
        for (size_t i = n; i-- > 0;) after[i] = merge(after[i + 1], bounds[i]);
        std::vector<uint32_t> filling;
        Aabb before;  // the union of bounds[0..i)
        for (size_t i = 0; i < n; ++i) {
            const PrimType type = blas.prims[i].type;
            if (type == PrimType::medium_sphere || type == PrimType::medium_box) {
                const Aabb others = merge(before, after[i + 1]);
                const Aabb& b = bounds[i];
                if (glm::all(glm::lessThanEqual(b.lower, others.lower)) && glm::all(glm::greaterThanEqual(b.upper, others.upper)))
                    filling.push_back(static_cast<uint32_t>(i));
            }
            before.expand(bounds[i]);
        }
        if (filling.size() == n) filling.pop_back();  // media that all fill each other: one stays for the BVH
        for (uint32_t i : filling) bounds[i] = Aabb{};
        blas.filling = std::move(filling);
    }

    static uint32_t make_leaf_block(Blas& blas, uint8_t kind, std::span<const uint32_t> items) {
        switch (kind) {
            case leaf_spheres: {
                SphereBlock block = SphereBlock::make_empty();
                for (size_t i = 0; i < items.size(); ++i) block.set(int(i), blas.spheres[blas.prims[items[i]].index], items[i]);
                blas.sphere_blocks.push_back(block);
                return static_cast<uint32_t>(blas.sphere_blocks.size() - 1);
            }
            case leaf_quads: {
                QuadBlock block = QuadBlock::make_empty();
                for (size_t i = 0; i < items.size(); ++i) block.set(int(i), blas.quads[blas.prims[items[i]].index], items[i]);
                blas.quad_blocks.push_back(block);
                return static_cast<uint32_t>(blas.quad_blocks.size() - 1);
            }
            case leaf_boxes: {
                BoxBlock block = BoxBlock::make_empty();
                for (size_t i = 0; i < items.size(); ++i) block.set(int(i), blas.boxes[blas.prims[items[i]].index], items[i]);
                blas.box_blocks.push_back(block);
                return static_cast<uint32_t>(blas.box_blocks.size() - 1);
            }
            default: {
                blas.item_blocks.push_back(ItemBlock::of(items));
                return static_cast<uint32_t>(blas.item_blocks.size() - 1);
            }
        }
    }

    struct GroupInfo {
        bool checked = false, has_bounded = false, has_planes = false;
        DBounds bounds;  ///< of the bounded objects, in the group's space
        DVec3 origin{0.0};  ///< what its BLAS's coordinates are measured from
    };
    struct Placement {
        uint32_t group;
        DTransform world_from_group;
    };

    const Scene& m_scene;
    CompileOptions m_options;
    CompiledScene m_out;
    std::string m_error;
    std::vector<bool> m_visiting;
    std::vector<GroupInfo> m_group_info;
    std::vector<Placement> m_placements;
    float m_time0 = 0.0f, m_time1 = 1.0f;
};

}  // namespace

Result<CompiledScene> compile_scene(const Scene& scene, const CompileOptions& options) {
    return Compiler(scene, options).run();
}

}  // namespace glint
