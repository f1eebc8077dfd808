#pragma once
// The flat, render-side form of a scene: one BVH (a BLAS) per group of bounded objects, instances of them
// with their transforms under a top-level BVH (the TLAS), and unbounded planes beside it. Built once by
// compile_scene(); immutable while rendering except for the material and texture tables, which an edit may
// change in place without touching geometry.

#include "accel/wide_bvh.h"
#include "geometry/box_block.h"
#include "geometry/oriented_box_block.h"
#include "geometry/plane.h"
#include "geometry/quad_block.h"
#include "geometry/ray_packet.h"
#include "geometry/sphere_block.h"
#include "light/lights.h"
#include "material/material.h"
#include "math/transform.h"
#include "scene/scene.h"
#include "texture/texture.h"
#include "util/result.h"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace glint {

struct EmbreeScene;  // accel/embree_scene.h

enum class PrimType : uint8_t { sphere, quad, box, medium_sphere, medium_box };

struct Primitive {
    PrimType type = PrimType::sphere;
    uint32_t material = 0;
    uint32_t index = 0;  ///< into the BLAS's spheres, quads or boxes, by type (a box is one primitive)
    float density = 0.0f;  ///< media: extinction per world unit of length
};

/// Leaf kinds of a BLAS's wide BVH: surface spheres, quads and boxes in blocks tested a register at a time,
/// media as primitive indices tested one by one: thin ones (leaf_items) once the surfaces have shortened
/// the ray, dense ones (leaf_dense_media) as soon as they are met. The TLAS's leaves are blocks of instance
/// indices.
inline constexpr uint8_t leaf_spheres = wide_first_leaf_kind;
inline constexpr uint8_t leaf_quads = wide_first_leaf_kind + 1;
inline constexpr uint8_t leaf_items = wide_first_leaf_kind + 2;
inline constexpr uint8_t leaf_boxes = wide_first_leaf_kind + 3;
inline constexpr uint8_t leaf_dense_media = wide_first_leaf_kind + 4;

/// The primitives of one group in the group's own (object) space, under their BVH.
struct Blas {
    uint32_t group = 0;  ///< the description group it was built from
    std::vector<Primitive> prims;
    std::vector<uint32_t> prim_object;  ///< per primitive: index of its object in the group
    std::vector<Sphere> spheres;
    std::vector<QuadPrim> quads;
    std::vector<Aabb> boxes;
    WideBvh bvh;
    HugePageVector<SphereBlock> sphere_blocks;  ///< leaves of kind leaf_spheres
    HugePageVector<QuadBlock> quad_blocks;  ///< leaves of kind leaf_quads
    HugePageVector<BoxBlock> box_blocks;  ///< leaves of kind leaf_boxes
    HugePageVector<ItemBlock> item_blocks;  ///< leaves of kind leaf_items and leaf_dense_media: indices into prims
    /// Media kept out of the BVH because they fill the group (CompiledScene::filling_media): indices into prims.
    std::vector<uint32_t> filling;
    /// Whether every leaf of the BVH is a sphere block (BlasLeafTest's `spheres_only`).
    bool spheres_only = false;
    /// Bytes of the BVH and its leaf blocks.
    size_t bvh_bytes() const {
        return bvh.nodes.size() * sizeof(WideNode) + sphere_blocks.size() * sizeof(SphereBlock) +
               quad_blocks.size() * sizeof(QuadBlock) + box_blocks.size() * sizeof(BoxBlock) +
               item_blocks.size() * sizeof(ItemBlock);
    }
};

struct InstancePrim {
    Transform world_from_object;
    Transform object_from_world;
    uint32_t blas = 0;
    bool identity = true;
};

/// A medium that a ray scattered inside it can leave without the BVH: a static one of an identity instance
/// whose region (its sphere or box), padded by a thousandth of its size, meets no primitive but a few spheres
/// of the same instance (its shell, a sphere of its own shape: final's glass ball around its subsurface; and
/// those listed in CompiledScene::isolated_neighbours), filling media aside. A ray that starts inside it
/// meets anything else only past its exit, so a query whose nearest hit among the medium and those spheres
/// lies before that exit is done (intersect_scene's shortcut, for rays with a StartMedium).
struct IsolatedMedium {
    static constexpr uint32_t no_shell = ~0u;
    uint32_t instance = 0, prim = 0;
    uint32_t first = 0, count = 0;  ///< its spheres in CompiledScene::isolated_neighbours, but its shell
    uint32_t shell = no_shell;  ///< the sphere of the medium's own shape, if one: its glass
};

