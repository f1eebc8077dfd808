#include "render/error_bench.h"

#include "render/bench.h"

#include <chrono>
#include <cmath>
#include <limits>

namespace glint {

ImageError image_error(const std::vector<float>& image, const std::vector<float>& reference) {
    ImageError e;
    if (image.size() != reference.size() || image.empty()) return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    for (size_t i = 0; i < image.size(); ++i) {
        double d = static_cast<double>(image[i]) - reference[i], r = reference[i];
        e.mse += d * d;
        e.relmse += d * d / (r * r + 0.01);
    }
    e.mse /= static_cast<double>(image.size());
    e.relmse /= static_cast<double>(image.size());
    return e;
}

std::vector<ErrorRow> run_error_bench(ThreadPool& pool, const CompiledScene& scene, const Camera& camera,
                                      const RenderSettings& base, const std::vector<float>& reference,
                                      const ErrorBenchOptions& options, const std::function<void(const ErrorRow&)>& report) {
    std::vector<ErrorRow> rows;
    for (const ErrorConfig& config : options.configs) {
        RenderSettings settings = base;
        settings.integrator = config.integrator;
        settings.sampler = config.sampler;
        settings.noise_threshold = config.noise_threshold;
        // Per level: sums over seeds. With a time budget, each seed's levels go on while it is under budget,
        // and a level is reported for the seeds that reached it.
        struct Level {
            double cpu = 0, wall = 0, mse = 0, relmse = 0, samples = 0;
            int seeds = 0;
        };
        std::vector<Level> levels;
        for (int k = 0; k < options.seeds; ++k) {
            settings.seed = options.first_seed + static_cast<uint64_t>(k);
            RenderState state = make_render_state(settings);
            double cpu = 0, wall = 0;
            for (int level = 0, spp = 1;; ++level, spp *= 2) {
                if (options.max_seconds <= 0 && spp > options.max_spp) break;
                double cpu0 = process_cpu_seconds();
                auto wall0 = std::chrono::steady_clock::now();
                render_pass(pool, scene, camera, settings, state, spp - state.samples);
                if (config.noise_threshold > 0.0f) update_converged(state, config.noise_threshold);
                cpu += process_cpu_seconds() - cpu0;
                wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
                ImageError e = image_error(state.film.linear_rgb(), reference);
                if (levels.size() <= static_cast<size_t>(level)) levels.resize(static_cast<size_t>(level) + 1);
                Level& l = levels[static_cast<size_t>(level)];
                l.cpu += cpu, l.wall += wall, l.mse += e.mse, l.relmse += e.relmse, ++l.seeds;
                l.samples += static_cast<double>(state.film.total_samples() + state.film.dropped_samples()) /
                             (static_cast<double>(settings.width) * settings.height);
                if (options.max_seconds > 0 && (cpu >= options.max_seconds || spp >= (1 << 24))) break;
            }
        }
        for (size_t level = 0; level < levels.size(); ++level) {
            const Level& l = levels[level];
            if (l.seeds == 0) continue;
            ErrorRow row;
            row.config = config;
            row.spp = 1 << level;
            row.seconds = l.cpu / l.seeds;
            row.wall_seconds = l.wall / l.seeds;
            row.mse = l.mse / l.seeds;
            row.rmse = std::sqrt(row.mse);
            row.relmse = l.relmse / l.seeds;
            row.seeds = l.seeds;
            row.mean_spp = l.samples / l.seeds;
            rows.push_back(row);
            if (report) report(row);
        }
    }
    return rows;
}

double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
        if (!(x[i] > 0) || !(y[i] > 0)) continue;
        double lx = std::log(x[i]), ly = std::log(y[i]);
        sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
        ++n;
    }
    double d = n * sxx - sx * sx;
    if (n < 2 || d == 0) return std::numeric_limits<double>::quiet_NaN();
    return (n * sxy - sx * sy) / d;
}

double log_log_crossing(const std::vector<double>& x, const std::vector<double>& y, double target) {
    for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
        if (!(y[i] <= target)) continue;
        if (i == 0 || !(x[i - 1] > 0) || !(y[i - 1] > 0) || !(x[i] > 0) || !(y[i] > 0)) return x[i];
        double t = (std::log(target) - std::log(y[i - 1])) / (std::log(y[i]) - std::log(y[i - 1]));
        return std::exp(std::log(x[i - 1]) + t * (std::log(x[i]) - std::log(x[i - 1])));
    }
    return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace glint
