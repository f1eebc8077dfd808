#pragma once
// The viewer's render thread and its one hand-off object. The UI submits a job (what to render); the worker
// cancels the pass under way, applies the job, resets the accumulation and renders, first a few preview
// passes at reduced resolution and then full-resolution passes of one sample each, publishing a frame after
// each. The UI takes the newest frame whenever it likes and never waits on a pass.

#include "render/render.h"

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace glint::viewer {

/// Everything that determines the picture. A new job restarts the accumulation.
struct RenderJob {
    std::shared_ptr<CompiledScene> scene;  ///< owned by the worker once submitted: the UI never touches it again
    std::vector<Material> materials;  ///< tables applied to the scene in place (no BVH rebuild)
    std::vector<Texture> textures;
    struct Density {
        uint32_t group, object;
        float density;
    };
    std::vector<Density> densities;  ///< media densities, applied in place
    CameraDesc camera;
    RenderSettings settings;
    int spp_target = 0;  ///< stop after this many samples per pixel; 0 = never
    int threads = 2;
    bool paused = false;
    bool geometry_or_camera_changed = true;  ///< false for material-only edits: the object-id image is kept
};

/// What the UI displays: the newest published image and the numbers about it.
struct DisplayFrame {
    uint64_t version = 0;  ///< increases with every publication
    uint64_t job = 0;  ///< the job it belongs to
    int width = 0, height = 0;  ///< of the render
    int image_width = 0, image_height = 0;  ///< of `rgb`: the render's, or a preview's reduced size
    std::shared_ptr<const std::vector<float>> rgb;  ///< linear, row-major from the top; shared, never copied
    int spp = 0;  ///< accumulated samples per pixel (0 while previewing)
    int preview_block = 0;  ///< > 0: a preview at one sample per block x block pixels
    double seconds = 0;  ///< since the job started
    double samples_per_second = 0, rays_per_second = 0;
    double relative_error = 0;  ///< Film::mean_relative_error of the accumulation
    uint64_t dropped_samples = 0;  ///< non-finite samples left out of the accumulation
    uint64_t negative_samples = 0;  ///< samples with a negative component
    uint64_t self_hits = 0;  ///< rays that re-hit the surface they left (RenderState::self_hits)
    size_t converged_pixels = 0;  ///< adaptive sampling: pixels no longer sampled
    std::string error;  ///< why the last job stopped (memory exhausted, ...), empty while all is well
    bool idle = false;  ///< the target is reached or the worker is paused
    std::shared_ptr<const std::vector<ObjectRef>> object_ids;  ///< per pixel, for selection highlights
};

class RenderWorker {
public:
    RenderWorker();
    ~RenderWorker();
    RenderWorker(const RenderWorker&) = delete;
    RenderWorker& operator=(const RenderWorker&) = delete;

    /// Replaces the job; the pass under way is cancelled at its next tile. Returns the job's number.
    uint64_t submit(RenderJob job);
    /// Copies the newest frame into `out` when it is newer than `out.version`. Never blocks on rendering.
    bool take_frame(DisplayFrame& out);

private:
    void run();
    void run_jobs();
    void publish(DisplayFrame& frame);

    std::mutex m_mutex;
    std::condition_variable m_wake;
    RenderJob m_pending;
    bool m_has_pending = false;
    uint64_t m_job_number = 0;
    bool m_stop = false;
    std::atomic<bool> m_cancel{false};

    std::mutex m_frame_mutex;
    DisplayFrame m_frame;
    std::thread m_thread;  ///< last, so that it starts after every member it uses exists
};

}  // namespace glint::viewer