/// A medium of an identity instance whose bounds hold every other primitive of its group (final's fog):
/// nearly every ray that enters the group's box meets it, and the BVH would make its box the group's. It is
/// left out of the BLAS's BVH, so that the group's box, and the TLAS's, are those of the surfaces, and every
/// query tests it after the BVHs (as the deferred media), as it tests planes before them.
struct FillingMedium {
    uint32_t instance = 0;  ///< an identity instance
    uint32_t prim = 0;  ///< index into that instance's BLAS prims
    uint64_t mixed_identity = 0;  ///< mix64 of its identity, the half of its random number's hash every ray shares
};

struct PlanePrim {
    Plane plane;  ///< render space, unit normal
    int axis = -1;  ///< the axis the normal lies along, or -1 (plane_axis)
    Vec3 tangent, bitangent;  ///< unit, spanning the plane; texture uv are coordinates along them
    uint32_t material = 0;
    uint32_t group = 0, object = 0;  ///< where it comes from in the description
};


/// The parts of the path kernel that a scene may need. A kernel compiled without one leaves its code out
/// entirely; the generic kernel (`all`) runs every part for every ray and hit, whatever the scene holds:
/// spheres moved to the ray's time, rays carried into every transformed instance, leaves checked for media,
/// every material's texture evaluated and its emission added. On a scene without a feature the two give the
/// same bits (a static sphere moved by time * 0, an emission of 0 added), which tests check.
namespace kernel_feature {
inline constexpr uint32_t motion = 1;  ///< moving spheres
inline constexpr uint32_t media = 2;  ///< constant-density volumes
inline constexpr uint32_t emission = 4;  ///< diffuse lights
inline constexpr uint32_t transforms = 8;  ///< instances placed by a transform other than the identity
inline constexpr uint32_t textures = 16;  ///< a material reads a texture that is not a solid colour
inline constexpr uint32_t all = 31;
inline constexpr uint32_t count = 32;  ///< kernels compiled: one per subset
}  // namespace kernel_feature

/// What a scene uses, so that the core can skip whatever it does not need.
struct SceneFeatures {
    bool motion = false;
    bool media = false;
    bool emission = false;
    bool transformed_instances = false;
    bool planes = false;
    bool image_textures = false;
    bool noise_textures = false;
    bool patterned_materials = false;  ///< a material reads a checker, image or noise texture
    /// The kernel_feature bits this scene needs.
    uint32_t kernel_mask() const {
        return (motion ? kernel_feature::motion : 0) | (media ? kernel_feature::media : 0) |
               (emission ? kernel_feature::emission : 0) | (transformed_instances ? kernel_feature::transforms : 0) |
               (patterned_materials ? kernel_feature::textures : 0);
    }
};

/// What a ray meets at a hit: a planar surface (quad, plane), a closed convex one (sphere, box) or a medium.
enum class SurfaceKind : uint8_t { planar, closed, medium };

/// The minimal record of the closest hit; full shading data is computed once, for it, by shading_point().
struct Hit {
    float t = infinity;
    uint32_t instance = 0;  ///< index into instances, or plane_hit for an unbounded plane
    uint32_t prim = 0;  ///< index into that instance's BLAS prims, or into planes
    Vec2 uv{0.0f};  ///< quads: the (a, b) coordinates of the hit
    uint8_t face = 0;  ///< boxes: the face hit (2 axis + 1 for the upper side)
    SurfaceKind kind = SurfaceKind::closed;

