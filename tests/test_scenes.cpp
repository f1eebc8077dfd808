#include "test_util.h"
#include <cstring>

#include "integrator/room_lanes.h"
#include "render/render.h"
#include "scene/builtin_scenes.h"

using namespace glint;
using glint::test::compile_ok;

namespace {

/// Spheres of the root group with the given radius, in order.
std::vector<const Object*> spheres_of_radius(const Group& g, float radius) {
    std::vector<const Object*> out;
    for (const Object& o : g.objects)
        if (const auto* s = std::get_if<SphereShape>(&o.shape); s && s->radius == radius) out.push_back(&o);
    return out;
}

Color albedo_of(const Scene& s, const Object& o) { return s.textures[s.materials[o.material].params.texture].params.color; }

void expect_vec(Vec3 got, double x, double y, double z, double tol = 1e-5) {
    EXPECT_NEAR(got.x, x, tol);
    EXPECT_NEAR(got.y, y, tol);
    EXPECT_NEAR(got.z, z, tol);
}

}  // namespace

// Rows copied from ../shared/book/cover_spheres.csv (a, b, centre, material, parameters).
TEST(BookLayouts, CoverGridMatchesTheBooksRandomStream) {
    Scene s = *make_builtin_scene("cover");
    std::vector<const Object*> grid = spheres_of_radius(s.groups[0], 0.2f);
    ASSERT_EQ(grid.size(), 483u);
    int lambertian = 0, metal = 0, glass = 0;
    for (const Object* o : grid) {
        switch (s.materials[o->material].params.type) {
            case MaterialType::lambertian: ++lambertian; break;
            case MaterialType::metal: ++metal; break;
            case MaterialType::dielectric: ++glass; break;
            default: break;
        }
    }
    EXPECT_EQ(lambertian, 392);
    EXPECT_EQ(metal, 63);
    EXPECT_EQ(glass, 28);
    EXPECT_EQ(spheres_of_radius(s.groups[0], 1.0f).size(), 3u);
    // -11,-11,-10.295210698945448,0.2,-10.6450553660281,metal,0.59877568460069597,0.95582367875613272,0.89922001655213535,0.16761137777939439
    const Object& first = *grid[0];
    expect_vec(std::get<SphereShape>(first.shape).center, -10.295210698945448, 0.2, -10.6450553660281);
    EXPECT_EQ(s.materials[first.material].params.type, MaterialType::metal);
    expect_vec(albedo_of(s, first), 0.59877568460069597, 0.95582367875613272, 0.89922001655213535);
    EXPECT_NEAR(s.materials[first.material].params.fuzz, 0.16761137777939439, 1e-6);
    // -11,-10,-10.501427040016278,0.2,-9.7500027603935457,lambertian,0.33421373454495618,0.59882958729871127,0.24509608072247305
    expect_vec(std::get<SphereShape>(grid[1]->shape).center, -10.501427040016278, 0.2, -9.7500027603935457);
    expect_vec(albedo_of(s, *grid[1]), 0.33421373454495618, 0.59882958729871127, 0.24509608072247305);
    // -11,1,-10.867105986783281,0.2,1.8281154279597103,dielectric,1.5
    bool found_glass = false;
    for (const Object* o : grid) {
        Vec3 c = std::get<SphereShape>(o->shape).center;
        if (std::fabs(c.x - -10.867105986783281) < 1e-5 && std::fabs(c.z - 1.8281154279597103) < 1e-5) {
            found_glass = true;
            EXPECT_EQ(s.materials[o->material].params.type, MaterialType::dielectric);
            EXPECT_FLOAT_EQ(s.materials[o->material].params.eta, 1.5f);
        }
    }
    EXPECT_TRUE(found_glass);
    // 10,10,10.547971142642201,0.2,10.416230813739821,lambertian,0.0019927751580631802,0.38925773163881977,0.17954751492354906
    expect_vec(std::get<SphereShape>(grid.back()->shape).center, 10.547971142642201, 0.2, 10.416230813739821);
    expect_vec(albedo_of(s, *grid.back()), 0.0019927751580631802, 0.38925773163881977, 0.17954751492354906);
}

