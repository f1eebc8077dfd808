#include "viewer/render_worker.h"

#include <algorithm>
#include <chrono>
#include <new>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace glint::viewer {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int preview_blocks[] = {16, 8, 4, 2};

}  // namespace

RenderWorker::RenderWorker() { m_thread = std::thread([this] { run(); }); }

RenderWorker::~RenderWorker() {
    {
        std::lock_guard lock(m_mutex);
        m_stop = true;
    }
    m_cancel = true;
    m_wake.notify_all();
    m_thread.join();
}

uint64_t RenderWorker::submit(RenderJob job) {
    std::lock_guard lock(m_mutex);
    m_pending = std::move(job);
    m_has_pending = true;
    m_cancel = true;
    m_wake.notify_all();
    return ++m_job_number;
}

bool RenderWorker::take_frame(DisplayFrame& out) {
    // Never waits: the worker runs at a lower priority, and one preempted while publishing would otherwise
    // hold the UI thread (a priority inversion). A frame missed now is taken on the next UI frame.
    std::unique_lock lock(m_frame_mutex, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    if (m_frame.version <= out.version) return false;
    out = m_frame;
    return true;
}

void RenderWorker::publish(DisplayFrame& frame) {
    std::lock_guard lock(m_frame_mutex);
    frame.version = m_frame.version + 1;
    m_frame = frame;
}

void RenderWorker::run() {
    // A job that fails (memory exhausted by a huge size, a library's exception) ends with its error in the
    // frame, which the UI shows; the worker then waits for the next job instead of taking the process down.
    for (;;) {
        try {
            run_jobs();
            return;
        } catch (const std::exception& e) {
            std::lock_guard lock(m_frame_mutex);
            m_frame.error = dynamic_cast<const std::bad_alloc*>(&e) ? std::string("out of memory while rendering") : e.what();
            m_frame.idle = true;
            ++m_frame.version;
        }
    }
}

void RenderWorker::run_jobs() {
    // Render threads yield to the UI thread: Linux nice values are per thread and inherited by the pool's
    // threads, which this thread creates. The UI keeps its frame rate; rendering takes every idle cycle.
    setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), 10);
    RenderJob job;
    uint64_t job_number = 0;
    std::unique_ptr<ThreadPool> pool;
    RenderState state;
    Camera camera{};
    DisplayFrame frame;
    std::shared_ptr<const std::vector<ObjectRef>> ids;
    size_t preview_stage = 0;
    bool have_job = false;
    bool needs_reset = false;
    Clock::time_point started;
    std::atomic<uint64_t> rays{0};
    std::vector<std::shared_ptr<std::vector<float>>> buffers;  // resolved images, reused once the UI lets go
    RenderJob next;  // taken from m_pending under the lock, applied outside it
    bool got_job = false;

    for (;;) {
        {
            std::unique_lock lock(m_mutex);
            bool full = !needs_reset && preview_stage >= std::size(preview_blocks);
            bool all_converged = full && state.film.width() != 0 && state.converged_count ==
                                 static_cast<size_t>(state.film.width()) * state.film.height();
            bool done = have_job && (job.paused || (full && job.spp_target > 0 && state.samples >= job.spp_target) ||
                                     (full && job.settings.noise_threshold > 0.0f && all_converged));
            if (done || !have_job) {
                if (have_job && !frame.idle) {
                    frame.idle = true;
                    publish(frame);
                }
                m_wake.wait(lock, [&] { return m_stop || m_has_pending; });
            }
            if (m_stop) return;
            if (m_has_pending) {
                // Only the hand-off under the lock: the UI may be waiting on it in submit(). Dropping the old
                // job (perhaps the last reference to a large scene) and applying the new one happen after.
                next = std::move(m_pending);
                m_pending = RenderJob{};
                m_has_pending = false;
                m_cancel = false;
                job_number = m_job_number;
                got_job = true;
            }
        }
        if (got_job) {
            got_job = false;
            bool keep_ids = !next.geometry_or_camera_changed && ids && next.settings.width == job.settings.width &&
                            next.settings.height == job.settings.height;
            job = std::move(next);
            next = RenderJob{};
            have_job = true;
            if (!keep_ids) ids.reset();
            // Apply the job to the scene the worker owns: tables in place, nothing rebuilt.
            job.scene->materials = job.materials;
            job.scene->textures = job.textures;
            job.scene->refresh_material_features();  // a material may have become a light: pick its kernel
            for (const RenderJob::Density& d : job.densities) job.scene->set_object_density(d.group, d.object, d.density);
            if (!pool || pool->thread_count() != job.threads) {
                pool.reset();  // its threads end before the new ones start
                pool = std::make_unique<ThreadPool>(job.threads);
            }
            // The accumulation is cleared just before the first full pass, so the first preview is not
            // kept waiting on it.
            needs_reset = true;
            camera = make_camera(job.camera, job.settings.width, job.settings.height, job.scene->render_origin);
            preview_stage = 0;
            started = Clock::now();
            rays = 0;
            frame = DisplayFrame{};  // (no error: a new job starts clean)
            frame.job = job_number;
            frame.width = job.settings.width;
            frame.height = job.settings.height;
            frame.object_ids = ids;
            // Resolve buffers of another size are dropped rather than kept at the largest size ever rendered.
            size_t floats = static_cast<size_t>(job.settings.width) * job.settings.height * 3;
            std::erase_if(buffers, [&](const auto& b) { return b->size() != floats; });
        }

        PassControl control;
        control.cancel = &m_cancel;
        control.rays = &rays;
        bool completed;
        if (preview_stage < std::size(preview_blocks)) {
            int block = preview_blocks[preview_stage];
            auto preview = std::make_shared<std::vector<float>>();
            completed = render_preview(*pool, *job.scene, camera, job.settings, block, *preview, control);
            if (completed) {
                frame.rgb = std::move(preview);
                frame.preview_block = block;
                frame.image_width = (job.settings.width + block - 1) / block;
                frame.image_height = (job.settings.height + block - 1) / block;
                ++preview_stage;
            }
        } else {
            if (needs_reset) {
                if (state.film.width() != job.settings.width || state.film.height() != job.settings.height)
                    state = make_render_state(job.settings);
                else
                    reset(state);
                needs_reset = false;
            }
            completed = render_pass(*pool, *job.scene, camera, job.settings, state, 1, control);
            // Adaptive sampling stops pixels at the pass boundaries glint render uses (16, 32, 64, ... spp),
            // so that the viewer's image is the command line's.
            if (completed && job.settings.noise_threshold > 0.0f && state.samples >= 16 &&
                (state.samples & (state.samples - 1)) == 0)
                update_converged(state, job.settings.noise_threshold);
            if (completed) {
                // Resolve on every thread into a buffer nobody else holds any more (no fresh pages each pass).
                std::shared_ptr<std::vector<float>> out;
                for (auto& b : buffers)
                    if (b.use_count() == 1) out = b;
                if (!out) out = buffers.emplace_back(std::make_shared<std::vector<float>>());
                const Film& film = state.film;
                out->resize(static_cast<size_t>(film.width()) * film.height() * 3);
                constexpr int rows_per_item = 16;
                int items = (film.height() + rows_per_item - 1) / rows_per_item;
                std::vector<Film::RowSummary> errors(static_cast<size_t>(items));
                pool->parallel_for(items, [&](int i) {
                    int y0 = i * rows_per_item, y1 = std::min(y0 + rows_per_item, film.height());
                    film.linear_rgb_rows(y0, y1, out->data());
                    errors[static_cast<size_t>(i)] = film.summarize_rows(y0, y1);
                });
                Film::RowSummary total;
                for (const Film::RowSummary& e : errors) total.add(e);
                frame.rgb = out;
                frame.image_width = job.settings.width;
                frame.image_height = job.settings.height;
                frame.preview_block = 0;
                frame.spp = state.samples;
                frame.relative_error = total.pixels ? total.error_sum / static_cast<double>(total.pixels) : 0.0;
                frame.dropped_samples = total.dropped;
                frame.negative_samples = total.negative;
                frame.self_hits = state.self_hits;
                frame.converged_pixels = state.converged_count;
            }
        }
        if (!completed) continue;  // a new job arrived: pick it up
        frame.seconds = std::chrono::duration<double>(Clock::now() - started).count();
        double pixels = static_cast<double>(job.settings.width) * job.settings.height;
        frame.samples_per_second = frame.spp * pixels / std::max(frame.seconds, 1e-9);
        frame.rays_per_second = rays.load() / std::max(frame.seconds, 1e-9);
        frame.idle = false;
        publish(frame);
        // The object-id image waits until the previews are up, so the picture answers and sharpens first.
        if (!ids && !m_cancel && preview_stage >= std::size(preview_blocks)) {
            std::vector<ObjectRef> v = render_object_ids(*pool, *job.scene, camera, job.settings.width, job.settings.height, control);
            if (!v.empty()) {
                ids = std::make_shared<const std::vector<ObjectRef>>(std::move(v));
                frame.object_ids = ids;
            }
        }
    }
}

}  // namespace glint::viewer
