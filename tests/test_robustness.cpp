// Numerical robustness: spawned rays never re-hit the surface they leave, closed shapes never leak, hit
// points lie on their surfaces (so position-dependent textures see the right side), and no built-in scene
// produces a non-finite, negative or self-intersecting sample.
#include "test_util.h"

#include "geometry/spawn.h"
#include "integrator/path_kernel.h"
#include "integrator/path_tracer.h"
#include "math/sampling.h"
#include "scene/builtin_scenes.h"

#include <cmath>

using namespace glint;
using glint::test::compile_ok;
using glint::test::make_ray;

namespace {

/// 10^u for u uniform in [lo, hi): magnitudes spread evenly over many decades.
float log_uniform(Rng& rng, float lo_exp, float hi_exp) {
    return std::pow(10.0f, lo_exp + (hi_exp - lo_exp) * rng.next_float());
}

Vec3 random_direction(Rng& rng) { return sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float())); }

/// A random point whose coordinates' magnitudes spread over 1e-6 .. 1e6, with random signs.
Vec3 random_position(Rng& rng) {
    Vec3 p;
    for (int i = 0; i < 3; ++i) p[i] = (rng.next_float() < 0.5f ? -1.0f : 1.0f) * log_uniform(rng, -6.0f, 6.0f);
    return p;
}

enum class Kind { sphere, quad, box, plane, sphere_instance, box_instance, quad_instance, moving_sphere };
const char* kind_name(Kind k) {
    const char* names[] = {"sphere", "quad", "box", "plane", "rotated scaled sphere", "rotated scaled box",
                           "rotated scaled quad", "moving sphere"};
    return names[static_cast<int>(k)];
}

/// One primitive of the given kind, its size and position drawn log-uniformly; `center` receives a point
/// inside it (or on it, for planar ones) to aim at, `size` its scale.
Scene random_primitive_scene(Kind kind, Rng& rng, Vec3* center, float* size, Vec3* motion) {
    Scene s;
    uint32_t m = add_lambertian(s, Color(0.5f));
    Vec3 c = random_position(rng);
    // Sizes from 1e-6 to 1e6, but at least 1e-5 of the distance from the origin (about 170 ulps of the
    // coordinates): smaller shapes are not representable in single precision where they are placed.
    float smallest = std::log10(std::fmax(1e-6f, 1e-5f * max_component(abs(c))));
    float r = log_uniform(rng, smallest, 6.0f);
    *size = r;
    *center = c;
    *motion = Vec3(0.0f);
    Object object{SphereShape{DVec3(c), r, std::nullopt}, m};
    bool instanced = kind == Kind::sphere_instance || kind == Kind::box_instance || kind == Kind::quad_instance;
    Vec3 local = instanced ? Vec3(0.0f) : c;
    switch (kind) {
        case Kind::sphere:
        case Kind::sphere_instance: object.shape = SphereShape{DVec3(local), r, std::nullopt}; break;
        case Kind::quad:
        case Kind::quad_instance: {
            Vec3 u = r * random_direction(rng), v = r * (0.2f + rng.next_float()) * random_direction(rng);
            object.shape = QuadShape{DVec3(local - 0.5f * (u + v)), u, v};
            break;
        }
        case Kind::box:
        case Kind::box_instance: {
            Vec3 half(r * (0.1f + rng.next_float()), r * (0.1f + rng.next_float()), r * (0.1f + rng.next_float()));
            object.shape = BoxShape{DVec3(local - half), DVec3(local + half)};
            break;
        }
        case Kind::plane: object.shape = PlaneShape{DVec3(c), random_direction(rng)}; break;
        case Kind::moving_sphere:
            // Moving by up to a few radii over the shutter; rays sample times in [0, 1).
            *motion = 3.0f * r * random_direction(rng);
            object.shape = SphereShape{DVec3(c), r, DVec3(c) + DVec3(*motion)};
            break;
    }
    if (!instanced) {
        s.groups[0].objects.push_back(object);
        return s;
    }
    uint32_t g = s.add_group("placed");
    s.groups[g].objects.push_back(object);
    Vec3 scale(0.2f + 2.0f * rng.next_float(), 0.2f + 2.0f * rng.next_float(), 0.2f + 2.0f * rng.next_float());
    s.groups[0].instances.push_back({g,
                                     {{TransformStep::Kind::scale, DVec3(scale), 0.0},
                                      {TransformStep::Kind::rotate, DVec3(random_direction(rng)), 360.0 * rng.next_float()},
                                      {TransformStep::Kind::translate, DVec3(c), 0.0}}});
    *size = r * std::fmin(scale.x, std::fmin(scale.y, scale.z));
    return s;
}

}  // namespace

