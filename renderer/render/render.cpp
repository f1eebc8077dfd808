#include "render/render.h"

#include "integrator/path_tracer.h"

#include <mutex>

namespace glint {
namespace {
constexpr int tile_size = 16;
}

RenderState make_render_state(const RenderSettings& settings) {
    return RenderState{Film(settings.width, settings.height), 0};
}

void reset(RenderState& state) {
    state.film.clear();
    state.samples = 0;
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
    std::mutex progress_mutex;

    pool.parallel_for(tile_count, [&](int tile) {
        if (cancelled.load(std::memory_order_relaxed)) return;
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
            cancelled = true;
            return;
        }
        int x0 = (tile % tiles_x) * tile_size, y0 = (tile / tiles_x) * tile_size;
        int x1 = std::min(x0 + tile_size, film.width()), y1 = std::min(y0 + tile_size, film.height());
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                uint64_t pixel = static_cast<uint64_t>(y) * film.width() + x;
                for (int s = first; s < first + count; ++s) {
                    Rng rng = make_sample_rng(settings.seed, pixel, static_cast<uint64_t>(s));
                    Vec2 film_pos(static_cast<float>(x) + rng.next_float(), static_cast<float>(y) + rng.next_float());
                    Vec2 lens(rng.next_float(), rng.next_float());
                    float time = rng.next_float();
                    Ray ray = generate_ray(camera, film_pos, lens, time);
                    film.add_sample(x, y, trace_path(scene, ray, settings.max_depth, rng));
                }
            }
        int done = ++tiles_done;
        if (control.progress) {
            std::lock_guard lock(progress_mutex);
            control.progress(static_cast<double>(done) / tile_count);
        }
    });
    if (cancelled) return false;
    state.samples += count;
    return true;
}

std::vector<uint8_t> resolve_display(const RenderState& state, float exposure) {
    return tonemap_srgb8(state.film, exposure);
}

}  // namespace glint
