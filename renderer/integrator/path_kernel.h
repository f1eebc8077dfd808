#pragma once
// The path loop behind every kernel, as a template over the feature bits and the intersection routine.
// Include only where kernels are instantiated (integrator/path_tracer.cpp, accel/embree_scene.cpp).

#include "geometry/spawn.h"
#include "integrator/camera_lanes.h"
#include "integrator/light_lanes.h"
#include "integrator/room_lanes.h"
#include "integrator/path_tracer.h"
#include "material/material.h"
#include "math/wide_sampling.h"

#include <algorithm>
#include <array>
#include <bit>
#include <type_traits>
#include <utility>

namespace glint {

/// The key of the ray about to be traced (Ray::key): drawn where media read it, else only stepped over.
template <uint32_t K>
inline void next_ray_key(PathSampler& sampler, Ray& ray) {
    if constexpr ((K & kernel_feature::media) != 0)
        ray.key = sampler.next_key();
    else
        sampler.skip_key();
}

/// intersect(ray, &hit), telling it the medium the ray starts in where it takes that (KernelIntersect).
template <class Intersect>
GLINT_HOT_INLINE bool query_hit(Intersect&& intersect, const Ray& ray, Hit* hit, StartMedium start) {
    if constexpr (requires { intersect(ray, hit, start); })
        return intersect(ray, hit, start);
    else
        return intersect(ray, hit);
}

/// The medium a ray leaving `hit` starts in: the hit's own where it is a medium's (a scattering event), in
/// kernels with media.
template <uint32_t K>
GLINT_HOT_INLINE StartMedium start_medium_after(const Hit& hit) {
    if constexpr ((K & kernel_feature::media) != 0)
        if (hit.kind == SurfaceKind::medium) return {hit.instance, hit.prim};
    return {};
}

/// Counts rays that hit the primitive they just left where that can only be a self-intersection: on its
/// outer side for closed surfaces, at all for planar ones (PathStats::self_hits). The primitive is kept as
/// one key, its instance and prim index together, and only where coming back to it would be an error:
/// else the key is one no hit has.
struct SelfHitTracker {
    static constexpr uint64_t none = ~0ull;  // instance ~0u is plane_hit, but no prim index is ~0u
    uint64_t left = none;
    uint64_t count = 0;
    static uint64_t key(uint32_t instance, uint32_t prim) { return uint64_t(instance) << 32 | prim; }
    void on_hit(const Hit& hit) { on_hit(hit.instance, hit.prim); }
    /// on_hit() for a hit on primitive `prim` of `instance`.
    void on_hit(uint32_t instance, uint32_t prim) {
        // In arithmetic, not branches: whether the ray came back to what it left is random.
        count += static_cast<uint64_t>(key(instance, prim) == left);
    }
    /// on_leave() with what it decides given: the surface left (prim of instance, not a medium) and whether
    /// coming back to it would be an error.
    void on_leave_to(uint32_t instance, uint32_t prim, bool rehit_error) { left = rehit_error ? key(instance, prim) : none; }
    /// The ray leaves `hit` along `direction`; sp.n faces the incoming ray, so the new ray leaves through the
    /// outer side when it goes the way of the outward normal.
    void on_leave(const Hit& hit, SurfaceKind kind, const ShadingPoint& sp, Vec3 direction) {
        on_leave(hit, kind, sp.n, sp.front_face, direction);
    }
    /// The same with the shading point's normal and side alone. (A medium's scattering event is never an
    /// error to come back to: neither planar nor closed.)
    void on_leave(const Hit& hit, SurfaceKind kind, Vec3 n, bool front_face, Vec3 direction) {
        bool outward = (dot(direction, n) > 0.0f) == front_face;
        on_leave_to(hit.instance, hit.prim, (kind == SurfaceKind::planar) | ((kind == SurfaceKind::closed) & outward));
    }
};

/// What a Lambertian scatter left to its caller keeps for the rest (BooksPath::scatter<true>); the normal
/// stays in the LambertianLanes row.
struct DeferredLambertian {
    Color albedo;
    bool front_face;
};

/// A shadow ray a next-event estimate left to its caller (NeePath::scatter with a DeferredShadow): the
/// radiance it adds if nothing lies along the ray in (0, t_max).
struct DeferredShadow {
    Ray ray;
    float t_max = 0.0f;
    Color contribution{0.0f};
    bool pending = false;
};

/// One path of the books' estimator compiled for the kernel_feature bits K, as a state advanced a segment at a
/// time: trace() finds the segment's hit (or ends the path on the background), scatter() ends the path at a
/// light or an absorption or turns it, until `done`. A path is at most max_depth segments. Kept as a state so
/// that a thread can step several independent paths together (trace_stream_of).
template <uint32_t K>
struct BooksPath {
    Ray ray;
    Color radiance{0.0f}, throughput{1.0f};
    int depth = 0;
    bool done = false;
    Hit hit;
    SelfHitTracker self_hits;
    StartMedium start;  ///< the medium `ray` starts in, if any

    template <class Intersect>
    GLINT_HOT_INLINE bool trace(const CompiledScene& scene, Intersect&& intersect, PathSampler& sampler) {
        begin_segment(sampler);
        return end_segment(scene, query_hit(intersect, ray, &hit, start));
    }
    /// trace() in two halves, for a caller that finds the hit itself (trace_stream_room): before the
    /// intersection, and after it with whether `hit` holds one.
    GLINT_HOT_INLINE void begin_segment(PathSampler& sampler) { next_ray_key<K>(sampler, ray); }
    GLINT_HOT_INLINE bool end_segment(const CompiledScene& scene, bool found) {
        if (!found) {
            radiance += throughput * scene.eval_background(ray.direction);
            done = true;
            return false;
        }
        self_hits.on_hit(hit);
        return true;
    }