    /// Records a hit field by field. (`*hit = {...}` built the record on the stack in narrow stores and
    /// copied it in two wide loads, each of which waited for the stores it spans to reach the cache: a
    /// failed store-to-load forward on every hit a leaf takes.)
    GLINT_HOT_INLINE void set(float distance, uint32_t instance_index, uint32_t prim_index, Vec2 coords, uint8_t face_hit,
                              SurfaceKind surface) {
        t = distance;
        instance = instance_index;
        prim = prim_index;
        uv = coords;
        face = face_hit;
        kind = surface;
    }
};
inline constexpr uint32_t plane_hit = ~0u;
/// An instance index no hit has: "no primitive".
inline constexpr uint32_t no_hit_instance = ~0u - 1;

/// The medium a ray starts in, when it leaves a scattering event inside one: that medium hit's instance and
/// primitive (a surface's or the camera's ray starts in none: no_hit_instance). Where it is an isolated
/// medium (IsolatedMedium), a closest-hit query tests it first, and not again where the traversal meets it
/// (a medium's test decides the same whenever it is made: see intersect_medium), then its spheres, and
/// skips the BVH when their nearest hit lies before the medium's exit.
struct StartMedium {
    uint32_t instance = no_hit_instance;
    uint32_t prim = 0;
    bool any() const { return instance != no_hit_instance; }
};

/// Which object of the description a hit belongs to, and in which placement of its group.
struct ObjectRef {
    uint32_t group = 0;
    uint32_t object = 0;
    uint32_t instance = 0;  ///< index into CompiledScene::instances, or plane_hit for planes
    bool operator==(const ObjectRef&) const = default;
};

/// Everything is in render space: world space translated by -render_origin, chosen by compile_scene() near
/// the middle of the scene's bounded objects so that float coordinates keep their precision however far
/// from the world origin the scene lies (pbrt-v4 renders in a camera-centred space for the same reason).
/// It is exactly 0, and render space is world space, for any scene within 16 of its sizes of the origin.
/// Each BLAS likewise holds its group's objects relative to the group's own origin, 0 by the same rule.
class CompiledScene {
public:
    DVec3 render_origin{0.0};  ///< world position of render space's origin
    std::vector<Blas> blases;
    std::vector<InstancePrim> instances;
    WideBvh tlas;
    HugePageVector<ItemBlock> tlas_blocks;  ///< the TLAS's leaves: indices into instances
    /// When every instance but one identity instance (box_scene_root) is a transformed group of exactly one
    /// surface box, at most simd_width of them (the Cornell box): those boxes, which queries test in one
    /// block after the identity instance's BLAS instead of traversing the TLAS; count 0 otherwise. Hits name
    /// the instances, as the TLAS's would.
    OrientedBoxBlock oriented_boxes = OrientedBoxBlock::make_empty();
    uint32_t box_scene_root = 0;
    /// When a box scene (oriented_boxes) has no planes and its identity instance's BLAS is one block of
    /// axis-aligned quads (the Cornell box's room), so that every ray tests the same quads and boxes: those
    /// quads, which intersect_packet() tests lane_width rays at a time; packet_quad_count is -1 otherwise.
    std::array<PacketQuad, simd_width> packet_quads{};
    int packet_quad_count = -1;
    bool packet_ready() const { return packet_quad_count >= 0; }
    std::vector<PlanePrim> planes;
    std::vector<FillingMedium> filling_media;
    std::vector<IsolatedMedium> isolated_media;
    std::vector<uint32_t> isolated_neighbours;  ///< prim indices, a run per IsolatedMedium
    /// The isolated medium `start` names, or null.
    const IsolatedMedium* isolated_medium(StartMedium start) const {
        for (const IsolatedMedium& m : isolated_media)
            if (m.instance == start.instance && m.prim == start.prim) return &m;
        return nullptr;
    }
    std::vector<Texture> textures;
    std::vector<Image> images;
    std::vector<PerlinTable> perlin_tables;
    std::vector<Material> materials;
    /// The emitters that next-event estimation samples, rebuilt by refresh_material_features().
    LightSet lights;
    Background background;
    SceneFeatures features;
    /// The shutter interval every primitive's bounds cover: [min(0, open), max(1, close)].
    float time0 = 0.0f, time1 = 1.0f;
    /// Embree's form of the geometry when the scene was built for that backend (build_embree_scene), shared
    /// by copies of the scene: geometry is immutable, and media read their density from the scene traced.
    std::shared_ptr<const EmbreeScene> embree;
    std::vector<std::string> warnings;  ///< problems that did not stop the compile (a missing texture file)

