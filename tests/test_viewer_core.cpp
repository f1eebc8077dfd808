// The viewer's window-free logic: camera controller, render worker hand-off, screenshot names.
#include "test_util.h"

#include "scene/builtin_scenes.h"
#include "film/image_io.h"
#include "viewer/camera_controller.h"
#include "viewer/config_dir.h"
#include "viewer/edit_history.h"
#include "viewer/file_writer.h"
#include "viewer/render_worker.h"
#include "viewer/screenshot_name.h"

#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

using namespace glint;
using namespace glint::viewer;

TEST(CameraController, FlyMovesAlongTheViewAndLookKeepsThePosition) {
    CameraDesc cam;
    cam.look_from = Vec3(0, 0, 10);
    cam.look_at = Vec3(0, 0, 0);
    CameraController c;
    c.reset(cam);
    EXPECT_FLOAT_EQ(c.speed(), 2.5f);  // a quarter of the distance to the look-at point per second
    CameraInput w;
    w.forward = true;
    ASSERT_TRUE(c.update(w, 1.0f, cam));
    EXPECT_NEAR(cam.look_from.z, 7.5f, 1e-5f);
    EXPECT_NEAR(cam.look_at.z, -2.5f, 1e-5f);
    w.fast = true;
    c.update(w, 1.0f, cam);
    EXPECT_NEAR(cam.look_from.z, -2.5f, 1e-5f);  // Shift: four times faster
    CameraInput look;
    look.looking = true;
    look.mouse_delta = Vec2(100, 0);
    DVec3 before = cam.look_from;
    ASSERT_TRUE(c.update(look, 0.016f, cam));
    EXPECT_EQ(cam.look_from, before);
    EXPECT_NEAR(length(cam.look_at - cam.look_from), 10.0f, 1e-4f);
    EXPECT_GT(std::fabs(cam.look_at.x - cam.look_from.x), 1.0f);
    CameraInput idle;
    EXPECT_FALSE(c.update(idle, 0.016f, cam));
    CameraInput scroll;
    scroll.scroll = 1.0f;
    c.update(scroll, 0.016f, cam);
    EXPECT_FLOAT_EQ(c.speed(), 2.5f * 1.25f);
}

TEST(CameraController, OrbitKeepsTheLookAtPointAndDistance) {
    CameraDesc cam;
    cam.look_from = Vec3(13, 2, 3);
    cam.look_at = Vec3(0, 0, 0);
    CameraController c;
    c.reset(cam);
    c.toggle_mode();
    ASSERT_EQ(c.mode(), CameraController::Mode::orbit);
    float distance = length(cam.look_from - cam.look_at);
    CameraInput drag;
    drag.orbiting = true;
    drag.mouse_delta = Vec2(50, -30);
    ASSERT_TRUE(c.update(drag, 0.016f, cam));
    EXPECT_EQ(cam.look_at, DVec3(0));
    EXPECT_NEAR(length(cam.look_from - cam.look_at), distance, 1e-3);
    EXPECT_GT(length(cam.look_from - DVec3(13, 2, 3)), 0.5);
    // Pitch is clamped short of the pole, so the view never flips.
    drag.mouse_delta = Vec2(0, -100000);
    c.update(drag, 0.016f, cam);
    EXPECT_LT(normalize(cam.look_from - cam.look_at).y, 0.9999f);
}

TEST(RenderWorker, AccumulatesExactlyWhatRenderPassComputes) {
    Scene scene = *make_builtin_scene("three-spheres");
    CompiledScene compiled = glint::test::compile_ok(scene);
    RenderJob job;
    job.scene = std::make_shared<CompiledScene>(compiled);
    for (const MaterialDesc& m : scene.materials) job.materials.push_back(m.params);
    job.textures = compiled.textures;
    job.camera = scene.camera;
    job.settings.width = 40;
    job.settings.height = 24;
    job.settings.max_depth = 10;
    job.settings.seed = 5;
    job.spp_target = 3;
    job.threads = 2;
    RenderWorker worker;
    uint64_t id = worker.submit(job);
    DisplayFrame frame;
    bool saw_preview = false;
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!(frame.job == id && frame.spp >= 3 && frame.idle) && std::chrono::steady_clock::now() < deadline) {
        if (worker.take_frame(frame)) saw_preview |= frame.preview_block > 0;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_EQ(frame.spp, 3);
    EXPECT_TRUE(saw_preview || frame.version >= 4);  // previews come first (they may be overtaken by later frames)
    ThreadPool pool(1);
    RenderState state = make_render_state(job.settings);
    ASSERT_TRUE(render_pass(pool, compiled, make_camera(scene.camera, 40, 24), job.settings, state, 3));
    ASSERT_TRUE(frame.rgb);
    EXPECT_EQ(*frame.rgb, state.film.linear_rgb());
    EXPECT_GT(frame.rays_per_second, 0.0);
    EXPECT_GT(frame.relative_error, 0.0);
}