    /// Ends the path at a light or an absorption, or turns it. With `packet` (trace_stream_room, in a box
    /// scene), it shades through shading_point_room, and at a Lambertian surface it stops once it has drawn
    /// the direction's two numbers: it sets the lane's row of `lanes`, keeps the shading point and the
    /// albedo in `deferred`, and returns true; the caller computes the direction and origin
    /// (LambertianLanes::scatter_and_spawn) and calls finish_lambertian().
    template <bool packet = false>
    GLINT_HOT_INLINE bool scatter(const CompiledScene& scene, const TextureResources& resources, int max_depth,
                                  PathSampler& sampler, LambertianLanes* lanes = nullptr, int lane = 0,
                                  DeferredLambertian* deferred = nullptr) {
        constexpr bool emission = (K & kernel_feature::emission) != 0;
        constexpr bool textures = (K & kernel_feature::textures) != 0;
        uint32_t material_index = 0;
        ShadingPoint sp = packet ? scene.shading_point_room<K>(ray, hit, &material_index)
                                 : scene.shading_point_kernel<K>(ray, hit, &material_index);
        const Material& material = scene.materials[material_index];
        Color value(1.0f);
        if (material_uses_texture(material)) {
            const Texture& texture = scene.textures[material.texture];
            if constexpr (textures)
                value = eval_texture(texture, resources, sp.uv, sp.p);
            else
                value = texture.color;  // every texture a material reads is a solid colour
        }
        if constexpr (emission)
            if (material.type == MaterialType::diffuse_light) {
                // A light adds its emission and ends the path. Any other material emits nothing: adding its zero
                // would change nothing, the radiance being still the +0 it started as (only a path's end adds
                // to it), unless an overflowed throughput made the zero a NaN.
                radiance += throughput * eval_emission(material, value, sp.front_face);
                done = true;
                return false;
            }
        Scatter s;
        sampler.start_dimension(sample_dimension::at(depth, sample_dimension::scatter));
        if constexpr (packet)
            if (material.type == MaterialType::lambertian) {
                lanes->set(lane, sp.n, sp.p, sp.p_error, sampler.get2d());  // sample_scatter's draw
                *deferred = {value, sp.front_face};
                return true;
            }
        if (!sample_scatter(material, value, ray.direction, sp, sampler, &s)) {
            done = true;
            return false;
        }
        throughput *= s.attenuation;
        if (throughput == Color(0.0f)) {
            done = true;
            return false;
        }
        leave(scene, sp.n, sp.front_face, s.direction, offset_ray_origin(sp.p, sp.p_error, sp.n, s.direction), max_depth);
        return false;
    }
    /// The deferred Lambertian scatter finished with the lane's normal (facing the ray), direction and origin.
    GLINT_HOT_INLINE void finish_lambertian(const CompiledScene& scene, const DeferredLambertian& deferred, Vec3 n,
                                            Vec3 direction, Vec3 origin, int max_depth) {
        throughput *= deferred.albedo;
        if (throughput == Color(0.0f)) {
            done = true;
            return;
        }
        leave(scene, n, deferred.front_face, direction, origin, max_depth);
    }
    /// The path goes on along `direction` from `origin`, spawned from the shading point with unit normal `n`
    /// (facing the ray) on side `front_face`.
    GLINT_HOT_INLINE void leave(const CompiledScene& scene, Vec3 n, bool front_face, Vec3 direction, Vec3 origin,
                                int max_depth) {
        self_hits.on_leave(hit, scene.surface_kind(hit), n, front_face, direction);
        start = start_medium_after<K>(hit);
        ray.origin = origin;
        ray.direction = direction;
        if (++depth >= max_depth) done = true;
    }

    /// Adds the path's rays and self-hits, once it is done.
    void add_stats(int max_depth, PathStats* stats) const {
        if (!stats) return;
        stats->rays += static_cast<uint64_t>(std::min(depth + 1, max_depth));
        stats->self_hits += self_hits.count;
    }
};

/// The power heuristic (beta = 2) weight of a strategy with density `a` against one with density `b`.
inline float power_heuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

/// A texture value for a material at a point with texture coordinates `uv`: solid colours only when the
/// kernel has no patterned textures.
template <bool textures>
Color material_value(const CompiledScene& scene, const TextureResources& resources, const Material& material, Vec2 uv,
                     Vec3 p) {
    if (!material_uses_texture(material)) return Color(1.0f);
    const Texture& texture = scene.textures[material.texture];
    if constexpr (textures)
        return eval_texture(texture, resources, uv, p);
    else
        return texture.color;
}

/// One path with next-event estimation and multiple importance sampling (Integrator::nee) compiled for the
/// kernel_feature bits K, which include emission, in a scene with lights (without, it is BooksPath), stepped
/// as BooksPath is: trace() finds a segment's hit, scatter() weighs a light hit, samples a light with a
/// shadow ray, and turns or ends the path. Paths hold the books' depth limit: a light sampled at the vertex
/// after segment d is segment d + 1, counted while d + 1 <= max_depth, so that both estimators sum the same
/// paths. `roulette_after`: segments after which Russian roulette decides whether a path goes on (tests
/// turn it off to compare).
template <uint32_t K>
struct NeePath {
    Ray ray;
    Color radiance{0.0f}, throughput{1.0f};
    int depth = 0;
    bool done = false;
    int roulette_after = 3;
    Hit hit;
    SelfHitTracker self_hits;
    StartMedium start;  ///< the medium `ray` starts in, if any
    uint64_t rays = 0;
    // The last vertex: whether its scattering was sampled with a density (else the emission found next
    // takes full weight), that density for the direction taken, and where it was.
    bool last_has_density = false;
    float last_pdf = 0.0f;
    Vec3 last_p{0.0f};

