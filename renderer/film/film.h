#pragma once
// Per-pixel accumulation of radiance samples: linear RGB sums, a luminance square sum for variance
// estimates, and counts. Non-finite samples are dropped and counted, never averaged in.

#include "math/math.h"

#include <cstdint>
#include <vector>

namespace glint {

struct PixelAccum {
    double sum[3] = {0.0, 0.0, 0.0};
    double luminance_sq_sum = 0.0;
    uint32_t count = 0;  ///< finite samples added
    uint32_t dropped = 0;  ///< NaN or infinite samples rejected
    uint32_t negative = 0;  ///< finite samples with a negative component (added, but counted: radiance is >= 0)
};

/// The relative standard error of a pixel's mean luminance: the standard error over max(mean, 1e-3);
/// infinity below two samples.
double relative_error(const PixelAccum& p);

class Film {
public:
    Film() = default;
    Film(int width, int height);

    int width() const { return m_width; }
    int height() const { return m_height; }
    void clear();

    /// Adds one radiance sample to pixel (x, y) (row 0 at the top), or counts it as dropped when not finite.
    void add_sample(int x, int y, Color radiance) {
        PixelAccum& p = m_pixels[static_cast<size_t>(y) * m_width + x];
        if (!is_finite(radiance)) {
            ++p.dropped;
            return;
        }
        if (radiance.r < 0.0f || radiance.g < 0.0f || radiance.b < 0.0f) ++p.negative;
        p.sum[0] += radiance.r;
        p.sum[1] += radiance.g;
        p.sum[2] += radiance.b;
        double l = luminance(radiance);
        p.luminance_sq_sum += l * l;
        ++p.count;
    }

    const PixelAccum& pixel(int x, int y) const { return m_pixels[static_cast<size_t>(y) * m_width + x]; }
    /// Mean radiance of a pixel (black before its first sample).
    Color mean(int x, int y) const;
    /// Mean radiance of every pixel, row-major from the top, 3 floats a pixel.
    std::vector<float> linear_rgb() const;
    /// The same for rows [y0, y1) only, written at their place in `out` (width x height x 3 floats), so that
    /// threads can share the work.
    void linear_rgb_rows(int y0, int y1, float* out) const;
    uint64_t total_samples() const;
    /// Mean over pixels of the relative standard error of each pixel's mean luminance (standard error over
    /// max(mean, 1e-3)): an estimate of the noise left. Pixels with fewer than two samples are skipped;
    /// infinity when none has two.
    double mean_relative_error() const;
    /// The parts of mean_relative_error() for rows [y0, y1) (the sum of the pixels' relative errors and their
    /// count), with the rows' dropped and negative sample counts, so that threads can share the work.
    struct RowSummary {
        double error_sum = 0.0;
        size_t pixels = 0;
        uint64_t dropped = 0, negative = 0;
        void add(const RowSummary& o) {
            error_sum += o.error_sum;
            pixels += o.pixels;
            dropped += o.dropped;
            negative += o.negative;
        }
    };
    RowSummary summarize_rows(int y0, int y1) const;
    uint64_t dropped_samples() const;
    uint64_t negative_samples() const;

private:
    int m_width = 0;
    int m_height = 0;
    std::vector<PixelAccum> m_pixels;
};

/// The books' display transform: exposure, gamma 2 (square root), clamp to [0, 0.999], times 256, truncated.
uint8_t tonemap_channel(float linear, float exposure = 1.0f);
/// 8-bit RGB display pixels of the film's means, row-major from the top.
std::vector<uint8_t> tonemap_srgb8(const Film& film, float exposure = 1.0f);
/// The same for linear RGB floats, 3 a pixel.
std::vector<uint8_t> tonemap_srgb8(const std::vector<float>& rgb, float exposure = 1.0f);
/// The same into `out`, reusing its storage (a display that resolves every frame avoids fresh pages).
void tonemap_srgb8(const std::vector<float>& rgb, float exposure, std::vector<uint8_t>& out);

}  // namespace glint
