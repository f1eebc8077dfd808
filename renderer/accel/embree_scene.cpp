#include "accel/embree_scene.h"

#include "integrator/path_kernel.h"

#include <embree3/rtcore.h>

#include <array>
#include <string>
#include <utility>

namespace glint {

// Geometry IDs inside each BLAS's Embree scene.
enum : unsigned { geom_spheres = 0, geom_quads = 1, geom_boxes = 2, geom_media = 3 };

struct EmbreeScene {
    RTCDevice device = nullptr;
    RTCScene top = nullptr;
    std::vector<RTCScene> blas_scenes;
    /// Per BLAS and geometry: the BLAS primitive of each Embree primitive (boxes: of each box of six faces).
    struct Maps {
        std::vector<uint32_t> spheres, quads, boxes, media;
    };
    std::vector<Maps> maps;
    /// What a media callback needs to find its primitive. `build_scene` is read only while building (for
    /// bounds); a traced ray's context names the scene it traces.
    struct MediaUser {
        const CompiledScene* build_scene;
        uint32_t blas;
        const EmbreeScene* owner;
    };
    std::vector<MediaUser> media_users;
    float time0 = 0.0f, time1 = 1.0f;

    EmbreeScene() = default;
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;
    ~EmbreeScene() {
        if (top) rtcReleaseScene(top);
        for (RTCScene s : blas_scenes)
            if (s) rtcReleaseScene(s);
        if (device) rtcReleaseDevice(device);
    }
};

namespace {

/// The intersect context with what Glint's media tests need beside Embree's own fields.
struct Context {
    RTCIntersectContext embree;  // first, so Embree's pointer to it is a pointer to this
    const CompiledScene* scene;
    uint32_t key;
    float world_length;
};

void media_bounds(const RTCBoundsFunctionArguments* args) {
    const auto* user = static_cast<const EmbreeScene::MediaUser*>(args->geometryUserPtr);
    const CompiledScene& scene = *user->build_scene;
    const Blas& blas = scene.blases[user->blas];
    uint32_t prim = user->owner->maps[user->blas].media[args->primID];
    Aabb box = primitive_bounds(blas, blas.prims[prim], scene.time0, scene.time1);
    *args->bounds_o = RTCBounds{box.lower.x, box.lower.y, box.lower.z, 0.0f, box.upper.x, box.upper.y, box.upper.z, 0.0f};
}

void media_intersect(const RTCIntersectFunctionNArguments* args) {
    if (args->N != 1 || !args->valid[0]) return;
    const auto* user = static_cast<const EmbreeScene::MediaUser*>(args->geometryUserPtr);
    const Context* ctx = reinterpret_cast<const Context*>(args->context);
    RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
    Ray r;
    r.origin = Vec3(rh->ray.org_x, rh->ray.org_y, rh->ray.org_z);
    r.direction = Vec3(rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z);
    r.time = ctx->scene->time0 + rh->ray.time * (ctx->scene->time1 - ctx->scene->time0);
    r.key = ctx->key;
    unsigned inst = args->context->instID[0];
    const Blas& blas = ctx->scene->blases[user->blas];
    uint32_t prim = user->owner->maps[user->blas].media[args->primID];
    float t;
    Vec2 uv;
    uint8_t face;
    if (!intersect_primitive(blas, prim, inst, r, ctx->world_length, rh->ray.tnear, rh->ray.tfar, &t, &uv, &face)) return;
    rh->ray.tfar = t;
    rh->hit.u = rh->hit.v = 0.0f;
    rh->hit.Ng_x = 1.0f, rh->hit.Ng_y = rh->hit.Ng_z = 0.0f;
    rh->hit.primID = args->primID;
    rh->hit.geomID = args->geomID;
    rh->hit.instID[0] = inst;
}

std::string device_error(RTCDevice device, const char* what) {
    return std::string("Embree: ") + what + " failed (error " + std::to_string(static_cast<int>(rtcGetDeviceError(device))) + ")";
}

/// The six faces of a box as Embree quads, face f = 2 axis + (1 for the upper side), Glint's numbering.
std::array<Vec3, 4> box_face(const Aabb& b, int face) {
    int axis = face >> 1, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    float c = (face & 1) ? b.upper[axis] : b.lower[axis];
    auto corner = [&](float s, float t) {
        Vec3 p;
        p[axis] = c;
        p[a1] = s;
        p[a2] = t;
        return p;
    };
    return {corner(b.lower[a1], b.lower[a2]), corner(b.upper[a1], b.lower[a2]), corner(b.upper[a1], b.upper[a2]),
            corner(b.lower[a1], b.upper[a2])};
}

}  // namespace

Result<std::shared_ptr<const EmbreeScene>> build_embree_scene(const CompiledScene& scene) {
    auto e = std::make_shared<EmbreeScene>();
    e->device = rtcNewDevice(nullptr);
    if (!e->device) return Error{"Embree: rtcNewDevice failed (error " + std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")"};
    e->time0 = scene.time0;
    e->time1 = scene.time1;
    e->maps.resize(scene.blases.size());
    e->media_users.resize(scene.blases.size());
    for (uint32_t b = 0; b < scene.blases.size(); ++b) {
        const Blas& blas = scene.blases[b];
        EmbreeScene::Maps& maps = e->maps[b];
        for (uint32_t p = 0; p < blas.prims.size(); ++p) {
            switch (blas.prims[p].type) {
                case PrimType::sphere: maps.spheres.push_back(p); break;
                case PrimType::quad: maps.quads.push_back(p); break;
                case PrimType::box: maps.boxes.push_back(p); break;
                case PrimType::medium_sphere:
                case PrimType::medium_box: maps.media.push_back(p); break;
            }
        }
        RTCScene s = rtcNewScene(e->device);
        e->blas_scenes.push_back(s);
        if (!maps.spheres.empty()) {
            bool moving = false;
            for (uint32_t p : maps.spheres) moving |= blas.spheres[blas.prims[p].index].motion != Vec3(0.0f);
            RTCGeometry g = rtcNewGeometry(e->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
            unsigned steps = moving ? 2 : 1;
            rtcSetGeometryTimeStepCount(g, steps);
            for (unsigned step = 0; step < steps; ++step) {
                auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, step, RTC_FORMAT_FLOAT4,
                                                                      4 * sizeof(float), maps.spheres.size()));
                if (!v) return Error{device_error(e->device, "sphere buffer")};
                float time = step == 0 ? scene.time0 : scene.time1;
                for (size_t i = 0; i < maps.spheres.size(); ++i) {
                    const Sphere& sp = blas.spheres[blas.prims[maps.spheres[i]].index];
                    Vec3 c = sp.center_at(time);
                    v[4 * i + 0] = c.x, v[4 * i + 1] = c.y, v[4 * i + 2] = c.z, v[4 * i + 3] = sp.radius;
                }
            }
            rtcCommitGeometry(g);
            rtcAttachGeometryByID(s, g, geom_spheres);
            rtcReleaseGeometry(g);
        }
        auto add_quads = [&](unsigned id, size_t count, auto&& corners) -> bool {
            RTCGeometry g = rtcNewGeometry(e->device, RTC_GEOMETRY_TYPE_QUAD);
            auto* v = static_cast<float*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4 * count));
            auto* idx = static_cast<unsigned*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), count));
            if (!v || !idx) return false;
            for (size_t i = 0; i < count; ++i) {
                std::array<Vec3, 4> c = corners(i);
                for (int k = 0; k < 4; ++k) {
                    v[12 * i + 3 * k + 0] = c[k].x, v[12 * i + 3 * k + 1] = c[k].y, v[12 * i + 3 * k + 2] = c[k].z;
                    idx[4 * i + k] = static_cast<unsigned>(4 * i + k);
                }
            }
            rtcCommitGeometry(g);
            rtcAttachGeometryByID(s, g, id);
            rtcReleaseGeometry(g);
            return true;
        };
        if (!maps.quads.empty() && !add_quads(geom_quads, maps.quads.size(), [&](size_t i) {
                const QuadPrim& q = blas.quads[blas.prims[maps.quads[i]].index];
                // Embree's quad parameters: u along v0 -> v1, v along v0 -> v3, so (u, v) are Glint's (a, b).
                return std::array<Vec3, 4>{q.q, q.q + q.u, q.q + q.u + q.v, q.q + q.v};
            }))
            return Error{device_error(e->device, "quad buffer")};
        if (!maps.boxes.empty() && !add_quads(geom_boxes, 6 * maps.boxes.size(), [&](size_t i) {
                return box_face(blas.boxes[blas.prims[maps.boxes[i / 6]].index], static_cast<int>(i % 6));
            }))
            return Error{device_error(e->device, "box buffer")};
        if (!maps.media.empty()) {
            RTCGeometry g = rtcNewGeometry(e->device, RTC_GEOMETRY_TYPE_USER);
            rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(maps.media.size()));
            e->media_users[b] = {&scene, b, e.get()};
            rtcSetGeometryUserData(g, &e->media_users[b]);
            rtcSetGeometryBoundsFunction(g, media_bounds, &e->media_users[b]);
            rtcSetGeometryIntersectFunction(g, media_intersect);
            rtcCommitGeometry(g);
            rtcAttachGeometryByID(s, g, geom_media);
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(s);
        if (rtcGetDeviceError(e->device) != RTC_ERROR_NONE) return Error{device_error(e->device, "BLAS build")};
    }
    e->top = rtcNewScene(e->device);
    for (uint32_t i = 0; i < scene.instances.size(); ++i) {
        const InstancePrim& inst = scene.instances[i];
        RTCGeometry g = rtcNewGeometry(e->device, RTC_GEOMETRY_TYPE_INSTANCE);
        rtcSetGeometryInstancedScene(g, e->blas_scenes[inst.blas]);
        const Transform& t = inst.world_from_object;
        float xfm[12] = {t.linear[0][0], t.linear[0][1], t.linear[0][2], t.linear[1][0], t.linear[1][1], t.linear[1][2],
                         t.linear[2][0], t.linear[2][1], t.linear[2][2], t.translation.x, t.translation.y, t.translation.z};
        rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(e->top, g, i);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(e->top);
    if (rtcGetDeviceError(e->device) != RTC_ERROR_NONE) return Error{device_error(e->device, "scene build")};
    return std::shared_ptr<const EmbreeScene>(std::move(e));
}