    template <class Intersect>
    GLINT_HOT_INLINE bool trace(const CompiledScene& scene, Intersect&& intersect, PathSampler& sampler) {
        begin_segment(sampler);
        return end_segment(scene, query_hit(intersect, ray, &hit, start));
    }
    /// trace() in two halves, as BooksPath's.
    GLINT_HOT_INLINE void begin_segment(PathSampler& sampler) {
        next_ray_key<K>(sampler, ray);
        ++rays;
    }
    GLINT_HOT_INLINE bool end_segment(const CompiledScene& scene, bool found) {
        if (!found) {
            radiance += throughput * scene.eval_background(ray.direction);
            done = true;
            return false;
        }
        self_hits.on_hit(hit);
        return true;
    }

    /// With `packet` (trace_stream_packet, in a box scene), shades through CompiledScene::shading_point_room
    /// and, given `shadow`, leaves its shadow ray there for the caller to test (shadow->pending) rather than
    /// tracing it: the caller adds shadow->contribution to `radiance` where the ray is unblocked, before the
    /// path's next segment or its end. Such scenes have no media, so the transmittance is 0 or 1.
    template <bool packet = false>
    GLINT_HOT_INLINE void scatter(const CompiledScene& scene, const TextureResources& resources, int max_depth,
                                  PathSampler& sampler, DeferredShadow* shadow_out = nullptr) {
        static_assert(!packet || (K & kernel_feature::media) == 0, "packets trace scenes without media");
        uint32_t material_index = 0;
        ShadingPoint sp = packet ? scene.shading_point_room<K>(ray, hit, &material_index)
                                 : scene.shading_point_kernel<K>(ray, hit, &material_index);
        scatter_at<packet>(scene, resources, max_depth, sampler, sp, material_index, shadow_out);
    }
    /// scatter() at a shading point the caller found (RoomLanes::shade, in trace_stream_packet), of the
    /// material `material_index`.
    template <bool packet = false>
    GLINT_HOT_INLINE void scatter_at(const CompiledScene& scene, const TextureResources& resources, int max_depth,
                                     PathSampler& sampler, const ShadingPoint& sp, uint32_t material_index,
                                     DeferredShadow* shadow_out = nullptr) {
        constexpr bool textures = (K & kernel_feature::textures) != 0;
        const LightSet& lights = scene.lights;
        const Material& material = scene.materials[material_index];
        Color value = material_value<textures>(scene, resources, material, sp.uv, sp.p);
        if (material.type == MaterialType::diffuse_light) {
            Color le = eval_emission(material, value, sp.front_face);
            if (le != Color(0.0f)) {
                float weight = 1.0f;
                if (last_has_density) {
                    uint32_t light = lights.light_of(hit);
                    // sp.n faces the ray; the density needs only |cos|.
                    if (light != LightSet::none) weight = power_heuristic(last_pdf, lights.pdf(light, last_p, sp.p, sp.n, ray.time));
                }
                radiance += throughput * le * weight;
            }
            done = true;  // lights do not scatter
            return;
        }
        bool has_density = has_scatter_density(material);
        if (has_density && depth + 1 < max_depth) {
            // Next-event estimation: one light, one point on it, one shadow ray.
            sampler.start_dimension(sample_dimension::at(depth, sample_dimension::light_choice));
            float u_choice = sampler.get1d();
            Vec2 u_point = sampler.get2d();
            LightSample ls;
            if (lights.sample(sp.p, ray.time, u_choice, u_point, &ls))
                add_light<packet>(scene, resources, material, value, sp, ls, sampler, shadow_out, [&](float* end) {
                    Ray shadow;
                    shadow.origin = offset_ray_origin(sp.p, sp.p_error, sp.n, ls.wi);
                    Vec3 to_light = ls.p - shadow.origin;
                    float distance = length(to_light);
                    shadow.direction = to_light / distance;
                    shadow.time = ray.time;
                    *end = distance * (1.0f - 1e-4f);
                    return shadow;
                });
        }
        Scatter s;
        sampler.start_dimension(sample_dimension::at(depth, sample_dimension::scatter));
        if (!sample_scatter(material, value, ray.direction, sp, sampler, &s)) {
            done = true;
            return;
        }
        last_has_density = has_density;
        if (has_density) {
            last_pdf = scatter_pdf(material, sp, s.direction);
            last_p = sp.p;
        }
        if (!weigh(s.attenuation, sampler)) return;
        // The origin is computed after the self-hit bookkeeping: computed before it, as the argument of a
        // helper shared with finish_lambertian(), it made final with next-event estimation 1.2% slower
        // (docs/bench, twenty-seventh session).
        self_hits.on_leave(hit, scene.surface_kind(hit), sp, s.direction);
        start = start_medium_after<K>(hit);
        ray.origin = offset_ray_origin(sp.p, sp.p_error, sp.n, s.direction);
        ray.direction = s.direction;
        if (++depth >= max_depth) done = true;
    }