TEST(BookLayouts, BouncingSpheresMoveUpwardOnlyTheLambertianOnes) {
    Scene s = *make_builtin_scene("bouncing-spheres");
    std::vector<const Object*> grid = spheres_of_radius(s.groups[0], 0.2f);
    int moving = 0;
    for (const Object* o : grid) {
        const SphereShape& sp = std::get<SphereShape>(o->shape);
        if (!sp.center1) continue;
        ++moving;
        EXPECT_EQ(s.materials[o->material].params.type, MaterialType::lambertian);
        EXPECT_EQ(sp.center1->x, sp.center.x);
        EXPECT_GE(sp.center1->y, sp.center.y);
        EXPECT_LT(sp.center1->y, sp.center.y + 0.5f);
    }
    EXPECT_GT(moving, 300);
    EXPECT_LT(moving, static_cast<int>(grid.size()));
}

// Rows copied from ../shared/book/final_random.csv.
TEST(BookLayouts, FinalSceneBoxesAndClusterMatchTheBooksRandomStream) {
    Scene s = *make_builtin_scene("final");
    const Group* boxes = nullptr;
    const Group* cluster = nullptr;
    for (const Group& g : s.groups) {
        if (g.name == "ground boxes") boxes = &g;
        if (g.name == "sphere cluster") cluster = &g;
    }
    ASSERT_TRUE(boxes && cluster);
    ASSERT_EQ(boxes->objects.size(), 400u);
    ASSERT_EQ(cluster->objects.size(), 1000u);
    auto box = [&](int k) { return std::get<BoxShape>(boxes->objects[k].shape); };
    // ground_box,0,0,-1000,0,-1000,-900,85.01877167634666,-900
    expect_vec(box(0).min, -1000, 0, -1000);
    expect_vec(box(0).max, -900, 85.01877167634666, -900, 1e-4);
    // ground_box,7,8,-300,0,-200,-200,66.656365267932415,-100
    expect_vec(box(7 * 20 + 8).max, -200, 66.656365267932415, -100, 1e-4);
    // ground_box,19,19,900,0,900,1000,45.25602350383997,1000
    expect_vec(box(399).max, 1000, 45.25602350383997, 1000, 1e-4);
    auto centre = [&](int k) { return std::get<SphereShape>(cluster->objects[k].shape).center; };
    // cluster_sphere,0,,159.10098464693874,102.57950154365972,1.5625719632953405,10
    expect_vec(centre(0), 159.10098464693874, 102.57950154365972, 1.5625719632953405, 1e-4);
    // cluster_sphere,598,,3.7811415921896696,9.2768344050273299,155.24581507779658,10
    expect_vec(centre(598), 3.7811415921896696, 9.2768344050273299, 155.24581507779658, 1e-4);
    // cluster_sphere,999,,93.040742645971477,37.300168268848211,102.4404611508362,10
    expect_vec(centre(999), 93.040742645971477, 37.300168268848211, 102.4404611508362, 1e-4);
}

TEST(BuiltinScenes, FloorsArePlanesNotHugeSpheres) {
    for (const char* name : {"cover", "three-spheres", "bouncing-spheres", "perlin-spheres", "simple-light"}) {
        Scene s = *make_builtin_scene(name);
        bool has_plane = false;
        for (const Object& o : s.groups[0].objects) {
            has_plane |= std::holds_alternative<PlaneShape>(o.shape);
            if (const auto* sp = std::get_if<SphereShape>(&o.shape)) {
                EXPECT_LT(sp->radius, 100.0f) << name;
            }
        }
        EXPECT_TRUE(has_plane) << name;
    }
}

TEST(BuiltinScenes, EveryOneRendersSmallWithoutNaNAndNotBlack) {
    ASSERT_EQ(builtin_scenes().size(), 12u);
    for (const BuiltinScene& b : builtin_scenes()) {
        SCOPED_TRACE(std::string(b.name));
        Scene scene = *make_builtin_scene(b.name);
        EXPECT_EQ(scene.name, b.name);
        EXPECT_EQ(compile_ok(scene).warnings.size(), 0u);
        RenderState state = glint::test::render_scene(scene, 32, 18, 4);
        EXPECT_EQ(state.film.dropped_samples(), 0u);
        double sum = 0;
        for (float v : state.film.linear_rgb()) {
            ASSERT_TRUE(std::isfinite(v));
            sum += v;
        }
        EXPECT_GT(sum, 0.0);
        EXPECT_EQ(state.film.total_samples(), 32u * 18u * 4u);
    }
}

