#include "render/render.h"

#include "accel/embree_scene.h"
#include "integrator/path_tracer.h"

#include <algorithm>
#include <mutex>

namespace glint {
namespace {

constexpr int tile_size = 16;

/// One radiance sample of pixel (x, y): every random decision comes from (seed, pixel, sample index).
Color sample_pixel(PathKernel kernel, const CompiledScene& scene, const Camera& camera, const RenderSettings& settings,
                   int x, int y, uint64_t pixel, uint64_t sample, PathStats* stats) {
    PathSampler sampler(settings.sampler, settings.seed, pixel, sample);
    Ray ray = camera_ray(camera, x, y, sampler);
    return kernel(scene, ray, settings.max_depth, sampler, stats);
}

/// The kernel that traces a pass's samples as streams, for the settings' estimator and backend.
PathStreamKernel stream_kernel_for(const CompiledScene& scene, const RenderSettings& settings) {
    uint32_t mask = settings.generic_kernel ? kernel_feature::all : scene.features.kernel_mask();
#ifdef GLINT_HAVE_EMBREE
    if (settings.embree && scene.embree) return select_embree_path_stream_kernel(mask, settings.integrator);
#endif
    return select_path_stream_kernel(mask, settings.integrator);
}

PathKernel kernel_for(const CompiledScene& scene, const RenderSettings& settings) {
    uint32_t mask = settings.generic_kernel ? kernel_feature::all : scene.features.kernel_mask();
#ifdef GLINT_HAVE_EMBREE
    if (settings.embree && scene.embree) return select_embree_path_kernel(mask, settings.integrator);
#endif
    return select_path_kernel(mask, settings.integrator);
}

}  // namespace

RenderState make_render_state(const RenderSettings& settings) {
    RenderState state;
    state.film = Film(settings.width, settings.height);
    return state;
}

void reset(RenderState& state) {
    state.film.clear();
    state.samples = 0;
    state.self_hits = 0;
    state.converged.clear();
    state.converged_count = 0;
}

size_t update_converged(RenderState& state, float threshold, int min_samples) {
    const Film& film = state.film;
    const int w = film.width(), h = film.height();
    const size_t pixels = static_cast<size_t>(w) * h;
    if (!(threshold > 0.0f) || state.samples < std::max(min_samples, 2)) return pixels - state.converged_count;
    // Each pixel's error, then the largest over its 3 x 3 neighbourhood against the threshold.
    std::vector<float> error(pixels);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) error[static_cast<size_t>(y) * w + x] = static_cast<float>(relative_error(film.pixel(x, y)));
    if (state.converged.empty()) state.converged.assign(pixels, 0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint8_t& done = state.converged[static_cast<size_t>(y) * w + x];
            if (done) continue;
            float worst = 0.0f;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int nx = std::clamp(x + dx, 0, w - 1), ny = std::clamp(y + dy, 0, h - 1);
                    worst = std::max(worst, error[static_cast<size_t>(ny) * w + nx]);
                }
            if (worst < threshold) {
                done = 1;
                ++state.converged_count;
            }
        }
    return pixels - state.converged_count;
}