bool embree_intersect(const CompiledScene& scene, const Ray& ray, float t_max, Hit* hit) {
    const EmbreeScene& e = *scene.embree;
    bool any = scene.intersect_planes(ray, 0.0f, t_max, hit);
    Context ctx;
    rtcInitIntersectContext(&ctx.embree);
    ctx.scene = &scene;
    ctx.key = ray.key;
    ctx.world_length = length(ray.direction);
    RTCRayHit rh;
    rh.ray.org_x = ray.origin.x, rh.ray.org_y = ray.origin.y, rh.ray.org_z = ray.origin.z;
    rh.ray.dir_x = ray.direction.x, rh.ray.dir_y = ray.direction.y, rh.ray.dir_z = ray.direction.z;
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = t_max;
    rh.ray.time = e.time1 > e.time0 ? (ray.time - e.time0) / (e.time1 - e.time0) : 0.0f;
    rh.ray.mask = ~0u;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(e.top, &ctx.embree, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return any;
    uint32_t inst = rh.hit.instID[0];
    const EmbreeScene::Maps& maps = e.maps[scene.instances[inst].blas];
    Hit h;
    h.t = rh.ray.tfar;
    h.instance = inst;
    switch (rh.hit.geomID) {
        case geom_spheres: h.prim = maps.spheres[rh.hit.primID], h.kind = SurfaceKind::closed; break;
        case geom_quads:
            h.prim = maps.quads[rh.hit.primID], h.kind = SurfaceKind::planar;
            h.uv = Vec2(rh.hit.u, rh.hit.v);
            break;
        case geom_boxes:
            h.prim = maps.boxes[rh.hit.primID / 6], h.kind = SurfaceKind::closed;
            h.face = static_cast<uint8_t>(rh.hit.primID % 6);
            break;
        default: h.prim = maps.media[rh.hit.primID], h.kind = SurfaceKind::medium; break;
    }
    *hit = h;
    return true;
}

namespace {

template <uint32_t K>
struct EmbreeKernel {
    static Color trace(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats) {
        return trace_path_with<K>(
            scene, [&](const Ray& r, Hit* hit) { return embree_intersect(scene, r, infinity, hit); }, ray, max_depth,
            sampler, stats);
    }
    // Shadow rays go through Glint's own BVH (CompiledScene::transmittance), which sums the media's
    // optical depth analytically.
    static Color trace_nee(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats) {
        return trace_path_nee_with<K>(
            scene, [&](const Ray& r, Hit* hit) { return embree_intersect(scene, r, infinity, hit); }, ray, max_depth,
            sampler, stats);
    }
    static void trace_stream(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end,
                             int max_depth, PathStats* stats, Color* out) {
        trace_stream_with<K>(
            scene, [&](const Ray& r, Hit* hit) { return embree_intersect(scene, r, infinity, hit); }, stream, begin, end,
            max_depth, stats, out);
    }
    static void trace_stream_nee(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end,
                                 int max_depth, PathStats* stats, Color* out) {
        trace_stream_nee_with<K>(
            scene, [&](const Ray& r, Hit* hit) { return embree_intersect(scene, r, infinity, hit); }, stream, begin, end,
            max_depth, stats, out);
    }
};
constexpr auto embree_kernels = path_kernel_table<EmbreeKernel>();
constexpr auto embree_nee_kernels = nee_kernel_table<EmbreeKernel>();
constexpr auto embree_stream_kernels = stream_kernel_table<EmbreeKernel>();
constexpr auto embree_stream_nee_kernels = stream_nee_kernel_table<EmbreeKernel>();

}  // namespace

PathKernel select_embree_path_kernel(uint32_t mask, Integrator integrator) {
    return (integrator == Integrator::nee ? embree_nee_kernels : embree_kernels)[mask & kernel_feature::all];
}

PathStreamKernel select_embree_path_stream_kernel(uint32_t mask, Integrator integrator) {
    return (integrator == Integrator::nee ? embree_stream_nee_kernels : embree_stream_kernels)[mask & kernel_feature::all];
}

}  // namespace glint
