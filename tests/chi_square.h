#pragma once
// Pearson's chi-square goodness-of-fit of samples against the probabilities their distribution should
// give each cell of a grid, as pbrt-v4's and Mitsuba's sampling tests do.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace glint::test {

struct ChiSquare {
    double statistic = 0.0;
    int dof = 0;  ///< cells used minus one
};

/// `sample()` returns a cell coordinate pair (u, v) in [0, 1)^2, or u < 0 for a sample outside the domain
/// (counted against the mass missing from the grid). `mass(i, j)` is the probability of cell (i, j) of an
/// nu x nv grid. Cells expecting fewer than 5 samples are pooled into one.
template <class Sample, class Mass>
ChiSquare chi_square_grid(Sample sample, Mass mass, int nu, int nv, int samples) {
    std::vector<double> observed(static_cast<size_t>(nu) * nv + 1, 0.0);
    for (int i = 0; i < samples; ++i) {
        auto [u, v] = sample();
        if (u < 0.0) {
            observed.back() += 1.0;
            continue;
        }
        int a = std::clamp(static_cast<int>(u * nu), 0, nu - 1), b = std::clamp(static_cast<int>(v * nv), 0, nv - 1);
        observed[static_cast<size_t>(a) * nv + b] += 1.0;
    }
    ChiSquare result;
    double pooled_expected = 0.0, pooled_observed = observed.back(), total_mass = 0.0;
    int used = 0;
    for (int a = 0; a < nu; ++a)
        for (int b = 0; b < nv; ++b) {
            double m = mass(a, b);
            total_mass += m;
            double expected = samples * m, o = observed[static_cast<size_t>(a) * nv + b];
            if (expected < 5.0) {
                pooled_expected += expected;
                pooled_observed += o;
                continue;
            }
            result.statistic += (o - expected) * (o - expected) / expected;
            ++used;
        }
    pooled_expected += samples * std::max(0.0, 1.0 - total_mass);
    if (pooled_expected >= 5.0) {
        result.statistic += (pooled_observed - pooled_expected) * (pooled_observed - pooled_expected) / pooled_expected;
        ++used;
    } else {
        EXPECT_LE(pooled_observed, 5.0 + 5.0 * pooled_expected) << "samples where the distribution has (almost) no mass";
    }
    result.dof = used - 1;
    return result;
}

/// Upper critical value of chi-square at significance 1e-4 (Wilson-Hilferty approximation).
inline double chi_square_critical(int dof) {
    const double z = 3.719;  // standard normal quantile at 1 - 1e-4
    double k = dof, h = 2.0 / (9.0 * k);
    return k * std::pow(1.0 - h + z * std::sqrt(h), 3.0);
}

}  // namespace glint::test