TEST(RenderWorker, MaterialEditChangesThePictureWithoutNewGeometry) {
    Scene scene = *make_builtin_scene("quads");
    CompiledScene compiled = glint::test::compile_ok(scene);
    auto shared = std::make_shared<CompiledScene>(compiled);
    const WideNode* nodes_before = shared->blases[0].bvh.nodes.data();
    RenderJob job;
    job.scene = shared;
    for (const MaterialDesc& m : scene.materials) job.materials.push_back(m.params);
    job.textures = compiled.textures;
    job.camera = scene.camera;
    job.settings.width = 32;
    job.settings.height = 32;
    job.spp_target = 1;
    RenderWorker worker;
    auto wait = [&](uint64_t id) {
        DisplayFrame f;
        auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
        while (!(f.job == id && f.spp >= 1 && f.idle) && std::chrono::steady_clock::now() < deadline) {
            worker.take_frame(f);
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        return f;
    };
    DisplayFrame a = wait(worker.submit(job));
    job.textures[scene.materials[1].params.texture].color = Color(1, 0, 1);  // the green quad turns magenta
    job.geometry_or_camera_changed = false;
    DisplayFrame b = wait(worker.submit(job));
    ASSERT_EQ(b.spp, 1);
    ASSERT_TRUE(a.rgb && b.rgb);
    EXPECT_NE(*a.rgb, *b.rgb);
    EXPECT_EQ(shared->blases[0].bvh.nodes.data(), nodes_before);  // the same BVH, untouched
    const std::vector<float>& px = *b.rgb;
    Color centre(px[(16 * 32 + 16) * 3], px[(16 * 32 + 16) * 3 + 1], px[(16 * 32 + 16) * 3 + 2]);
    EXPECT_GT(centre.r, centre.g);
}

TEST(ScreenshotName, FollowsThePattern) {
    EXPECT_EQ(screenshot_name("cornell-box", 64, "20261214-031500"), "glint-cornell-box-64spp-20261214-031500.png");
    EXPECT_EQ(screenshot_name("my scene/1", 1, "x"), "glint-my_scene_1-1spp-x.png");
}

TEST(RenderWorker, SurvivesAStormOfEditsAndEndsWithExactlyTheLastJobsImage) {
    // Jobs replaced while passes run (each cancels the pass under way), with camera moves, material edits
    // and thread counts changing between 1 and 3, while frames are taken: the worker ends on the last job
    // and its image is exactly render_pass's. Under ThreadSanitizer this is the worker's race test.
    Scene scene = *make_builtin_scene("cornell-smoke");
    CompiledScene compiled = glint::test::compile_ok(scene);
    auto shared = std::make_shared<CompiledScene>(compiled);
    RenderJob job;
    job.scene = shared;
    for (const MaterialDesc& m : scene.materials) job.materials.push_back(m.params);
    job.textures = compiled.textures;
    job.camera = scene.camera;
    job.settings.width = 48;
    job.settings.height = 48;
    job.settings.max_depth = 6;
    job.spp_target = 4;
    RenderWorker worker;
    DisplayFrame frame;
    uint64_t id = 0;
    for (int i = 0; i < 40; ++i) {
        job.threads = 1 + i % 3;
        job.camera.look_from.x += 1.0;
        job.geometry_or_camera_changed = i % 2 == 0;
        job.textures[scene.materials[i % scene.materials.size()].params.texture].color *= 0.99f;
        job.settings.integrator = i % 4 == 0 ? Integrator::books : Integrator::nee;
        id = worker.submit(job);
        worker.take_frame(frame);
        std::this_thread::sleep_for(std::chrono::microseconds(200 * (i % 7)));
    }
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!(frame.job == id && frame.spp >= 4 && frame.idle) && std::chrono::steady_clock::now() < deadline) {
        worker.take_frame(frame);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_EQ(frame.job, id);
    ASSERT_EQ(frame.spp, 4);
    ASSERT_TRUE(frame.error.empty()) << frame.error;
    // The same job rendered directly: the worker's copy of the scene has the last tables applied.
    CompiledScene expected = compiled;
    expected.materials = job.materials;
    expected.textures = job.textures;
    expected.refresh_material_features();
    ThreadPool pool(2);
    RenderState state = make_render_state(job.settings);
    ASSERT_TRUE(render_pass(pool, expected, make_camera(job.camera, 48, 48), job.settings, state, 4));
    ASSERT_TRUE(frame.rgb);
    EXPECT_EQ(*frame.rgb, state.film.linear_rgb());
}

TEST(FileWriter, RunsWritesInOrderOffTheCallersThreadAndFinishesThemAllOnDestruction) {
    std::vector<int> order;
    std::mutex order_mutex;
    std::atomic<bool> release{false};
    std::thread::id caller = std::this_thread::get_id(), writer_thread;
    std::string file = glint::test::temp_path("file-writer-last.txt");
    std::remove(file.c_str());
    {
        FileWriter writer;
        // The first job blocks until released: the caller is not held up by it.
        uint64_t first = writer.write("slow", [&]() -> Status {
            writer_thread = std::this_thread::get_id();
            while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
            std::lock_guard lock(order_mutex);
            order.push_back(1);
            return Ok{};
        });
        EXPECT_EQ(first, 1u);
        uint64_t failing = writer.write("failing", []() -> Status { return Error{"disk full"}; });
        writer.write("thrower", []() -> Status { throw std::runtime_error("boom"); });
        EXPECT_TRUE(writer.take_done().empty());  // nothing has finished while the first job waits
        EXPECT_EQ(writer.pending(), 3u);
        release = true;
        FileWriter::Done d = writer.wait(failing);
        EXPECT_EQ(d.what, "failing");
        EXPECT_FALSE(d.status.ok());
        EXPECT_EQ(d.status.error(), "disk full");
        EXPECT_NE(writer_thread, caller);
        for (int i = 2; i <= 50; ++i)
            writer.write("n", [&, i]() -> Status {
                std::lock_guard lock(order_mutex);
                order.push_back(i);
                return Ok{};
            });
        writer.write("last", [&]() -> Status { return write_file_atomic(file, std::vector<uint8_t>{'o', 'k'}); });
    }  // the destructor runs whatever is still queued
    ASSERT_EQ(order.size(), 50u);
    for (int i = 0; i < 50; ++i) EXPECT_EQ(order[i], i + 1);
    std::ifstream in(file);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text, "ok");
}

