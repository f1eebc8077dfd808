#pragma once
// Statistical comparison of two independent renders of the same picture: differences of the image mean and
// of block means, in units of the noise the two films' own per-pixel variances predict, so that noise is
// never reported as a difference.

#include "film/film.h"

namespace glint {

struct FilmComparison {
    double mean_a = 0, mean_b = 0;  ///< mean luminance over the image
    double mean_relative = 0;  ///< (mean_b - mean_a) / mean_a
    double mean_z = 0;  ///< (mean_b - mean_a) over its standard error
    int blocks = 0;  ///< blocks compared (those with any signal)
    double worst_block_z = 0;  ///< the block difference largest in standard errors (signed)
    double worst_block_relative = 0;  ///< that block's relative difference
    int worst_block_x = 0, worst_block_y = 0;  ///< its top-left pixel
};

/// Compares two films of equal size rendered with independent random numbers, over the whole image and in
/// `block` x `block` squares. The standard error of a mean over pixels is the root of the sum of the pixels'
/// variances of their means (the luminance sample variance over the count), which assumes at least two
/// samples a pixel.
FilmComparison compare_films(const Film& a, const Film& b, int block);

/// The |z| a standard normal deviate exceeds with probability `p` (two-sided).
double normal_two_sided_quantile(double p);

/// The |z| threshold for the largest of `count` independent standard normal deviates at family-wise false
/// alarm rate `p` (Sidak correction): the largest exceeds it with probability p when nothing differs.
double max_of_normals_threshold(int count, double p);

}  // namespace glint