// From hits on every kind of primitive, at sizes and positions spread over twelve decades, rays spawned
// with offset_ray_origin() in random directions on either side: those leaving a convex or planar surface
// outwards must hit nothing, as there is nothing else in the scene. (Rays entering a closed shape may
// legitimately hit it again, at its far side; that they never slip out is the trap test's business.)
TEST(Robustness, SpawnedRaysNeverReHitTheSurfaceTheyLeave) {
    const Kind kinds[] = {Kind::sphere,          Kind::quad,         Kind::box,           Kind::plane,
                          Kind::sphere_instance, Kind::box_instance, Kind::quad_instance, Kind::moving_sphere};
    // Without recentring, the primitives keep their far-away coordinates in float: the hardest case for the
    // error bounds. With it (the default), they are moved near the render origin first.
    for (bool recentre : {false, true})
    for (Kind kind : kinds) {
        Rng rng(2024 + recentre, static_cast<uint64_t>(kind));
        int spawned = 0, self_hits = 0, naive_self_hits = 0, scenes = 0;
        while (spawned < 100000) {
            Vec3 world_center, motion;
            float size;
            Scene s = random_primitive_scene(kind, rng, &world_center, &size, &motion);
            CompileOptions options;
            options.recentre = recentre;
            Result<CompiledScene> compiled = compile_scene(s, options);
            ASSERT_TRUE(compiled.ok()) << compiled.error();
            const CompiledScene& c = *compiled;
            Vec3 center = to_float(DVec3(world_center) - c.render_origin);
            ++scenes;
            bool closed = kind != Kind::quad && kind != Kind::plane && kind != Kind::quad_instance;
            for (int i = 0; i < 100; ++i) {
                // A ray from a few sizes away aimed near the centre.
                float time = rng.next_float();  // a moving sphere is at center + time * motion
                Vec3 at = center + time * motion;
                Vec3 origin = at + 4.0f * size * random_direction(rng);
                Vec3 target = at + 0.3f * size * random_direction(rng);
                Ray ray = make_ray(origin, safe_normalize(target - origin), time);
                Hit hit;
                if (!c.intersect(ray, 0.0f, infinity, &hit)) continue;
                uint32_t material;
                ShadingPoint sp = c.shading_point(ray, hit, &material);
                // Half the new directions reflect (stay on the arrival side), half transmit.
                Vec3 d = random_direction(rng);
                if ((dot(d, sp.n) > 0.0f) != (i % 2 == 0)) d = -d;
                Ray next = make_ray(offset_ray_origin(sp.p, sp.p_error, sp.n, d), d, time);
                Hit again;
                bool hit_again = c.intersect(next, 0.0f, infinity, &again);
                bool outward = (dot(d, sp.n) > 0.0f) == sp.front_face;
                if (!closed || outward) {
                    ++spawned;
                    self_hits += hit_again;
                    // The same ray from the unadjusted hit point: what the test would see without the offset.
                    naive_self_hits += c.intersect(make_ray(sp.p, d, time), 0.0f, infinity, &again);
                }
            }
        }
        EXPECT_EQ(self_hits, 0) << kind_name(kind) << ": " << spawned << " rays from " << scenes << " scenes"
                                << (recentre ? "" : ", not recentred");
        // The test can fail: without the offset, curved and transformed surfaces are re-hit. (Points on
        // untransformed quads, boxes and axis-aligned planes are exact, and their tests reject t = 0.)
        if (!recentre && (kind == Kind::sphere || kind == Kind::sphere_instance || kind == Kind::quad_instance)) {
            EXPECT_GT(naive_self_hits, 1000) << kind_name(kind);
        }
    }
}

