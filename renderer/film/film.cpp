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
    for (int y = 0; y < m_height; ++y)
        for (int x = 0; x < m_width; ++x) {
            Color c = mean(x, y);
            size_t i = (static_cast<size_t>(y) * m_width + x) * 3;
            out[i] = c.r;
            out[i + 1] = c.g;
            out[i + 2] = c.b;
        }
    return out;
}

uint64_t Film::total_samples() const {
    uint64_t n = 0;
    for (const PixelAccum& p : m_pixels) n += p.count;
    return n;
}

double Film::mean_relative_error() const {
    double total = 0.0;
    size_t counted = 0;
    for (const PixelAccum& p : m_pixels) {
        if (p.count < 2) continue;
        double n = p.count;
        double mean = luminance(p.sum[0], p.sum[1], p.sum[2]) / n;
        double variance = std::max(0.0, (p.luminance_sq_sum - n * mean * mean) / (n - 1.0));
        total += std::sqrt(variance / n) / std::max(mean, 1e-3);
        ++counted;
    }
    return counted ? total / static_cast<double>(counted) : std::numeric_limits<double>::infinity();
}

uint64_t Film::dropped_samples() const {
    uint64_t n = 0;
    for (const PixelAccum& p : m_pixels) n += p.dropped;
    return n;
}

uint8_t tonemap_channel(float linear, float exposure) {
    float v = linear * exposure;
    float g = v > 0.0f ? std::sqrt(v) : 0.0f;
    return static_cast<uint8_t>(256.0f * std::clamp(g, 0.0f, 0.999f));
}

std::vector<uint8_t> tonemap_srgb8(const Film& film, float exposure) { return tonemap_srgb8(film.linear_rgb(), exposure); }

std::vector<uint8_t> tonemap_srgb8(const std::vector<float>& rgb, float exposure) {
    std::vector<uint8_t> out(rgb.size());
    for (size_t i = 0; i < rgb.size(); ++i) out[i] = tonemap_channel(rgb[i], exposure);
    return out;
}

}  // namespace glint