    /// scatter_at() for a lane of trace_stream_packet that RoomLanes shaded (a Lambertian surface of the
    /// solid colour `albedo`) in a scene whose lights are all quads of solid colours, in three steps around
    /// two register-wide ones of the caller's, drawing the same numbers in the same order. draw_light():
    /// the light's numbers, into the lane's row of `light_lanes` with what weighing its sample needs; true
    /// where a light is sampled (QuadLightLanes::sample_and_spawn then samples its point, spawns the shadow
    /// ray and weighs what it adds).
    GLINT_HOT_INLINE bool draw_light(const CompiledScene& scene, int max_depth, PathSampler& sampler, Color albedo,
                                     QuadLightLanes& light_lanes, int lane) {
        if (depth + 1 >= max_depth) return false;
        sampler.start_dimension(sample_dimension::at(depth, sample_dimension::light_choice));
        float u_choice = sampler.get1d();
        Vec2 u_point = sampler.get2d();
        uint32_t index = 0;
        float probability = 0.0f;
        if (!scene.lights.choose(u_choice, &index, &probability)) return false;
        const Light& light = scene.lights.light(index);
        const Material& light_material = scene.materials[light.material];
        light_lanes.set(lane, light, index, probability, u_point, scene.textures[light_material.texture].color,
                        light_material.two_sided, throughput, albedo);
        return true;
    }
    /// Then draw_scatter(): where the light's sample adds radiance (`lit`), the shadow ray's key and count
    /// and the radiance left in `shadow_out` (the ray stays in light_lanes, whence the caller copies it to
    /// its packet); the scatter's two numbers into the lane's row of `points`; the throughput's weight and
    /// roulette. True where the path goes on: LambertianLanes::scatter_and_spawn then finds its direction
    /// and origin, and finish_lambertian() turns it.
    GLINT_HOT_INLINE bool draw_scatter(PathSampler& sampler, Color albedo, bool lit, const QuadLightLanes& light_lanes,
                                       int lane, LambertianLanes& points, DeferredShadow* shadow_out) {
        static_assert((K & kernel_feature::media) == 0, "packets trace scenes without media");
        if (lit) {
            Ray shadow;  // its key is only stepped over without media
            next_ray_key<K>(sampler, shadow);
            ++rays;
            shadow_out->contribution = light_lanes.contribution_of(lane);
            shadow_out->pending = true;
        }
        sampler.start_dimension(sample_dimension::at(depth, sample_dimension::scatter));
        const Vec2 u = sampler.get2d();  // sample_scatter's draw
        points.ux[lane] = u.x, points.uy[lane] = u.y;
        last_has_density = true;
        return weigh(albedo, sampler);
    }
    /// Last, finish_lambertian() with the lane's direction and origin.
    GLINT_HOT_INLINE void finish_lambertian(const CompiledScene& scene, const ShadingPoint& sp, Vec3 direction, Vec3 origin,
                                            int max_depth) {
        last_pdf = std::max(0.0f, dot(sp.n, direction)) * inv_pi;  // scatter_pdf() of a Lambertian surface
        last_p = sp.p;
        self_hits.on_leave(hit, scene.surface_kind(hit), sp, direction);
        start = start_medium_after<K>(hit);
        ray.origin = origin;
        ray.direction = direction;
        if (++depth >= max_depth) done = true;
    }

    /// Next-event estimation's term for the light sample `ls` at `sp`, its shadow ray made by
    /// `make_shadow(&end)`: added to `radiance` where nothing blocks it, or with `packet` and `shadow_out`
    /// left there for the caller to test. (QuadLightLanes::sample_and_spawn computes the same a register
    /// at a time.)
    template <bool packet, class MakeShadow>
    GLINT_HOT_INLINE void add_light(const CompiledScene& scene, const TextureResources& resources, const Material& material,
                                    Color value, const ShadingPoint& sp, const LightSample& ls, PathSampler& sampler,
                                    DeferredShadow* shadow_out, MakeShadow&& make_shadow) {
        constexpr bool textures = (K & kernel_feature::textures) != 0;
        const LightSet& lights = scene.lights;
        Color f = scatter_value(material, value, sp, ls.wi);
        const Light& light = lights.light(ls.light);
        const Material& light_material = scene.materials[light.material];
        Vec2 light_uv = ls.uv;
        if constexpr (textures)
            if (light.shape == LightShape::sphere && material_uses_texture(light_material) &&
                scene.textures[light_material.texture].type == TextureType::image)
                light_uv = sphere_uv(safe_normalize(scene.instances[light.instance].object_from_world.vector(ls.n)));
        Color le = f != Color(0.0f) ? eval_emission(light_material,
                                                    material_value<textures>(scene, resources, light_material, light_uv, ls.p),
                                                    ls.front_face)
                                    : Color(0.0f);
        if (le == Color(0.0f)) return;
        // Short of the light by a relative 1e-4, so that the light itself never blocks.
        float shadow_t_max = 0.0f;
        Ray shadow = make_shadow(&shadow_t_max);
        next_ray_key<K>(sampler, shadow);
        ++rays;
        if (packet && shadow_out) {
            // Unblocked, the transmittance is 1, and 1 * weight is weight: the sum below.
            float weight = power_heuristic(ls.pdf, scatter_pdf(material, sp, ls.wi));
            // Member by member: a copy of the whole from a temporary made the loads wait on narrower stores.
            shadow_out->ray = shadow;
            shadow_out->t_max = shadow_t_max;
            shadow_out->contribution = throughput * f * le * (weight / ls.pdf);
            shadow_out->pending = true;
        } else {
            float transmittance = scene.transmittance_kernel<K>(shadow, shadow_t_max, start_medium_after<K>(hit));
            if (transmittance > 0.0f) {
                float weight = power_heuristic(ls.pdf, scatter_pdf(material, sp, ls.wi));
                radiance += throughput * f * le * (transmittance * weight / ls.pdf);
            }
        }
    }
    /// The throughput times a scatter's `attenuation`, then Russian roulette: false where the path ends.
    GLINT_HOT_INLINE bool weigh(Color attenuation, PathSampler& sampler) {
        throughput *= attenuation;
        if (throughput == Color(0.0f)) {
            done = true;
            return false;
        }
        if (depth + 1 >= roulette_after) {
            float survive = std::min(1.0f, max_component(throughput));
            if (survive < 1.0f) {
                sampler.start_dimension(sample_dimension::at(depth, sample_dimension::roulette));
                if (sampler.get1d() >= survive) {
                    done = true;
                    return false;
                }
                throughput /= survive;
            }
        }
        return true;
    }