namespace {

/// Random walks inside a closed convex shape, `rays` segments in all: each starts at a random interior
/// point, and its segments are aimed in turn at a random point of the shape's edges or corners
/// (`edge_point`) and at a random interior point, so that every segment runs inside the shape and must end on
/// its wall. Returns how many segments found no wall.
/// `normals_inward`: the walls face the inside (a room of quads), so a hit on a wall's back means the ray
/// came from outside; otherwise (a box, a sphere) a hit on its front does.
int count_escapes(const CompiledScene& c, Rng& rng, int rays, Vec3 (*inside)(Rng&), Vec3 (*edge_point)(Rng&),
                  const Transform& render_from_object, bool normals_inward = false) {
    int escapes = 0;
    const int bounces = 8;
    for (int traced = 0; traced < rays;) {
        Vec3 p = render_from_object.point(inside(rng));
        ShadingPoint wall;  // unset for the first segment, which starts at an interior point
        for (int b = 0; b < bounces && traced < rays; ++b, ++traced) {
            Vec3 target = render_from_object.point(b % 2 == 0 ? edge_point(rng) : inside(rng));
            // From a wall, an edge of that same wall would make the ray run along it: such a ray is as likely
            // to leave as not, and a scattered ray has no chance of being exactly tangent, so aim elsewhere.
            for (int tries = 0; b > 0 && dot(safe_normalize(target - p), wall.n) < 1e-3f && tries < 1000; ++tries)
                target = render_from_object.point(b % 2 == 0 ? edge_point(rng) : inside(rng));
            Vec3 d = safe_normalize(target - p);
            Ray ray = make_ray(b == 0 ? p : offset_ray_origin(p, wall.p_error, wall.n, d), d);
            Hit hit;
            if (!c.intersect(ray, 0.0f, infinity, &hit)) {
                ++escapes;
                ++traced;
                break;
            }
            uint32_t material;
            wall = c.shading_point(ray, hit, &material);
            if (wall.front_face != normals_inward) {  // reached the wall from outside: the ray had got out
                ++escapes;
                ++traced;
                break;
            }
            p = wall.p;
        }
    }
    return escapes;
}

Vec3 inside_unit_box(Rng& rng) { return Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 2.0f - 1.0f; }
Vec3 unit_box_edge(Rng& rng) {
    // A point on one of the 12 edges, or one of the 8 corners one time in four.
    Vec3 p(rng.next_float() < 0.5f ? -1.0f : 1.0f, rng.next_float() < 0.5f ? -1.0f : 1.0f,
           rng.next_float() < 0.5f ? -1.0f : 1.0f);
    if (rng.next_float() < 0.75f) p[rng.next_u32() % 3] = 2.0f * rng.next_float() - 1.0f;
    return p;
}
Vec3 inside_unit_sphere(Rng& rng) {
    return random_direction(rng) * std::cbrt(rng.next_float()) * 0.999f;
}
Vec3 on_unit_sphere(Rng& rng) { return random_direction(rng); }

}  // namespace