TEST(FileWriter, ReportsEachOutcomeOnceWithItsLabel) {
    FileWriter writer;
    uint64_t a = writer.write("screenshot", []() -> Status { return Ok{}; });
    uint64_t b = writer.write("scene", []() -> Status { throw std::runtime_error("bad"); });
    EXPECT_TRUE(writer.wait(b).status.error().find("scene: bad") != std::string::npos);
    std::vector<FileWriter::Done> done = writer.take_done();
    ASSERT_EQ(done.size(), 2u);
    EXPECT_EQ(done[0].ticket, a);
    EXPECT_EQ(done[0].what, "screenshot");
    EXPECT_TRUE(done[0].status.ok());
    EXPECT_EQ(done[1].ticket, b);
    EXPECT_TRUE(writer.take_done().empty());
    EXPECT_EQ(writer.pending(), 0u);
}

TEST(ConfigDir, FollowsTheXdgRules) {
    EXPECT_EQ(config_dir("/x/cfg", "/home/u"), "/x/cfg/glint");
    EXPECT_EQ(config_dir(nullptr, "/home/u"), "/home/u/.config/glint");
    EXPECT_EQ(config_dir("", "/home/u"), "/home/u/.config/glint");
    EXPECT_EQ(config_dir("relative/cfg", "/home/u"), "/home/u/.config/glint");  // XDG: relative paths are ignored
    EXPECT_EQ(config_dir(nullptr, nullptr), "");
}

TEST(EditHistory, OneStepPerFinishedEditUndoRedoAndAtLeastAHundredSteps) {
    EditHistory<int> h;
    h.reset(0);
    EXPECT_FALSE(h.undo(0).has_value());
    // A drag: many states while editing, one step when it ends.
    for (int v = 1; v <= 10; ++v) EXPECT_FALSE(h.observe(v, true));
    EXPECT_TRUE(h.observe(10, false));
    EXPECT_FALSE(h.observe(10, false));  // no change, no step
    EXPECT_EQ(h.undo_steps(), 1u);
    EXPECT_TRUE(h.observe(20, false));
    EXPECT_EQ(h.undo(20), std::optional<int>(10));
    EXPECT_EQ(h.undo(10), std::optional<int>(0));
    EXPECT_FALSE(h.undo(0).has_value());
    EXPECT_EQ(h.redo(0), std::optional<int>(10));
    EXPECT_EQ(h.redo(10), std::optional<int>(20));
    EXPECT_FALSE(h.redo(20).has_value());
    // A new edit after an undo drops the redo steps.
    EXPECT_EQ(h.undo(20), std::optional<int>(10));
    EXPECT_TRUE(h.observe(15, false));
    EXPECT_FALSE(h.redo(15).has_value());
    // A change undone before it was observed (Ctrl+Z right after a click) is undone, not skipped.
    EXPECT_EQ(h.undo(99), std::optional<int>(15));
    // 150 steps: every one of the last 150 comes back, in order.
    h.reset(0);
    for (int v = 1; v <= 150; ++v) EXPECT_TRUE(h.observe(v, false));
    for (int v = 149; v >= 0; --v) EXPECT_EQ(h.undo(v + 1), std::optional<int>(v));
    EXPECT_GE(h.max_steps(), 100u);
    // Beyond the limit the oldest go.
    EditHistory<int> small(3);
    small.reset(0);
    for (int v = 1; v <= 5; ++v) small.observe(v, false);
    EXPECT_EQ(small.undo_steps(), 3u);
    EXPECT_EQ(small.undo(5), std::optional<int>(4));
    EXPECT_EQ(small.undo(4), std::optional<int>(3));
    EXPECT_EQ(small.undo(3), std::optional<int>(2));
    EXPECT_FALSE(small.undo(2).has_value());
}