TEST(BuiltinScenes, MissingTextureFileIsAWarningAndMagenta) {
    Scene s = *make_builtin_scene("earth");
    s.textures[0].image_path = "/nonexistent/earth.jpg";
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_NE(c.warnings[0].find("/nonexistent/earth.jpg"), std::string::npos);
    ASSERT_EQ(c.images.size(), 1u);
    EXPECT_EQ(eval_image(c.images[0], Vec2(0.1f, 0.9f)), Color(1, 0, 1));
}

TEST(BuiltinScenes, UnknownNameGivesNothing) { EXPECT_FALSE(make_builtin_scene("no-such-scene").has_value()); }

TEST(BuiltinScenes, FeatureMaskSaysWhatEachSceneUses) {
    SceneFeatures cover = compile_ok(*make_builtin_scene("cover")).features;
    EXPECT_TRUE(cover.planes);
    EXPECT_FALSE(cover.motion || cover.media || cover.emission || cover.transformed_instances);
    EXPECT_TRUE(compile_ok(*make_builtin_scene("bouncing-spheres")).features.motion);
    SceneFeatures smoke = compile_ok(*make_builtin_scene("cornell-smoke")).features;
    EXPECT_TRUE(smoke.media && smoke.emission && smoke.transformed_instances);
    EXPECT_FALSE(smoke.planes || smoke.image_textures || smoke.noise_textures);
    EXPECT_TRUE(compile_ok(*make_builtin_scene("earth")).features.image_textures);
    EXPECT_TRUE(compile_ok(*make_builtin_scene("perlin-spheres")).features.noise_textures);
}

TEST(BuiltinScenes, KernelMaskNamesTheCodeEachSceneNeeds) {
    EXPECT_EQ(compile_ok(*make_builtin_scene("cover")).features.kernel_mask(), 0u);
    EXPECT_EQ(compile_ok(*make_builtin_scene("bouncing-spheres")).features.kernel_mask(),
              kernel_feature::motion | kernel_feature::textures);  // its ground is a checker
    EXPECT_EQ(compile_ok(*make_builtin_scene("cornell-box")).features.kernel_mask(),
              kernel_feature::emission | kernel_feature::transforms);
    EXPECT_EQ(compile_ok(*make_builtin_scene("final")).features.kernel_mask(), kernel_feature::all);
}

namespace {

std::vector<float> render_pixels(const CompiledScene& c, const Scene& s, bool generic, int width, int spp,
                                 Integrator integrator = Integrator::nee, SamplerKind sampler = SamplerKind::random) {
    RenderSettings settings;
    settings.integrator = integrator;
    settings.sampler = sampler;
    settings.width = width;
    settings.height = width * 3 / 4;
    settings.samples_per_pixel = spp;
    settings.max_depth = 8;
    settings.generic_kernel = generic;
    RenderState state = make_render_state(settings);
    ThreadPool pool(2);
    render_pass(pool, c, make_camera(s.camera, settings.width, settings.height, c.render_origin), settings, state, spp);
    std::vector<float> px;
    for (int y = 0; y < settings.height; ++y)
        for (int x = 0; x < settings.width; ++x) {
            Color m = state.film.mean(x, y);
            px.insert(px.end(), {m.r, m.g, m.b});
        }
    return px;
}

}  // namespace

TEST(Kernels, EverySceneRendersTheSameBitsWithItsSpecialisedAndTheGenericKernel) {
    for (const BuiltinScene& b : builtin_scenes()) {
        Scene s = *make_builtin_scene(b.name);
        CompiledScene c = compile_ok(s);
        for (Integrator integrator : {Integrator::books, Integrator::nee})
            for (SamplerKind sampler : {SamplerKind::random, SamplerKind::sobol}) {
                std::vector<float> specialised = render_pixels(c, s, false, 32, 2, integrator, sampler),
                                   generic = render_pixels(c, s, true, 32, 2, integrator, sampler);
                ASSERT_EQ(specialised.size(), generic.size());
                size_t differing = 0;
                for (size_t i = 0; i < generic.size(); ++i) differing += std::memcmp(&specialised[i], &generic[i], sizeof(float)) != 0;
                EXPECT_EQ(differing, 0u) << b.name << " (kernel mask " << c.features.kernel_mask() << "), "
                                         << integrator_names[int(integrator)] << ", " << sampler_names[int(sampler)];
            }
    }
}