// Closed boxes (one primitive, or six quads a user put together) and spheres, plain and transformed: random
// walks of a million segments started inside never get out, though half the segments aim at edges and
// corners.
TEST(Robustness, ClosedBoxesAndSpheresTrapAMillionRaysStartedInside) {
    enum class Shape { box, quads, sphere };
    struct Case {
        const char* name;
        Shape shape;
        std::vector<TransformStep> placement;
    };
    const std::vector<TransformStep> rotated = {{TransformStep::Kind::rotate, DVec3(1, 2, 3), 37.0},
                                                {TransformStep::Kind::translate, DVec3(3, -2, 7), 0.0}};
    const Case cases[] = {
        {"axis-aligned box", Shape::box, {}},
        {"rotated box", Shape::box, rotated},
        {"cube of six separate quads", Shape::quads, {}},
        {"rotated cube of six separate quads", Shape::quads, rotated},
        {"cube of six quads rotated in their own coordinates", Shape::quads, {}},
        {"sphere", Shape::sphere, {}},
        {"scaled, rotated sphere", Shape::sphere,
         {{TransformStep::Kind::scale, DVec3(2, 0.5, 1), 0.0}, {TransformStep::Kind::rotate, DVec3(0, 1, 1), 60.0},
          {TransformStep::Kind::translate, DVec3(100, 50, -20), 0.0}}},
    };
    for (const Case& k : cases) {
        Scene s;
        uint32_t g = s.add_group("shape");
        uint32_t m = add_lambertian(s, Color(0.5f));
        if (k.shape == Shape::sphere) {
            s.groups[g].objects.push_back({SphereShape{DVec3(0), 1.0f, std::nullopt}, m});
        } else if (k.shape == Shape::box) {
            s.groups[g].objects.push_back({BoxShape{DVec3(-1), DVec3(1)}, m});
        } else {
            // The faces a user would write for a closed room, normals inward: corners shared exactly, edges
            // computed twice.
            // The third case writes the rotation into the quads themselves (as a user might), not an instance.
            bool own = std::string(k.name).find("own coordinates") != std::string::npos;
            Transform turn = own ? make_transform(rotated).to_float() : Transform::identity();
            auto corner = [&](Vec3 p) { return DVec3(turn.point(p)); };
            const Vec3 x = turn.vector(Vec3(2, 0, 0)), y = turn.vector(Vec3(0, 2, 0)), z = turn.vector(Vec3(0, 0, 2));
            for (QuadShape q : {QuadShape{corner(Vec3(-1)), x, y}, QuadShape{corner(Vec3(-1, -1, 1)), y, x},
                                QuadShape{corner(Vec3(-1)), y, z}, QuadShape{corner(Vec3(1, -1, -1)), z, y},
                                QuadShape{corner(Vec3(-1)), z, x}, QuadShape{corner(Vec3(-1, 1, -1)), x, z}})
                s.groups[g].objects.push_back({q, m});
        }
        s.groups[0].instances.push_back({g, k.placement});
        CompiledScene c = compile_ok(s);
        Rng rng(77, static_cast<uint64_t>(k.shape));
        // The compiled scene works in render space, world space moved by render_origin.
        bool own_coordinates = std::string(k.name).find("own coordinates") != std::string::npos;
        Transform render_from_object =
            then(make_transform(own_coordinates ? rotated : k.placement), DTransform::translate(-c.render_origin)).to_float();
        int escapes = k.shape == Shape::sphere
                          ? count_escapes(c, rng, 1000000, inside_unit_sphere, on_unit_sphere, render_from_object)
                          : count_escapes(c, rng, 1000000, inside_unit_box, unit_box_edge, render_from_object,
                                          k.shape == Shape::quads);
        EXPECT_EQ(escapes, 0) << k.name;
    }
}