    /// Adds the path's rays (segments and shadow rays) and self-hits, once it is done.
    void add_stats(int, PathStats* stats) const {
        if (!stats) return;
        stats->rays += rays;
        stats->self_hits += self_hits.count;
    }
};

/// A path of type Path traced alone from `ray`.
template <class Path, class Intersect>
Color trace_one(const CompiledScene& scene, Intersect&& intersect, Path path, int max_depth, PathSampler& sampler,
                PathStats* stats) {
    TextureResources resources = scene.texture_resources();
    path.done = max_depth <= 0;
    while (!path.done)
        if (path.trace(scene, intersect, sampler)) path.scatter(scene, resources, max_depth, sampler);
    path.add_stats(max_depth, stats);
    return path.radiance;
}

/// The books' path loop for the bits K, tracing rays with `intersect(ray, &hit)` (the closest hit in
/// (0, infinity)): the built-in BVH's kernels and the Embree backend's share it.
template <uint32_t K, class Intersect>
Color trace_path_with(const CompiledScene& scene, Intersect&& intersect, Ray ray, int max_depth, PathSampler& sampler,
                      PathStats* stats) {
    BooksPath<K> path;
    path.ray = ray;
    return trace_one(scene, intersect, path, max_depth, sampler, stats);
}

/// The next-event estimation loop for the bits K (with emission), tracing rays with `intersect`.
template <uint32_t K, class Intersect>
Color trace_path_nee_with(const CompiledScene& scene, Intersect&& intersect, Ray ray, int max_depth,
                          PathSampler& sampler, PathStats* stats, int roulette_after = 3) {
    // Nothing to sample (no lights, or emission only from planes): the books' loop, exactly, as the kernels
    // compiled without emission run it.
    if (scene.lights.empty()) return trace_path_with<K>(scene, intersect, ray, max_depth, sampler, stats);
    NeePath<K> path;
    path.ray = ray;
    path.roulette_after = roulette_after;
    return trace_one(scene, intersect, path, max_depth, sampler, stats);
}

/// Paths of type Path (BooksPath, NeePath) for the items [begin, end) of `stream`, in interleaved_paths
/// slots stepped together a segment at a time: each path's numbers are exactly those it would have alone,
/// while the core overlaps one path's long dependency chains (square roots, divisions, the traversal's
/// loads) with the other's. A slot whose path ends takes the next item at once, so that the pair query
/// keeps two rays in flight until the items run out; only the last path runs alone. out[j - begin] is
/// item j's radiance. With an intersect that has bundle() and bundle_ready() (KernelIntersect), the camera
/// rays' first hits come from the queue, a bundle of them at a time, and each path's first segment takes
/// its hit from there. (Groups of two items that waited for their longer path, the shorter one's slot
/// idle, measured faster than refilling on the Zen 2 of earlier sessions, and 3.7% slower on cover on the
/// Zen 5: docs/bench/README.md, twenty-first session.)
template <class Path, class Intersect>
void trace_stream_of(const CompiledScene& scene, Intersect&& intersect, const SampleStream& stream, int64_t begin, int64_t end,
                     int max_depth, PathStats* stats, Color* out) {
    constexpr int N = interleaved_paths;
    static_assert(N == 2, "the loop below steps a pair");
    const int n = static_cast<int>(end - begin);
    TextureResources resources = scene.texture_resources();
    // With an intersect that traces bundles, the camera rays' first hits come from one bundle query per
    // simd_width of them (a pixel's samples, mostly), and each path starts at its second segment.
    using Bundle = std::conditional_t<requires { intersect.bundle(nullptr, 0, nullptr); }, std::remove_cvref_t<Intersect>, void>;
    const Bundle* bundle = nullptr;
    if constexpr (!std::is_void_v<Bundle>)
        if (max_depth > 0 && intersect.bundle_ready()) bundle = &intersect;
    CameraRayQueue<Bundle> camera(stream, begin, end, bundle);
    Path path[N];
    PathSampler sampler[N];
    int item[N] = {-1, -1};  // the stream item (less begin) slot i traces, or -1 when none
    int next_item = 0;
    auto finish = [&](int i) {
        out[item[i]] = path[i].radiance;
        path[i].add_stats(max_depth, stats);
    };
    // Slot i, its path done, takes the next item, whose first segment is traced at once where the bundle
    // found its hit; an item that ends there is finished, and the slot takes the one after. Done, with no
    // item, when none is left.
    auto refill = [&](int i) {
        while (next_item < n) {
            path[i] = Path{};
            item[i] = next_item++;
            bool found = false;
            if (bundle)
                camera.next(&path[i].ray, &sampler[i], &path[i].hit, &found);
            else
                camera.next(&path[i].ray, &sampler[i]);
            path[i].done = max_depth <= 0;
            if (bundle && !path[i].done) {  // as trace() with that hit
                path[i].begin_segment(sampler[i]);
                if (path[i].end_segment(scene, found)) path[i].scatter(scene, resources, max_depth, sampler[i]);
            }
            if (!path[i].done) return;
            finish(i);
        }
        path[i].done = true;
        item[i] = -1;
    };
    // Both slots a segment at a time while both have a path, a finished one handing its slot on.
    for (int i = 0; i < N; ++i) path[i].done = true;
    for (;;) {
#pragma GCC unroll 1
        for (int i = 0; i < N; ++i)
            if (path[i].done) {
                if (item[i] >= 0) finish(i);
                refill(i);
            }
        if (path[0].done || path[1].done) break;
        bool hit0, hit1;
        if constexpr (requires { intersect.pair(path[0].ray, &path[0].hit, path[1].ray, &path[1].hit, path[0].start, path[1].start); }) {
            // Both segments' hits in one query that interleaves their traversals.
            path[0].begin_segment(sampler[0]);
            path[1].begin_segment(sampler[1]);
            const int found = intersect.pair(path[0].ray, &path[0].hit, path[1].ray, &path[1].hit, path[0].start, path[1].start);
            hit0 = path[0].end_segment(scene, (found & 1) != 0);
            hit1 = path[1].end_segment(scene, (found & 2) != 0);
        } else {
            hit0 = path[0].trace(scene, intersect, sampler[0]);
            hit1 = path[1].trace(scene, intersect, sampler[1]);
        }
        if (hit0) path[0].scatter(scene, resources, max_depth, sampler[0]);
        if (hit1) path[1].scatter(scene, resources, max_depth, sampler[1]);
    }
    // The last path alone.
#pragma GCC unroll 1
    for (int i = 0; i < N; ++i) {
        if (item[i] < 0) continue;
        while (!path[i].done)
            if (path[i].trace(scene, intersect, sampler[i])) path[i].scatter(scene, resources, max_depth, sampler[i]);
        finish(i);
    }
}

/// Next-event estimation's paths (NeePath) for a stream's items in a scene that intersect_packet() serves
/// (packet_ready()), lane_width of them at a time, one a lane of a packet: each segment finds all their hits
/// in one query, then shades and scatters them one by one, their shadow rays tested together in one
/// occluded_packet query, and a finished path's lane takes the next item at once. (The books' estimator has
/// its own loop there, trace_stream_room.) Each path draws the numbers it would alone and meets the same
/// hits, so out[] and the stats are bit for bit those of trace_stream_of. Precondition: max_depth > 0.
template <class Path>
void trace_stream_packet(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end, int max_depth,
                         PathStats* stats, Color* out) {
    constexpr int W = lane_width;
    const int n = static_cast<int>(end - begin);
    TextureResources resources = scene.texture_resources();
    CameraRayQueue<> camera(stream, begin, end);
    int next = 0;
    Path path[W];
    PathSampler sampler[W];
    int item[W];
    RayPacket rays{};  // lanes without a path hold zeros: whatever they compute is never read
    DeferredShadow shadow[W];
    RayPacket shadow_rays{};
    alignas(lane_align) float shadow_t_max[W] = {};
    PacketHitLanes hits;
    // The shading points of the hits RoomLanes shades, in its rows (the direction and spawn columns unused).
    const RoomLanes room = RoomLanes::of(scene);
    LambertianLanes points{};
    // With only quad lights of solid colours, the light samples of the lanes RoomLanes shades are taken
    // in lanes too (QuadLightLanes).
    const bool lights_in_lanes = scene.lights.all_solid_quads();
    // The colour of the surface a shaded lane's hit is on (RoomLanes: Lambertian, a solid colour).
    auto albedo_of = [&](int lane) {
        const Material& m = scene.materials[room.item_material[static_cast<int>(hits.item[lane])]];
        return scene.textures[m.texture].color;
    };
    QuadLightLanes light_lanes{};
    auto start = [&](int lane) {
        if (next == n) return false;
        path[lane] = Path{};
        camera.next(&path[lane].ray, &sampler[lane]);
        item[lane] = next++;
        return true;
    };
    int active = 0;
    for (int lane = 0; lane < W; ++lane)
        if (start(lane)) active |= 1 << lane;
    while (active != 0) {
        for (int m = active; m != 0; m &= m - 1) {
            int lane = std::countr_zero(static_cast<unsigned>(m));
            path[lane].begin_segment(sampler[lane]);
            rays.set(lane, path[lane].ray);
        }
        const int found = scene.nearest_packet_hits(rays, &hits);
        LaneF index;
        typename LaneF::Mask quad_mask, box_mask;
        room.classify(hits, &index, &quad_mask, &box_mask);
        const int on_box = box_mask.bits() & active;
        const int shaded = (quad_mask.bits() & active) | on_box;
        const int front = shaded ? room.shade(rays, hits, index, quad_mask, box_mask, on_box != 0, points).bits() : 0;
        // The shading point RoomLanes found for a lane: the one shading_point_room() gives (its uv left 0:
        // only patterned textures read it, and such a material is not shaded in lanes).
        auto at_point = [&points](int lane, int front_bits) {
            ShadingPoint sp;
            sp.p = points.point(lane);
            sp.p_error = points.error(lane);
            sp.n = points.normal(lane);
            sp.front_face = (front_bits >> lane) & 1;
            return sp;
        };
        // A finished path hands its lane to the next item.
        auto finish = [&](int lane) {
            out[item[lane]] = path[lane].radiance;
            path[lane].add_stats(max_depth, stats);
            if (!start(lane)) active &= ~(1 << lane);
        };
        int shadowed = 0, deferred = 0, sampled = 0;
        for (int m = active; m != 0; m &= m - 1) {
            int lane = std::countr_zero(static_cast<unsigned>(m));
            Path& path_i = path[lane];
            const bool hit = (found >> lane) & 1;
            if (hit) path_i.hit = scene.packet_hit(hits, lane);
            if (path_i.end_segment(scene, hit)) {
                shadow[lane].pending = false;
                if (lights_in_lanes && ((shaded >> lane) & 1)) {
                    // Its light sample, scatter and spawn in lanes with the others' (below).
                    deferred |= 1 << lane;
                    if (path_i.draw_light(scene, max_depth, sampler[lane], albedo_of(lane), light_lanes, lane)) sampled |= 1 << lane;
                    continue;
                }
                if ((shaded >> lane) & 1) {
                    const ShadingPoint sp = at_point(lane, front);
                    path_i.template scatter_at<true>(scene, resources, max_depth, sampler[lane], sp,
                                                     room.item_material[static_cast<int>(hits.item[lane])], &shadow[lane]);
                } else {
                    path_i.template scatter<true>(scene, resources, max_depth, sampler[lane], &shadow[lane]);
                }
                if (shadow[lane].pending) {  // its radiance is not whole until the shadow ray is tested
                    shadowed |= 1 << lane;
                    shadow_rays.set(lane, shadow[lane].ray);
                    shadow_t_max[lane] = shadow[lane].t_max;
                    continue;
                }
            }
            if (path_i.done) finish(lane);
        }
        if (deferred != 0) {
            int light_front = 0, lit = 0;
            if (sampled) light_lanes.sample_and_spawn(points, &light_front, &lit);
            lit &= sampled;
            int turning = 0, lanes_shadowed = 0;
            for (int m = deferred; m != 0; m &= m - 1) {
                const int lane = std::countr_zero(static_cast<unsigned>(m));
                const bool goes_on = path[lane].draw_scatter(sampler[lane], albedo_of(lane), (lit >> lane) & 1, light_lanes,
                                                             lane, points, &shadow[lane]);
                if (shadow[lane].pending) lanes_shadowed |= 1 << lane;
                if (goes_on) turning |= 1 << lane;
                else if (!shadow[lane].pending) finish(lane);
            }
            if (lanes_shadowed != 0) {
                light_lanes.copy_shadow_rays(lanes_shadowed, shadow_rays, shadow_t_max);
                shadowed |= lanes_shadowed;
            }
            if (turning != 0) {
                points.scatter_and_spawn();
                for (int m = turning; m != 0; m &= m - 1) {
                    const int lane = std::countr_zero(static_cast<unsigned>(m));
                    path[lane].finish_lambertian(scene, at_point(lane, front), points.direction(lane), points.origin(lane), max_depth);
                    if (path[lane].done && !shadow[lane].pending) finish(lane);
                }
            }
        }
        if (shadowed == 0) continue;
        // The shadow rays, a packet at a time; each unblocked one adds its light as scatter() would have.
        int blocked = scene.occluded_packet(shadow_rays, shadow_t_max);
        for (int m = shadowed; m != 0; m &= m - 1) {
            int lane = std::countr_zero(static_cast<unsigned>(m));
            if (!((blocked >> lane) & 1)) path[lane].radiance += shadow[lane].contribution;
            if (path[lane].done) finish(lane);
        }
    }
}

/// The books' paths (BooksPath) for a stream's items in a scene that intersect_packet() serves
/// (packet_ready()), lane_width of them at a time as trace_stream_packet steps NeePath's, with the commonest
/// steps of a room in registers (room_lanes.h): a lane whose ray meets a quad or a box of the room that
/// RoomLanes shades (Lambertian, a solid colour) is shaded, scattered, spawned and weighted a register at a
/// time, its ray and throughput kept in the packet's lanes rather than in its BooksPath; only its two
/// numbers, its self-hit bookkeeping and its depth are taken a lane at a time. Every other lane (a light, a
/// ray that leaves, another material) takes BooksPath's own steps, its Lambertian direction and spawn
/// computed with the others' (LambertianLanes). Each path draws the same numbers and computes the same
/// operations as alone, so out[] and the stats are bit for bit those of trace_stream_of.
/// Precondition: max_depth > 0.
template <uint32_t K>
void trace_stream_room(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end, int max_depth,
                       PathStats* stats, Color* out) {
    using Path = BooksPath<K>;
    using F = LaneF;
    using Mask = typename F::Mask;
    constexpr int W = lane_width;
    const int n = static_cast<int>(end - begin);
    TextureResources resources = scene.texture_resources();
    CameraRayQueue<> camera(stream, begin, end);
    const RoomLanes room = RoomLanes::of(scene);
    int next = 0;
    Path path[W];
    PathSampler sampler[W];
    int item[W];
    // Each lane's ray and throughput: here, not in path[lane] (which holds them only during its own steps).
    RayPacket rays{};
    alignas(lane_align) float throughput[3][W] = {};
    LambertianLanes lanes{};
    DeferredLambertian deferred[W];
    PacketHitLanes hits;
    auto start = [&](int lane) {
        if (next == n) return false;
        path[lane] = Path{};
        camera.next(&path[lane].ray, &sampler[lane]);
        rays.set(lane, path[lane].ray);
        throughput[0][lane] = throughput[1][lane] = throughput[2][lane] = 1.0f;
        item[lane] = next++;
        return true;
    };
    auto to_path = [&](int lane) {
        Path& p = path[lane];
        p.ray.origin = Vec3(rays.ox[lane], rays.oy[lane], rays.oz[lane]);
        p.ray.direction = Vec3(rays.dx[lane], rays.dy[lane], rays.dz[lane]);
        p.throughput = Color(throughput[0][lane], throughput[1][lane], throughput[2][lane]);
    };
    auto from_path = [&](int lane) {
        rays.set(lane, path[lane].ray);
        for (int c = 0; c < 3; ++c) throughput[c][lane] = path[lane].throughput[c];
    };
    int active = 0;
    for (int lane = 0; lane < W; ++lane)
        if (start(lane)) active |= 1 << lane;
    while (active != 0) {
        for (int m = active; m != 0; m &= m - 1) {
            const int lane = std::countr_zero(static_cast<unsigned>(m));
            path[lane].begin_segment(sampler[lane]);
        }
        const int found = scene.nearest_packet_hits(rays, &hits);
        F index;
        Mask quad_mask, box_mask;
        room.classify(hits, &index, &quad_mask, &box_mask);
        const int on_box = box_mask.bits() & active;
        const int shaded = (quad_mask.bits() & active) | on_box;
        // A finished path hands its lane to the next item.
        auto finish = [&](int lane) {
            out[item[lane]] = path[lane].radiance;
            path[lane].add_stats(max_depth, stats);
            if (!start(lane)) active &= ~(1 << lane);
        };
        // The other lanes, a lane at a time.
        int lambertian = 0;
        for (int m = active & ~shaded; m != 0; m &= m - 1) {
            const int lane = std::countr_zero(static_cast<unsigned>(m));
            Path& p = path[lane];
            to_path(lane);
            const bool hit = (found >> lane) & 1;
            if (hit) p.hit = scene.packet_hit(hits, lane);
            if (p.end_segment(scene, hit) &&
                p.template scatter<true>(scene, resources, max_depth, sampler[lane], &lanes, lane, &deferred[lane])) {
                lambertian |= 1 << lane;
                continue;
            }
            if (p.done) finish(lane);
            else from_path(lane);
        }
        if ((shaded | lambertian) == 0) continue;
        // The lanes shaded in registers: their self-hit checks and their two numbers, then their shading.
        for (int m = shaded; m != 0; m &= m - 1) {
            const int lane = std::countr_zero(static_cast<unsigned>(m));
            const int i = static_cast<int>(hits.item[lane]);
            path[lane].self_hits.on_hit(room.item_instance[i], room.item_prim[i]);
            sampler[lane].start_dimension(sample_dimension::at(path[lane].depth, sample_dimension::scatter));
            const Vec2 u = sampler[lane].get2d();  // sample_scatter's draw
            lanes.ux[lane] = u.x, lanes.uy[lane] = u.y;
        }
        Mask front = quad_mask;
        if (shaded) front = room.shade(rays, hits, index, quad_mask, box_mask, on_box != 0, lanes);
        lanes.scatter_and_spawn();
        if (shaded) {
            int outward;
            const int absorbed = room.weigh_and_turn(lanes, index, quad_mask, box_mask, front, throughput, rays, &outward);
            for (int m = shaded; m != 0; m &= m - 1) {
                const int lane = std::countr_zero(static_cast<unsigned>(m));
                Path& p = path[lane];
                if ((absorbed >> lane) & 1) {
                    p.done = true;
                } else {
                    // A quad is planar: any return is an error. A box is closed: a return through its outer side.
                    const int i = static_cast<int>(hits.item[lane]);
                    const bool rehit_error = ((~on_box | outward) >> lane) & 1;
                    p.self_hits.on_leave_to(room.item_instance[i], room.item_prim[i], rehit_error);
                    if (++p.depth >= max_depth) p.done = true;
                }
                if (p.done) finish(lane);
            }
        }
        for (int m = lambertian; m != 0; m &= m - 1) {
            const int lane = std::countr_zero(static_cast<unsigned>(m));
            Path& p = path[lane];
            p.finish_lambertian(scene, deferred[lane], lanes.normal(lane), lanes.direction(lane), lanes.origin(lane), max_depth);
            if (p.done) finish(lane);
            else from_path(lane);
        }
    }
}

/// The books' loop for a stream's items (see trace_stream_of).
template <uint32_t K, class Intersect>
void trace_stream_with(const CompiledScene& scene, Intersect&& intersect, const SampleStream& stream, int64_t begin, int64_t end,
                       int max_depth, PathStats* stats, Color* out) {
    trace_stream_of<BooksPath<K>>(scene, intersect, stream, begin, end, max_depth, stats, out);
}

/// Next-event estimation for a stream's items: the books' loop in a scene without lights, as
/// trace_path_nee_with.
template <uint32_t K, class Intersect>
void trace_stream_nee_with(const CompiledScene& scene, Intersect&& intersect, const SampleStream& stream, int64_t begin,
                           int64_t end, int max_depth, PathStats* stats, Color* out) {
    if (scene.lights.empty())
        trace_stream_of<BooksPath<K>>(scene, intersect, stream, begin, end, max_depth, stats, out);
    else
        trace_stream_of<NeePath<K>>(scene, intersect, stream, begin, end, max_depth, stats, out);
}

/// The table {make(K) for every K below kernel_feature::count}, indexed by K: `make` takes K as a
/// std::integral_constant and returns that kernel's function.
template <class Function, class Make, uint32_t... K>
constexpr std::array<Function, sizeof...(K)> kernel_table(Make make, std::integer_sequence<uint32_t, K...>) {
    return {make(std::integral_constant<uint32_t, K>{})...};
}
template <class Function, class Make>
constexpr std::array<Function, kernel_feature::count> kernel_table(Make make) {
    return kernel_table<Function>(make, std::make_integer_sequence<uint32_t, kernel_feature::count>{});
}

/// `Kernel<K>::trace` (the books' loop) for every K.
template <template <uint32_t> class Kernel>
constexpr std::array<PathKernel, kernel_feature::count> path_kernel_table() {
    return kernel_table<PathKernel>([](auto k) { return &Kernel<k>::trace; });
}
/// The same for next-event estimation, `Kernel<K>::trace_nee`: compiled only for the K with emission,
/// the books' loop standing for the others (a scene without lights has nothing to sample).
template <template <uint32_t> class Kernel>
constexpr std::array<PathKernel, kernel_feature::count> nee_kernel_table() {
    return kernel_table<PathKernel>([](auto k) -> PathKernel {
        if constexpr ((k & kernel_feature::emission) != 0) return &Kernel<k | kernel_feature::emission>::trace_nee;
        else return &Kernel<k>::trace;
    });
}
/// The stream kernels of both estimators, as the two tables above.
template <template <uint32_t> class Kernel>
constexpr std::array<PathStreamKernel, kernel_feature::count> stream_kernel_table() {
    return kernel_table<PathStreamKernel>([](auto k) { return &Kernel<k>::trace_stream; });
}
template <template <uint32_t> class Kernel>
constexpr std::array<PathStreamKernel, kernel_feature::count> stream_nee_kernel_table() {
    return kernel_table<PathStreamKernel>([](auto k) -> PathStreamKernel {
        if constexpr ((k & kernel_feature::emission) != 0) return &Kernel<k | kernel_feature::emission>::trace_stream_nee;
        else return &Kernel<k>::trace_stream;
    });
}

}  // namespace glint
