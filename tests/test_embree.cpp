// The Embree backend against the built-in BVH: the same hits for the same rays (up to Embree's own
// rounding), and renders that agree within their noise.

#include "test_util.h"

#include "accel/embree_scene.h"
#include "film/film_compare.h"
#include "math/sampling.h"
#include "render/render.h"
#include "scene/builtin_scenes.h"

#include <cstring>

using namespace glint;
using glint::test::compile_ok;

namespace {

CompiledScene with_embree(const Scene& s) {
    CompiledScene c = compile_ok(s);
    Result<std::shared_ptr<const EmbreeScene>> e = build_embree_scene(c);
    EXPECT_TRUE(e.ok()) << e.error();
    if (e) c.embree = *e;
    return c;
}

/// Square renders of `size` pixels, `spp` samples, at most `depth` segments.
RenderSettings small_settings(int size, int spp, int depth) {
    RenderSettings settings;
    settings.width = settings.height = size;
    settings.samples_per_pixel = spp;
    settings.max_depth = depth;
    return settings;
}

}  // namespace

TEST(Embree, FindsTheSameNearestHitsAsTheBuiltInBvh) {
    for (const char* name : {"cover", "cornell-box", "final", "bouncing-spheres", "cornell-smoke"}) {
        Scene s = *make_builtin_scene(name);
        CompiledScene c = with_embree(s);
        ASSERT_TRUE(c.embree) << name;
        Camera cam = make_camera(s.camera, 64, 64, c.render_origin);
        Rng rng(3, 4);
        int hits = 0, same = 0, total = 4000;
        for (int i = 0; i < total; ++i) {
            Ray r = generate_ray(cam, Vec2(64 * rng.next_float(), 64 * rng.next_float()), Vec2(rng.next_float(), rng.next_float()),
                                 rng.next_float());
            r.key = rng.next_u32();
            if (i % 2) {  // and secondary rays from random points in the scene's bounds, in random directions
                Aabb b = c.tlas.bounds;
                r.origin = b.lower + Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * b.extent();
                r.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            }
            Hit a, e;
            bool ha = c.intersect(r, 0.0f, infinity, &a), he = embree_intersect(c, r, infinity, &e);
            if (!ha && !he) {
                ++same;
                continue;
            }
            hits += ha;
            const bool close = ha && he && std::fabs(a.t - e.t) <= 1e-3f * a.t;
            if (close && a.instance == e.instance && a.prim == e.prim) ++same;
            // Final's ground boxes share faces: where a ray meets two at one distance, either is right (to rounding).
            else if (close && a.kind == SurfaceKind::closed && e.kind == SurfaceKind::closed && std::fabs(a.t - e.t) <= 1e-5f * a.t)
                ++same;
        }
        EXPECT_GT(hits, total / 4) << name;
        // Embree's tests round differently: a ray grazing an edge may go either way, nothing more.
        EXPECT_GE(same, total * 995 / 1000) << name;
    }
}

TEST(Embree, RendersAgreeWithTheBuiltInBvhWithinNoise) {
    for (const char* name : {"cover", "cornell-box", "final"}) {
        Scene s = *make_builtin_scene(name);
        CompiledScene c = with_embree(s);
        RenderSettings settings = small_settings(48, 32, 16);
        ThreadPool pool(2);
        Camera cam = make_camera(s.camera, settings.width, settings.height, c.render_origin);
        RenderState builtin = make_render_state(settings), embree = make_render_state(settings);
        render_pass(pool, c, cam, settings, builtin, settings.samples_per_pixel);
        settings.embree = true;
        settings.seed = 1;  // independent samples: the comparison is statistical
        render_pass(pool, c, cam, settings, embree, settings.samples_per_pixel);
        FilmComparison cmp = compare_films(builtin.film, embree.film, 8);
        EXPECT_LT(std::fabs(cmp.mean_z), 4.0) << name << ": mean " << cmp.mean_a << " vs " << cmp.mean_b;
        EXPECT_LT(std::fabs(cmp.worst_block_z), max_of_normals_threshold(cmp.blocks, 1e-3)) << name;
        EXPECT_EQ(embree.self_hits, 0u) << name;
        EXPECT_EQ(embree.film.dropped_samples(), 0u) << name;
    }
}

TEST(Embree, RendersTheSameImageForAnyThreadCount) {
    Scene s = *make_builtin_scene("cornell-smoke");
    CompiledScene c = with_embree(s);
    RenderSettings settings = small_settings(32, 4, 8);
    settings.embree = true;
    Camera cam = make_camera(s.camera, settings.width, settings.height, c.render_origin);
    RenderState one = make_render_state(settings), two = make_render_state(settings);
    ThreadPool pool1(1), pool2(2);
    render_pass(pool1, c, cam, settings, one, 4);
    render_pass(pool2, c, cam, settings, two, 4);
    EXPECT_EQ(one.film.linear_rgb(), two.film.linear_rgb());
}

TEST(Embree, StreamKernelTracesEverySampleAsTheSinglePathKernelDoes) {
    // As Kernels.StreamKernelTracesEverySampleAsTheSinglePathKernelDoes, through Embree's queries.
    for (const char* name : {"cornell-box", "final"}) {
        Scene s = *make_builtin_scene(name);
        CompiledScene c = with_embree(s);
        ASSERT_TRUE(c.embree) << name;
        Camera camera = make_camera(s.camera, 16, 16, c.render_origin);
        std::vector<SampleStream::Pixel> pixels;
        for (int x = 3; x < 8; ++x) pixels.push_back({static_cast<uint64_t>(9) * 16 + x, x, 9});
        SampleStream stream{&camera, SamplerKind::random, 3, pixels.data(), 0, 3};
        const int64_t end = static_cast<int64_t>(pixels.size()) * stream.count;
        const uint32_t mask = c.features.kernel_mask();
        for (Integrator integrator : {Integrator::books, Integrator::nee}) {
            std::vector<Color> out(static_cast<size_t>(end));
            PathStats stream_stats, single_stats;
            select_embree_path_stream_kernel(mask, integrator)(c, stream, 0, end, 50, &stream_stats, out.data());
            for (int64_t j = 0; j < end; ++j) {
                const SampleStream::Pixel& p = pixels[static_cast<size_t>(j / stream.count)];
                PathSampler sampler(stream.sampler, stream.seed, p.index, static_cast<uint64_t>(j % stream.count));
                Ray ray = camera_ray(camera, p.x, p.y, sampler);
                Color single = select_embree_path_kernel(mask, integrator)(c, ray, 50, sampler, &single_stats);
                ASSERT_EQ(std::memcmp(&single, &out[static_cast<size_t>(j)], sizeof single), 0) << name << " item " << j;
            }
            EXPECT_EQ(stream_stats.rays, single_stats.rays) << name;
            EXPECT_GT(stream_stats.rays, static_cast<uint64_t>(end)) << name;
        }
    }
}