TEST(Kernels, AMaterialEditedIntoALightSwitchesTheSceneToAKernelWithEmission) {
    Scene s = *make_builtin_scene("cover");
    CompiledScene c = compile_ok(s);
    ASSERT_FALSE(c.features.emission);
    std::vector<float> before = render_pixels(c, s, false, 16, 1);
    // The edit the viewer makes: the material table replaced in place, nothing recompiled.
    c.materials[0].type = MaterialType::diffuse_light;
    c.refresh_material_features();
    EXPECT_TRUE(c.features.emission);
    std::vector<float> after = render_pixels(c, s, false, 16, 1), generic = render_pixels(c, s, true, 16, 1);
    EXPECT_EQ(after, generic);
    EXPECT_NE(after, before);
}

TEST(Kernels, StreamKernelTracesEverySampleAsTheSinglePathKernelDoes) {
    // The stream kernel steps two paths together; each must come out bit for bit as the one-path kernel traces
    // it alone, with the same rays and self-hits counted, for both estimators. Three samples a pixel put a pixel's last sample and
    // the next pixel's first in one pair, and a start at item 1 tests the stream's (pixel, sample) stepping.
    for (const char* name : {"cover", "cornell-box", "final", "cornell-smoke", "earth", "bouncing-spheres"}) {
        Scene s = *make_builtin_scene(name);
        CompiledScene c = compile_ok(s);
        const int width = 24, height = 16;
        Camera camera = make_camera(s.camera, width, height, c.render_origin);
        std::vector<SampleStream::Pixel> pixels;
        for (int y = 5; y < 9; ++y)
            for (int x = 10; x < 13; ++x) pixels.push_back({static_cast<uint64_t>(y) * width + x, x, y});
        for (SamplerKind kind : {SamplerKind::random, SamplerKind::sobol})
            for (int depth : {0, 1, 50}) {
                SampleStream stream{&camera, kind, 7, pixels.data(), 4, 3};
                const int64_t begin = 1, end = static_cast<int64_t>(pixels.size()) * stream.count;
                for (uint32_t mask : {c.features.kernel_mask(), kernel_feature::all})
                for (Integrator integrator : {Integrator::books, Integrator::nee}) {
                    std::vector<Color> out(static_cast<size_t>(end - begin));
                    PathStats stream_stats;
                    select_path_stream_kernel(mask, integrator)(c, stream, begin, end, depth, &stream_stats, out.data());
                    PathStats single_stats;
                    for (int64_t j = begin; j < end; ++j) {
                        const SampleStream::Pixel& p = pixels[static_cast<size_t>(j / stream.count)];
                        PathSampler sampler(kind, stream.seed, p.index, stream.first + static_cast<uint64_t>(j % stream.count));
                        Ray ray = camera_ray(camera, p.x, p.y, sampler);
                        Color single = select_path_kernel(mask, integrator)(c, ray, depth, sampler, &single_stats);
                        Color streamed = out[static_cast<size_t>(j - begin)];
                        ASSERT_EQ(std::memcmp(&single, &streamed, sizeof single), 0)
                            << name << " item " << j << " depth " << depth << " mask " << mask << " "
                            << integrator_names[int(integrator)];
                    }
                    EXPECT_EQ(stream_stats.rays, single_stats.rays) << name << " depth " << depth;
                    EXPECT_EQ(stream_stats.self_hits, single_stats.self_hits) << name;
                    if (depth > 1) {
                        EXPECT_GT(stream_stats.rays, static_cast<uint64_t>(end - begin)) << name;  // paths bounced
                    }
                }
            }
    }
}