namespace {

/// The checker cell of x computed in extended precision, where k * size is exact: floor(x / size) corrected.
long exact_cell(long double x, long double size) {
    long double k = std::floor(x / size);
    if (k * size > x) k -= 1;
    if ((k + 1) * size <= x) k += 1;
    return static_cast<long>(k);
}

struct CheckerCount {
    int checked = 0, skipped = 0, wrong = 0;
};

/// Looks at a checkered plane (point, normal in the group's space, placed by `placement`) through a camera
/// above it; for every primary ray, compares the colour the renderer's hit takes with the parity of the
/// cell of the exact intersection (long double, from the exact transform of the described plane). Samples
/// whose exact point lies within 1e-4 cells (or a few ulps of its distance) of a cell wall other than the
/// plane itself are skipped.
CheckerCount check_checker_plane(Vec3 point, Vec3 normal, const std::vector<TransformStep>& placement) {
    const float size = 0.32f;
    const Color even(0.2f, 0.3f, 0.1f), odd(0.9f);
    Scene s;
    Texture t{TextureType::checker};
    t.scale = size;
    t.even = even;
    t.odd = odd;
    uint32_t m = s.add_material({MaterialType::lambertian, s.add_texture({"checker", t, "", 1, 0})});
    uint32_t g = s.add_group("floor");
    s.groups[g].objects.push_back({PlaneShape{DVec3(point), normal}, m});
    s.groups[0].instances.push_back({g, placement});
    Transform world_from_group = make_transform(placement).to_float();
    Vec3 world_point = world_from_group.point(point);
    s.camera.look_from = DVec3(world_point + Vec3(13, 2, 3));
    s.camera.look_at = DVec3(world_point);
    s.camera.vfov = 20.0f;
    CompiledScene c = compile_ok(s);
    Camera cam = make_camera(s.camera, 400, 225);

    // The exact plane: the transform's float entries taken as exact, applied in long double.
    using LVec = std::array<long double, 3>;
    LVec P{}, N{};
    Vec3 n_world = world_from_group.normal(normal);
    for (int i = 0; i < 3; ++i) {
        P[i] = world_from_group.translation[i];
        for (int j = 0; j < 3; ++j) P[i] += static_cast<long double>(world_from_group.linear[j][i]) * point[j];
        N[i] = n_world[i];
    }
    int aligned_axis = plane_axis(Plane{Vec3(0.0f), safe_normalize(n_world)});

    CheckerCount count;
    Rng rng(5, 6);
    TextureResources resources = c.texture_resources();
    for (int y = 0; y < 225; ++y)
        for (int x = 0; x < 400; ++x) {
            Ray ray = generate_ray(cam, Vec2(x + rng.next_float(), y + rng.next_float()), Vec2(0.5f), 0.0f);
            Hit hit;
            if (!c.intersect(ray, 0.0f, infinity, &hit)) continue;
            uint32_t material;
            ShadingPoint sp = c.shading_point(ray, hit, &material);
            Color got = eval_texture(c.textures[c.materials[material].texture], resources, sp.uv, sp.p);

            long double num = 0, den = 0;
            for (int i = 0; i < 3; ++i) {
                num += (P[i] - ray.origin[i]) * N[i];
                den += static_cast<long double>(ray.direction[i]) * N[i];
            }
            long double th = num / den;
            long sum = 0;
            bool ambiguous = false;
            for (int i = 0; i < 3; ++i) {
                long double xi = i == aligned_axis ? P[i] : ray.origin[i] + th * ray.direction[i];
                long cell = exact_cell(xi, size);
                long double to_wall = std::fmin(xi - cell * static_cast<long double>(size),
                                                (cell + 1) * static_cast<long double>(size) - xi);
                // A computed hit point is good to a few ulps of its distance along the ray, over the cosine of
                // incidence: at grazing angles, any rounding of the plane slides the hit along it.
                long double tolerance =
                    1e-4L * size + 1e-6L * (std::fabs(th) + std::fabs(ray.origin[i])) / std::fabs(den);
                if (i != aligned_axis && to_wall < tolerance) ambiguous = true;
                sum += cell;
            }
            if (ambiguous) {
                ++count.skipped;
                continue;
            }
            ++count.checked;
            Color want = (sum & 1) == 0 ? even : odd;
            count.wrong += got != want;
        }
    return count;
}

}  // namespace

// The bouncing-spheres floor (a 3-D checker on y = 0) lost contrast when hit points landed a few ulps
// below y = 0, inside the other cell layer. Hits on planes are re-projected onto them, exactly along an
// axis-aligned normal, and the checker finds the exact cell, so each takes the colour of its true position.
TEST(Robustness, CheckeredPlanesTakeTheTileColourOfTheExactHitPoint) {
    struct Case {
        const char* name;
        Vec3 point, normal;
        std::vector<TransformStep> placement;
    };
    const Case cases[] = {
        {"y = 0", Vec3(0), Vec3(0, 1, 0), {}},
        {"y = 0.96 (three cells up, on a cell wall)", Vec3(0, 0.96f, 0), Vec3(0, 1, 0), {}},
        {"y = -0.32", Vec3(0, -0.32f, 0), Vec3(0, 1, 0), {}},
        {"y = 1.6 (scaled normal)", Vec3(3, 1.6f, -2), Vec3(0, 5, 0), {}},
        {"x = 0.64, seen sideways", Vec3(0.64f, 0, 0), Vec3(1, 0, 0), {}},
        {"tilted", Vec3(0.1f, 0.5f, -0.2f), Vec3(0.3f, 1.0f, 0.2f), {}},
        {"y = 0 instanced, translated to y = 0.96", Vec3(0), Vec3(0, 1, 0),
         {{TransformStep::Kind::translate, DVec3(0, 0.96f, 0), 0.0f}}},
        {"y = 0 instanced, rotated and translated", Vec3(0), Vec3(0, 1, 0),
         {{TransformStep::Kind::rotate, DVec3(1, 0, 1), 20.0f}, {TransformStep::Kind::translate, DVec3(1, 2, 3), 0.0f}}},
    };
    for (const Case& k : cases) {
        CheckerCount count = check_checker_plane(k.point, k.normal, k.placement);
        EXPECT_EQ(count.wrong, 0) << k.name << ": of " << count.checked << " checked";
        EXPECT_GT(count.checked, 50000) << k.name << ": " << count.skipped << " skipped as ambiguous";
    }
}