    /// Closest intersection of the ray in (t_min, t_max), or false. Spawned rays use t_min = 0: their origins
    /// are offset past the error bound of the point they leave (offset_ray_origin), so no epsilon is needed.
    bool intersect(const Ray& ray, float t_min, float t_max, Hit* hit) const;
    /// intersect() compiled for the kernel_feature bits K; exact for any scene whose kernel_mask() is within
    /// K (instantiated for every K below kernel_feature::count). intersect() is the generic one.
    /// `start`: the medium the ray starts in, if any (StartMedium); the same hit with it as without.
    template <uint32_t K>
    bool intersect_kernel(const Ray& ray, float t_min, float t_max, Hit* hit, StartMedium start = {}) const;
    /// intersect_kernel<K>(r, 0, infinity, &hit) for two rays at once, their traversals interleaved so that
    /// the core overlaps them: each finds the same hit as alone. Returns whether each found one, in bits 0
    /// and 1.
    template <uint32_t K>
    /// (The walk of two rays in a scene of one group leaves the start media aside.)
    int intersect_pair_kernel(const Ray& a, Hit* hit_a, const Ray& b, Hit* hit_b, StartMedium start_a = {},
                              StartMedium start_b = {}) const;
    /// Whether intersect_bundle_kernel<K> traces its rays as one bundle in this scene: one untransformed group
    /// of more than a leaf, and K without motion or media. Else it traces them two at a time.
    template <uint32_t K>
    bool bundle_ready_kernel() const;
    /// intersect_kernel<K>(r, 0, infinity, &hit) for bundle_width rays rays[0, count) that go nearly the same
    /// way (a pixel's camera rays), traversed together as one bundle where bundle_ready_kernel<K>() and
    /// their directions agree in sign: each lane finds the hit it finds alone. Returns the lanes with a hit;
    /// hits[lane] is written for those (and may be for others). Precondition: 0 < count <= bundle_width.
    template <uint32_t K>
    int intersect_bundle_kernel(const Ray* rays, int count, Hit* hits) const;
    /// For a scene packet_ready(): the closest hits in (0, infinity) of the packet's rays, in hits[lane] for
    /// each lane whose bit the result sets, bit for bit what intersect_kernel() finds for each ray alone
    /// with every kernel that compiles in transforms (lanes without a hit leave hits[lane] as it was).
    int intersect_packet(const RayPacket& rays, Hit* hits) const;
    /// intersect_packet's hits as the packet test leaves them, a float per lane (what was hit is `item`: a
    /// quad of the room below packet_first_box, else box number item - packet_first_box), for a caller that reads most lanes in
    /// registers and makes a Hit of a few (packet_hit). Returns the lanes with a hit.
    int nearest_packet_hits(const RayPacket& rays, PacketHitLanes* out) const;
    /// Lane `lane`'s hit of nearest_packet_hits(), exactly the Hit intersect_packet() gives. Precondition:
    /// the lane has one.
    Hit packet_hit(const PacketHitLanes& h, int lane) const {
        // A quad of the room (items below packet_first_box) or a box: each field chosen with masks, both sides
        // read (at index 0 for the other kind), since which a ray meets is random and GCC turns the
        // conditional forms into branches.
        const auto i = static_cast<uint32_t>(h.item[lane]);
        const bool is_box = i >= packet_first_box;
        const uint32_t box = 0u - static_cast<uint32_t>(is_box);  // all ones for a box
        const uint32_t qi = i & ~box, bi = (i - packet_first_box) & box;
        auto pick = [is_box](uint32_t quad_value, uint32_t box_value) { return select_bits(is_box, box_value, quad_value); };
        auto quad_only = [box](float v) { return std::bit_cast<float>(std::bit_cast<uint32_t>(v) & ~box); };
        auto box_only = [box](float v) { return std::bit_cast<float>(std::bit_cast<uint32_t>(v) & box); };  // +0 for a quad
        constexpr SurfaceKind kinds[2] = {SurfaceKind::planar, SurfaceKind::closed};
        return {h.t[lane],
                pick(box_scene_root, oriented_boxes.instance[bi]),
                pick(packet_quads[qi].prim, oriented_boxes.prim[bi]),
                Vec2(quad_only(h.a[lane]), quad_only(h.b[lane])),
                static_cast<uint8_t>(static_cast<int>(box_only(h.face[lane]))),
                kinds[box & 1u]};
    }
    /// For a scene packet_ready(): which of the packet's rays (bits) meet a surface in (0, t_max[lane]):
    /// for each lane, exactly whether transmittance_kernel() of the ray alone is 0 (such scenes have no
    /// media, so it is otherwise 1), with every kernel that compiles in transforms. Shadow rays, lane_width
    /// at a time; lanes without a ray may hold anything.
    int occluded_packet(const RayPacket& rays, const float* t_max) const;
    /// Whether anything lies along the ray in (0, t_max): exactly whether intersect(ray, 0, t_max) finds a
    /// hit, media included (their decisions hash the ray's key), but stopping at the first one found.
    /// For shadow rays.
    bool occluded(const Ray& ray, float t_max) const;
    /// The fraction of light that travels along the ray over (0, t_max): 0 when a surface lies there, else
    /// exp(-sum of density times length) over the media it crosses (their analytic transmittance). For
    /// shadow rays of next-event estimation.
    float transmittance(const Ray& ray, float t_max) const;
    /// transmittance() compiled for the kernel_feature bits K (instantiated for every K).
    template <uint32_t K>
    float transmittance_kernel(const Ray& ray, float t_max, StartMedium start = {}) const;
    /// The nearest hit in (t_min, t_max) among the unbounded planes, which shortens t_max; for backends
    /// that hold only the bounded primitives. Without one, `hit` is left unspecified.
    bool intersect_planes(const Ray& ray, float t_min, float& t_max, Hit* hit) const;
    /// Closest intersection found by testing every primitive, without any BVH: the reference for tests.
    bool intersect_brute_force(const Ray& ray, float t_min, float t_max, Hit* hit) const;
    /// Surface data at a hit of `ray`, in world space, and the material there: the point re-projected onto
    /// the surface with its error bound, the normal, the face and the texture coordinates.
    ShadingPoint shading_point(const Ray& ray, const Hit& hit, uint32_t* material) const {
        return shading_point_kernel<kernel_feature::all>(ray, hit, material);
    }
    /// shading_point() compiled for the kernel_feature bits K (instantiated for every K, as intersect_kernel).
    template <uint32_t K>
    ShadingPoint shading_point_kernel(const Ray& ray, const Hit& hit, uint32_t* material) const;
    /// shading_point_kernel() with the walls of rooms inline: a hit on an axis-aligned quad of an identity
    /// instance (most hits of the Cornell box) is shaded here, the same computation as the general path's
    /// (no inset: such a quad's points are exact on its plane's axis); any other calls the kernel.
    template <uint32_t K>
    GLINT_HOT_INLINE ShadingPoint shading_point_room(const Ray& ray, const Hit& hit, uint32_t* material) const {
        // One ShadingPoint for both ways out, so that it is built in the caller's (a copy of 60 bytes per
        // ray otherwise, in the Cornell box's packet loop).
        ShadingPoint sp;
        const QuadPrim* q = nullptr;
        if (hit.kind == SurfaceKind::planar && hit.instance != plane_hit) {
            const InstancePrim& inst = instances[hit.instance];
            const Blas& blas = blases[inst.blas];
            const Primitive& prim = blas.prims[hit.prim];
            if (inst.identity && blas.quads[prim.index].axis_aligned) {
                q = &blas.quads[prim.index];
                *material = prim.material;
            }
        }
        if (!q) {
            sp = shading_point_kernel<K>(ray, hit, material);
            return sp;
        }
        sp.p = quad_surface_point(*q, hit.uv, &sp.p_error);
        if constexpr ((K & kernel_feature::textures) != 0)
            sp.uv = Vec2(std::min(std::max(hit.uv.x, 0.0f), 1.0f), std::min(std::max(hit.uv.y, 0.0f), 1.0f));
        sp.front_face = dot(ray.direction, q->normal) < 0.0f;
        sp.n = negate_unless(sp.front_face, q->normal);
        return sp;
    }
    /// Whether the hit is inside a medium rather than on a surface.
    bool is_medium_hit(const Hit& hit) const { return surface_kind(hit) == SurfaceKind::medium; }
    SurfaceKind surface_kind(const Hit& hit) const { return hit.kind; }
    /// Radiance of a ray that escapes the scene along `direction`. Inline: nearly every path of a sky scene
    /// ends here, and only the direction's y is read.
    Color eval_background(Vec3 direction) const {
        if (background.kind == Background::Kind::solid) return background.color;
        // The books' sky: white at the horizon blending to light blue overhead.
        float a = 0.5f * (safe_normalize(direction).y + 1.0f);
        return (1.0f - a) * Color(1.0f) + a * Color(0.5f, 0.7f, 1.0f);
    }
    TextureResources texture_resources() const { return {images, perlin_tables}; }
    /// The description object a hit belongs to.
    ObjectRef object_of(const Hit& hit) const;
    /// Recomputes what depends on the material and texture tables (the emission and patterned-material
    /// features, the light set), after an edit replaced them in place.
    void refresh_material_features();
    /// Sets the density of every primitive made from (group, object) in place, without rebuilding anything.
    /// Only meaningful for media (density > 0 stays > 0: a surface cannot become a medium this way).
    void set_object_density(uint32_t group, uint32_t object, float density);
    /// Total number of primitives over all instances and planes.
    size_t primitive_count() const;
    /// Bytes held, by part, for `glint render --verbose`.
    struct Memory {
        size_t instances = 0, tlas = 0, blas = 0, textures = 0, lights = 0;
        size_t total() const { return instances + tlas + blas + textures + lights; }
    };
    Memory memory() const;
};