// In a room, the books' estimator (trace_stream_room) keeps most paths' steps in SIMD lanes, and both
// estimators shade the surfaces that are Lambertian in a solid colour a register at a time, every other hit
// a lane at a time. A room of
// every kind of wall (a mirror, a black wall that absorbs, a checkered one, the light, the boxes) must give each
// sample bit for bit what the one-path kernel gives, with the same rays and self-hits counted.
TEST(Kernels, RoomLanesTraceEveryPathAsTheSinglePathKernelDoes) {
    Scene s = *make_builtin_scene("cornell-box");
    std::vector<uint32_t> quads;
    for (uint32_t i = 0; i < s.groups[0].objects.size(); ++i)
        if (std::holds_alternative<QuadShape>(s.groups[0].objects[i].shape)) quads.push_back(i);
    ASSERT_GE(quads.size(), 6u);
    Texture checker{TextureType::checker};
    checker.scale = 0.02f;
    checker.even = Color(0.9f);
    checker.odd = Color(0.1f, 0.2f, 0.8f);
    uint32_t checkered = s.add_material({MaterialType::lambertian, s.add_texture({"checker", checker, "", 1, 0})});
    s.groups[0].objects[quads[0]].material = add_metal(s, Color(0.8f, 0.85f, 0.9f), 0.2f);  // the green wall
    s.groups[0].objects[quads[3]].material = add_lambertian(s, Color(0.0f));  // the floor, black
    // The light, made a checkered one in the textured pass: next-event estimation's shaded lanes then take
    // their light samples a path at a time (trace_stream_packet's lights_in_lanes is false).
    uint32_t light_quad = ~0u;
    for (uint32_t q : quads)
        if (s.materials[s.groups[0].objects[q].material].params.type == MaterialType::diffuse_light) light_quad = q;
    ASSERT_NE(light_quad, ~0u);
    Texture lamp = checker;
    lamp.even = Color(15.0f);
    uint32_t checkered_light = s.add_material({MaterialType::diffuse_light, s.add_texture({"lamp", lamp, "", 1, 0})});
    for (bool textured : {false, true}) {
        if (textured) s.groups[0].objects[quads[4]].material = checkered;  // the ceiling
        if (textured) s.groups[0].objects[light_quad].material = checkered_light;
        CompiledScene c = compile_ok(s);
        EXPECT_EQ(c.lights.all_solid_quads(), !textured);  // the checkered light is sampled a path at a time
        ASSERT_EQ(c.packet_ready(), simd_width >= 6);
        if (!c.packet_ready()) GTEST_SKIP() << "the room's six quads are one block only with eight lanes";
        const RoomLanes tables = RoomLanes::of(c);
        int in_lanes = 0;
        for (int i = 0; i < c.packet_quad_count; ++i) in_lanes += std::bit_cast<uint32_t>(tables.quad_shaded[i]) != 0;
        // The red wall, the floor, the back wall and (untextured) the ceiling; not the mirror or the light.
        EXPECT_EQ(in_lanes, textured ? 3 : 4);
        EXPECT_NE(std::bit_cast<uint32_t>(tables.box_shaded[0]) & std::bit_cast<uint32_t>(tables.box_shaded[1]), 0u);
        const int width = 20, height = 20;
        Camera camera = make_camera(s.camera, width, height, c.render_origin);
        std::vector<SampleStream::Pixel> pixels;
        for (int y = 0; y < height; y += 3)
            for (int x = 0; x < width; x += 2) pixels.push_back({static_cast<uint64_t>(y) * width + x, x, y});
        for (SamplerKind kind : {SamplerKind::random, SamplerKind::sobol})
            for (Integrator integrator : {Integrator::books, Integrator::nee})
            for (int depth : {1, 2, 50}) {
                SampleStream stream{&camera, kind, 11, pixels.data(), 0, 5};
                const int64_t end = static_cast<int64_t>(pixels.size()) * stream.count;
                std::vector<Color> out(static_cast<size_t>(end));
                PathStats stream_stats, single_stats;
                const uint32_t mask = c.features.kernel_mask();
                select_path_stream_kernel(mask, integrator)(c, stream, 0, end, depth, &stream_stats, out.data());
                for (int64_t j = 0; j < end; ++j) {
                    const SampleStream::Pixel& p = pixels[static_cast<size_t>(j / stream.count)];
                    PathSampler sampler(kind, stream.seed, p.index, static_cast<uint64_t>(j % stream.count));
                    Ray ray = camera_ray(camera, p.x, p.y, sampler);
                    Color single = select_path_kernel(mask, integrator)(c, ray, depth, sampler, &single_stats);
                    ASSERT_EQ(std::memcmp(&single, &out[static_cast<size_t>(j)], sizeof single), 0)
                        << "item " << j << " depth " << depth << (textured ? " textured " : " ") << integrator_names[int(integrator)];
                }
                EXPECT_EQ(stream_stats.rays, single_stats.rays) << depth;
                EXPECT_EQ(stream_stats.self_hits, single_stats.self_hits);
                if (depth == 50) {
                    EXPECT_GT(stream_stats.rays, 3u * static_cast<uint64_t>(end));  // paths bounced
                }
            }
    }
}
