#include "render/stress.h"

#include "render/bench.h"
#include "scene/compiled_scene.h"
#include "scene/scene_transform.h"

namespace glint {
bool StressReport::pass() const {
    for (const StressRow& r : rows)
        if (!r.pass) return false;
    return true;
}

Result<StressReport> run_stress(const Scene& scene, const StressSettings& s,
                                const std::function<void(const StressRow&)>& progress) {
    Result<CompiledScene> unit = compile_scene(scene, s.compile);
    if (!unit) return Error{unit.error()};
    RenderSettings settings;
    settings.width = s.width;
    settings.height = s.height > 0 ? s.height
                                   : std::max(1, static_cast<int>(static_cast<double>(s.width) * scene.defaults.height /
                                                                  scene.defaults.width));
    settings.samples_per_pixel = s.samples_per_pixel;
    settings.max_depth = s.max_depth > 0 ? s.max_depth : scene.defaults.max_depth;
    settings.seed = s.seed;
    settings.integrator = s.integrator;
    settings.sampler = s.sampler;
    ThreadPool pool(s.threads > 0 ? s.threads : ThreadPool::hardware_threads());

    StressReport report;
    report.width = settings.width;
    report.height = settings.height;
    report.samples_per_pixel = settings.samples_per_pixel;
    report.max_depth = settings.max_depth;
    report.block = s.block > 0 ? s.block : std::max(1, std::min(settings.width, settings.height) / 5);

    TimedRender reference = render_timed(pool, scene.camera, *unit, settings);
    report.reference_seconds = reference.wall_seconds;
    report.reference_rays = reference.rays;
    if (progress) {
        StressRow r;
        r.comparison = compare_films(reference.state.film, reference.state.film, report.block);
        r.seconds = reference.wall_seconds;
        r.rays = reference.rays;
        r.dropped = reference.state.film.dropped_samples();
        r.negative = reference.state.film.negative_samples();
        r.self_hits = reference.state.self_hits;
        r.pass = true;
        progress(r);
    }

    uint64_t k = 0;
    for (double scale : s.scales)
        for (double offset : s.offsets) {
            StressRow row;
            row.scale = scale;
            row.offset = offset;
            Scene variant = scale_and_move(scene, scale, offset * s.offset_direction);
            Result<CompiledScene> compiled = compile_scene(variant, s.compile);
            ++k;
            if (!compiled) {
                row.compiled = false;
                row.error = compiled.error();
            } else {
                RenderSettings vs = settings;
                vs.seed = s.seed + k;
                TimedRender r = render_timed(pool, variant.camera, *compiled, vs);
                row.comparison = compare_films(reference.state.film, r.state.film, report.block);
                row.block_threshold = max_of_normals_threshold(row.comparison.blocks, s.block_false_alarm);
                row.seconds = r.wall_seconds;
                row.rays = r.rays;
                row.dropped = r.state.film.dropped_samples();
                row.negative = r.state.film.negative_samples();
                row.self_hits = r.state.self_hits;
                row.pass = row.dropped == 0 && row.negative == 0 && row.self_hits == 0 &&
                           std::fabs(row.comparison.mean_z) <= s.mean_sigmas &&
                           std::fabs(row.comparison.worst_block_z) <= row.block_threshold;
            }
            if (progress) progress(row);
            report.rows.push_back(row);
        }
    return report;
}

}  // namespace glint
