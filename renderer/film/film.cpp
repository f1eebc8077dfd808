#include "film/film.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace glint {

Film::Film(int width, int height)
    : m_width(width), m_height(height), m_pixels(static_cast<size_t>(width) * static_cast<size_t>(height)) {}

void Film::clear() { std::fill(m_pixels.begin(), m_pixels.end(), PixelAccum{}); }

Color Film::mean(int x, int y) const {
    const PixelAccum& p = pixel(x, y);
    if (p.count == 0) return Color(0.0f);
    double inv = 1.0 / p.count;
    return Color(static_cast<float>(p.sum[0] * inv), static_cast<float>(p.sum[1] * inv), static_cast<float>(p.sum[2] * inv));
}

std::vector<float> Film::linear_rgb() const {
    std::vector<float> out(m_pixels.size() * 3);
    linear_rgb_rows(0, m_height, out.data());
    return out;
}

void Film::linear_rgb_rows(int y0, int y1, float* out) const {
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < m_width; ++x) {
            Color c = mean(x, y);
            float* px = out + (static_cast<size_t>(y) * m_width + x) * 3;
            px[0] = c.r;
            px[1] = c.g;
            px[2] = c.b;
        }
}

uint64_t Film::total_samples() const {
    uint64_t n = 0;
    for (const PixelAccum& p : m_pixels) n += p.count;
    return n;
}

double Film::mean_relative_error() const {
    RowSummary e = summarize_rows(0, m_height);
    return e.pixels ? e.error_sum / static_cast<double>(e.pixels) : std::numeric_limits<double>::infinity();
}

double relative_error(const PixelAccum& p) {
    if (p.count < 2) return std::numeric_limits<double>::infinity();
    double n = p.count;
    double mean = luminance(p.sum[0], p.sum[1], p.sum[2]) / n;
    double variance = std::max(0.0, (p.luminance_sq_sum - n * mean * mean) / (n - 1.0));
    return std::sqrt(variance / n) / std::max(mean, 1e-3);
}

Film::RowSummary Film::summarize_rows(int y0, int y1) const {
    RowSummary e;
    for (size_t i = static_cast<size_t>(y0) * m_width; i < static_cast<size_t>(y1) * m_width; ++i) {
        const PixelAccum& p = m_pixels[i];
        e.dropped += p.dropped;
        e.negative += p.negative;
        if (p.count < 2) continue;
        e.error_sum += relative_error(p);
        ++e.pixels;
    }
    return e;
}

uint64_t Film::dropped_samples() const {
    uint64_t n = 0;
    for (const PixelAccum& p : m_pixels) n += p.dropped;
    return n;
}

uint64_t Film::negative_samples() const {
    uint64_t n = 0;
    for (const PixelAccum& p : m_pixels) n += p.negative;
    return n;
}

uint8_t tonemap_channel(float linear, float exposure) {
    // Written without branches on the value, so that the loop below vectorises; NaN maps to 0.
    float v = linear * exposure;
    v = v > 0.0f ? v : 0.0f;
    float g = std::sqrt(v);
    g = g < 0.999f ? g : 0.999f;
    return static_cast<uint8_t>(256.0f * g);
}

std::vector<uint8_t> tonemap_srgb8(const Film& film, float exposure) { return tonemap_srgb8(film.linear_rgb(), exposure); }

std::vector<uint8_t> tonemap_srgb8(const std::vector<float>& rgb, float exposure) {
    std::vector<uint8_t> out;
    tonemap_srgb8(rgb, exposure, out);
    return out;
}

void tonemap_srgb8(const std::vector<float>& rgb, float exposure, std::vector<uint8_t>& out) {
    out.resize(rgb.size());
    for (size_t i = 0; i < rgb.size(); ++i) out[i] = tonemap_channel(rgb[i], exposure);
}

}  // namespace glint