/// How far, in any coordinate, geometry and the camera may lie from the centre the compiler measures the
/// scene from (and a group's objects from the group's own centre). Beyond it, squared distances overflow
/// single precision (3.4e38) and intersections give infinities; such a scene is refused at compile time.
inline constexpr double max_coordinate = 1e18;

/// Validates a scene description and builds its render-side form. Fails with a message naming the object
/// and the problem (bad index, non-finite or degenerate shape, medium with an open boundary, ...). A texture
/// file that cannot be read is not an error: it is replaced by a magenta checker and a warning.
/// What a scene may expand to, checked from its description before anything large is allocated, so that
/// a small file cannot ask for more than a machine has (groups that place each other twice, 26 levels
/// deep, make 2^26 instances out of 3 KB).
struct ResourceLimits {
    uint64_t max_instances = uint64_t{1} << 22;  ///< placements of groups (about 800 bytes each at the peak of compiling)
    uint64_t max_primitives = uint64_t{1} << 26;  ///< bounded objects stored, each group once
    uint64_t max_planes = 4096;  ///< planes after instancing: every ray tests each of them
    uint64_t max_texture_pixels = default_max_texture_pixels;  ///< per image file
};

struct CompileOptions {
    /// Move far-away content near the origin of render space (render_origin, group origins). Off, render
    /// space is world space and every group keeps its own coordinates: for tests of the intersection code
    /// at large coordinates.
    bool recentre = true;
    /// Keep media that fill their group out of its BVH (FillingMedium). Off, every medium is in its BVH:
    /// for tests that compare the two.
    bool filling_media = true;
    ResourceLimits limits;
};
Result<CompiledScene> compile_scene(const Scene& scene, const CompileOptions& options = {});

/// Glint's own test of one primitive of a BLAS against a ray in its object space (`instance` seeds media's
/// decisions, `world_length` is |direction| in world space); the distance, quad (a, b) and box face on a hit.
bool intersect_primitive(const Blas& blas, uint32_t prim_index, uint32_t instance, const Ray& ray, float world_length,
                         float t_min, float t_max, float* t, Vec2* uv, uint8_t* face);
/// Bounds of the primitive (object space) over shutter times [time0, time1].
Aabb primitive_bounds(const Blas& blas, const Primitive& prim, float time0, float time1);

}  // namespace glint