// A census of every built-in scene: no non-finite (dropped), negative or self-intersecting sample.
TEST(Robustness, EveryBuiltinSceneAt64SamplesIsFiniteNonNegativeAndFreeOfSelfHits) {
    for (const BuiltinScene& b : builtin_scenes()) {
        Scene s = b.make();
        int width = 64, height = std::max(1, 64 * s.defaults.height / s.defaults.width);
        RenderState state = test::render_scene(s, width, height, 64);
        EXPECT_EQ(state.film.dropped_samples(), 0u) << b.name;
        EXPECT_EQ(state.film.negative_samples(), 0u) << b.name;
        EXPECT_EQ(state.self_hits, 0u) << b.name;
        EXPECT_EQ(state.film.total_samples(), static_cast<uint64_t>(width) * height * 64) << b.name;
    }
}

// The census above counts self-hits through PathStats; this proves the count can fail. A query that hands
// a path back the primitive it has just left (on every other segment) is a self-intersection each time the
// path left that primitive outwards: any way from the plane, away from the centre from the sphere (the
// answers knock paths about, and some go on from inside). The honest query's paths count none.
TEST(Robustness, PathStatsCountEverySegmentThatComesBackToTheSurfaceItLeft) {
    Scene s;
    const uint32_t m = add_lambertian(s, Color(0.5f));
    const Vec3 centre(0, 1, 0);
    s.groups[0].objects.push_back({SphereShape{DVec3(centre), 1.0f, std::nullopt}, m});
    s.groups[0].objects.push_back({PlaneShape{DVec3(0), Vec3(0, 1, 0)}, m});
    s.camera.look_from = DVec3(0, 2, 8);
    s.camera.look_at = DVec3(0, 0.8, 0);
    s.camera.vfov = 40.0f;
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.planes.size(), 1u);
    ASSERT_EQ(c.render_origin, DVec3(0));  // render space is the description's: the centre stays where it is
    Camera cam = make_camera(s.camera, 64, 64, c.render_origin);
    uint64_t outward_from_sphere = 0, inward_into_sphere = 0, from_plane = 0;
    PathStats honest, faulty;
    for (uint64_t item = 0; item < 4 * 64 * 64; ++item) {  // four samples a pixel
        const uint64_t pixel = item / 4, sample = item % 4;
        // The same path through either query: its sampler, and the camera ray drawn from it.
        auto trace = [&](auto&& query, PathStats* stats) {
            PathSampler sampler(SamplerKind::random, 7, pixel, sample);
            Ray ray = camera_ray(cam, static_cast<int>(pixel % 64), static_cast<int>(pixel / 64), sampler);
            trace_path_with<kernel_feature::all>(c, query, ray, 8, sampler, stats);
        };
        trace([&](const Ray& r, Hit* hit) { return c.intersect(r, 0.0f, infinity, hit); }, &honest);
        int segment = 0;
        Hit last;
        bool has_last = false;
        auto query = [&](const Ray& r, Hit* hit) {
            if (++segment % 2 == 0 && has_last) {  // the primitive the ray leaves, again
                *hit = last;
                if (last.instance == plane_hit)
                    ++from_plane;
                else
                    ++(dot(r.direction, r.origin - centre) > 0.0f ? outward_from_sphere : inward_into_sphere);
                return true;
            }
            has_last = c.intersect(r, 0.0f, infinity, hit);
            last = *hit;
            return has_last;
        };
        trace(query, &faulty);
    }
    EXPECT_EQ(honest.self_hits, 0u);
    EXPECT_GT(outward_from_sphere, 1000u);
    EXPECT_GT(inward_into_sphere, 100u);
    EXPECT_GT(from_plane, 1000u);
    EXPECT_EQ(faulty.self_hits, outward_from_sphere + from_plane)
        << outward_from_sphere << " outward from the sphere, " << inward_into_sphere << " inward, " << from_plane
        << " from the plane";
}
