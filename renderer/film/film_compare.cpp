#include "film/film_compare.h"

#include <algorithm>
#include <cmath>

namespace glint {
namespace {

/// Mean luminance of a pixel and the variance of that mean.
void pixel_estimate(const PixelAccum& p, double* mean, double* variance) {
    if (p.count == 0) {
        *mean = *variance = 0.0;
        return;
    }
    double n = p.count;
    double m = luminance(p.sum[0], p.sum[1], p.sum[2]) / n;
    *mean = m;
    *variance = p.count < 2 ? 0.0 : std::max(0.0, (p.luminance_sq_sum - n * m * m) / (n - 1.0)) / n;
}

struct Sums {
    double mean_a = 0, var_a = 0, mean_b = 0, var_b = 0;
    int pixels = 0;
};

Sums sum_region(const Film& a, const Film& b, int x0, int y0, int x1, int y1) {
    Sums s;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            double ma, va, mb, vb;
            pixel_estimate(a.pixel(x, y), &ma, &va);
            pixel_estimate(b.pixel(x, y), &mb, &vb);
            s.mean_a += ma;
            s.var_a += va;
            s.mean_b += mb;
            s.var_b += vb;
            ++s.pixels;
        }
    return s;
}

/// (relative difference, z) of region sums; z is 0 when neither image has noise nor a difference.
void differences(const Sums& s, double* relative, double* z) {
    double diff = s.mean_b - s.mean_a;
    double sigma = std::sqrt(s.var_a + s.var_b);
    *relative = s.mean_a != 0.0 ? diff / s.mean_a : (diff == 0.0 ? 0.0 : infinity);
    *z = sigma > 0.0 ? diff / sigma : (diff == 0.0 ? 0.0 : std::copysign(infinity, diff));
}

}  // namespace

FilmComparison compare_films(const Film& a, const Film& b, int block) {
    FilmComparison c;
    const int w = std::min(a.width(), b.width()), h = std::min(a.height(), b.height());
    Sums all = sum_region(a, b, 0, 0, w, h);
    if (all.pixels > 0) {
        c.mean_a = all.mean_a / all.pixels;
        c.mean_b = all.mean_b / all.pixels;
    }
    differences(all, &c.mean_relative, &c.mean_z);
    block = std::max(block, 1);
    for (int y0 = 0; y0 < h; y0 += block)
        for (int x0 = 0; x0 < w; x0 += block) {
            Sums s = sum_region(a, b, x0, y0, std::min(x0 + block, w), std::min(y0 + block, h));
            if (s.mean_a == 0.0 && s.mean_b == 0.0) continue;  // black in both: nothing to compare
            ++c.blocks;
            double relative, z;
            differences(s, &relative, &z);
            if (c.blocks == 1 || std::fabs(z) > std::fabs(c.worst_block_z)) {
                c.worst_block_z = z;
                c.worst_block_relative = relative;
                c.worst_block_x = x0;
                c.worst_block_y = y0;
            }
        }
    return c;
}

double normal_two_sided_quantile(double p) {
    // Bisection on erfc(z / sqrt 2) = p: monotonic, and plenty fast for a threshold computed once.
    double lo = 0.0, hi = 40.0;
    for (int i = 0; i < 200; ++i) {
        double mid = 0.5 * (lo + hi);
        if (std::erfc(mid / std::sqrt(2.0)) > p)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

double max_of_normals_threshold(int count, double p) {
    double per_deviate = -std::expm1(std::log1p(-p) / std::max(count, 1));  // 1 - (1 - p)^(1/count)
    return normal_two_sided_quantile(per_deviate);
}

}  // namespace glint