bool render_pass(ThreadPool& pool, const CompiledScene& scene, const Camera& camera, const RenderSettings& settings,
                 RenderState& state, int count, const PassControl& control) {
    Film& film = state.film;
    const int tiles_x = (film.width() + tile_size - 1) / tile_size;
    const int tiles_y = (film.height() + tile_size - 1) / tile_size;
    const int tile_count = tiles_x * tiles_y;
    const int first = state.samples;
    std::atomic<bool> cancelled{false};
    std::atomic<int> tiles_done{0};
    std::atomic<uint64_t> self_hits{0};
    std::mutex progress_mutex;
    const PathStreamKernel kernel = stream_kernel_for(scene, settings);

    pool.parallel_for(tile_count, [&](int tile) {
        if (cancelled.load(std::memory_order_relaxed)) return;
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
            cancelled = true;
            return;
        }
        int x0 = (tile % tiles_x) * tile_size, y0 = (tile / tiles_x) * tile_size;
        int x1 = std::min(x0 + tile_size, film.width()), y1 = std::min(y0 + tile_size, film.height());
        PathStats stats;
        const uint8_t* converged = state.converged.empty() ? nullptr : state.converged.data();
        // The tile's pixels still sampling, then their samples as one stream, traced a chunk at a time
        // and added in the stream's order: pixel by pixel, each pixel's samples in order.
        SampleStream::Pixel pixels[tile_size * tile_size];
        int pixel_count = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                uint64_t pixel = static_cast<uint64_t>(y) * film.width() + x;
                if (!converged || !converged[pixel]) pixels[pixel_count++] = {pixel, x, y};
            }
        SampleStream stream{&camera, settings.sampler, settings.seed, pixels, static_cast<uint64_t>(first), count};
        constexpr int chunk = 256;
        Color out[chunk];
        const int64_t items = static_cast<int64_t>(pixel_count) * count;
        for (int64_t begin = 0; begin < items; begin += chunk) {
            int64_t end = std::min<int64_t>(items, begin + chunk);
            kernel(scene, stream, begin, end, settings.max_depth, &stats, out);
            int64_t p = begin / count;
            int s = static_cast<int>(begin % count);
            for (int64_t j = begin; j < end; ++j) {
                film.add_sample(pixels[p].x, pixels[p].y, out[j - begin]);
                if (++s == count) s = 0, ++p;
            }
        }
        if (control.rays) *control.rays += stats.rays;
        self_hits += stats.self_hits;
        int done = ++tiles_done;
        if (control.progress) {
            std::lock_guard lock(progress_mutex);
            control.progress(static_cast<double>(done) / tile_count);
        }
    });
    if (cancelled) return false;
    state.samples += count;
    state.self_hits += self_hits.load();
    return true;
}

bool render_preview(ThreadPool& pool, const CompiledScene& scene, const Camera& camera, const RenderSettings& settings,
                    int block, std::vector<float>& rgb, const PassControl& control) {
    const int w = settings.width, h = settings.height;
    const int blocks_x = (w + block - 1) / block, blocks_y = (h + block - 1) / block;
    rgb.resize(static_cast<size_t>(blocks_x) * blocks_y * 3);
    std::atomic<bool> cancelled{false};
    const PathKernel kernel = kernel_for(scene, settings);
    pool.parallel_for(blocks_y, [&](int by) {
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
            cancelled = true;
            return;
        }
        PathStats stats;
        for (int bx = 0; bx < blocks_x; ++bx) {
            int x0 = bx * block, y0 = by * block;
            int x1 = std::min(x0 + block, w), y1 = std::min(y0 + block, h);
            int cx = (x0 + x1 - 1) / 2, cy = (y0 + y1 - 1) / 2;
            Color c = sample_pixel(kernel, scene, camera, settings, cx, cy, static_cast<uint64_t>(cy) * w + cx, 0, &stats);
            if (!is_finite(c)) c = Color(0.0f);
            float* px = rgb.data() + (static_cast<size_t>(by) * blocks_x + bx) * 3;
            px[0] = c.r;
            px[1] = c.g;
            px[2] = c.b;
        }
        if (control.rays) *control.rays += stats.rays;
    });
    return !cancelled;
}

std::vector<ObjectRef> render_object_ids(ThreadPool& pool, const CompiledScene& scene, const Camera& camera, int width,
                                         int height, const PassControl& control) {
    std::vector<ObjectRef> ids(static_cast<size_t>(width) * height);
    std::atomic<bool> cancelled{false};
    pool.parallel_for(height, [&](int y) {
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
            cancelled = true;
            return;
        }
        for (int x = 0; x < width; ++x) {
            Ray ray = generate_ray(camera, Vec2(x + 0.5f, y + 0.5f), Vec2(0.5f), 0.0f);
            ray.origin = camera.origin;
            ray.time = camera.shutter_open;
            Hit hit;
            ObjectRef ref{0, 0, no_object};
            if (scene.intersect(ray, 0.0f, infinity, &hit) && !scene.is_medium_hit(hit)) ref = scene.object_of(hit);
            ids[static_cast<size_t>(y) * width + x] = ref;
        }
    });
    if (cancelled) ids.clear();
    return ids;
}

std::vector<uint8_t> resolve_display(const RenderState& state, float exposure) {
    return tonemap_srgb8(state.film, exposure);
}

}  // namespace glint
