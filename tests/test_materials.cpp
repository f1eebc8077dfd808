#include "test_util.h"

#include "chi_square.h"

#include "material/material.h"
#include "math/sampling.h"

#include <algorithm>
#include <vector>

using namespace glint;

namespace {
ShadingPoint up_facing() {
    ShadingPoint sp;
    sp.n = Vec3(0, 0, 1);
    sp.front_face = true;
    return sp;
}
}  // namespace

TEST(Material, LambertianIsCosineDistributedAboutTheNormal) {
    Material m{MaterialType::lambertian};
    Rng rng(1, 2);
    double mean_cos = 0, mean_cos2 = 0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        Scatter s;
        ASSERT_TRUE(sample_scatter(m, Color(0.5f), Vec3(0, 0, -1), up_facing(), rng, &s));
        ASSERT_GE(s.direction.z, 0.0f);
        EXPECT_NEAR(length(s.direction), 1.0f, 1e-5f);
        EXPECT_EQ(s.attenuation, Color(0.5f));
        mean_cos += s.direction.z;
        mean_cos2 += s.direction.z * s.direction.z;
    }
    // For pdf cos(theta) / pi: E[cos] = 2/3, E[cos^2] = 1/2.
    EXPECT_NEAR(mean_cos / n, 2.0 / 3.0, 0.005);
    EXPECT_NEAR(mean_cos2 / n, 0.5, 0.005);
}

TEST(Material, MetalReflectsAndFuzzStaysAboveTheSurface) {
    Material m{MaterialType::metal};
    Rng rng(3, 4);
    Vec3 d = normalize(Vec3(1, 0, -1));
    Scatter s;
    ASSERT_TRUE(sample_scatter(m, Color(0.9f), d, up_facing(), rng, &s));
    EXPECT_NEAR(length(s.direction - normalize(Vec3(1, 0, 1))), 0.0f, 1e-6f);
    m.fuzz = 1.0f;
    int absorbed = 0;
    for (int i = 0; i < 10000; ++i) {
        if (sample_scatter(m, Color(0.9f), normalize(Vec3(1, 0, -0.2f)), up_facing(), rng, &s))
            EXPECT_GT(s.direction.z, 0.0f);
        else
            ++absorbed;
    }
    EXPECT_GT(absorbed, 0);  // grazing fuzzy reflections sometimes point into the surface and are absorbed
}

TEST(Material, DielectricRefractsReflectsAndTotallyReflects) {
    Material m{MaterialType::dielectric};
    Rng rng(5, 6);
    Scatter s;
    // Index 1: every ray passes straight through.
    m.eta = 1.0f;
    Vec3 d = normalize(Vec3(0.3f, 0, -1));
    ASSERT_TRUE(sample_scatter(m, Color(0.2f), d, up_facing(), rng, &s));
    EXPECT_NEAR(length(s.direction - d), 0.0f, 1e-6f);
    EXPECT_EQ(s.attenuation, Color(1.0f));  // glass does not absorb, whatever its texture
    // Glass at normal incidence reflects Schlick's 4%.
    m.eta = 1.5f;
    int reflected = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        ASSERT_TRUE(sample_scatter(m, Color(1.0f), Vec3(0, 0, -1), up_facing(), rng, &s));
        if (s.direction.z > 0) ++reflected;
    }
    EXPECT_NEAR(reflected / double(n), 0.04, 0.002);
    // Inside the glass (back face) beyond the critical angle every ray reflects.
    ShadingPoint inside = up_facing();
    inside.front_face = false;
    float angle = std::asin(1.0f / 1.5f) + 0.05f;
    Vec3 grazing(std::sin(angle), 0, -std::cos(angle));
    for (int i = 0; i < 1000; ++i) {
        ASSERT_TRUE(sample_scatter(m, Color(1.0f), grazing, inside, rng, &s));
        EXPECT_GT(s.direction.z, 0.0f);
    }
}

TEST(Material, DiffuseLightEmitsByFaceAndNeverScatters) {
    Material two{MaterialType::diffuse_light};
    Material one = two;
    one.two_sided = false;
    Color e(4.0f);
    EXPECT_EQ(eval_emission(two, e, true), e);
    EXPECT_EQ(eval_emission(two, e, false), e);
    EXPECT_EQ(eval_emission(one, e, true), e);
    EXPECT_EQ(eval_emission(one, e, false), Color(0.0f));
    EXPECT_EQ(eval_emission(Material{MaterialType::lambertian}, e, true), Color(0.0f));
    Rng rng(1, 1);
    Scatter s;
    EXPECT_FALSE(sample_scatter(two, e, Vec3(0, 0, -1), up_facing(), rng, &s));
}

TEST(Material, IsotropicScattersUniformly) {
    Material m{MaterialType::isotropic};
    Rng rng(8, 9);
    Vec3 mean(0.0f);
    int forward = 0;
    const int n = 50000;
    for (int i = 0; i < n; ++i) {
        Scatter s;
        ASSERT_TRUE(sample_scatter(m, Color(0.7f), Vec3(0, 0, -1), up_facing(), rng, &s));
        mean += s.direction;
        forward += s.direction.z < 0;
    }
    EXPECT_LT(length(mean / float(n)), 0.02f);
    EXPECT_NEAR(forward / double(n), 0.5, 0.01);
}

namespace {

/// Pearson's chi-square of scattered directions against a pdf isotropic in phi about +z, given by its mass
/// between two values of cos theta; 10 x 20 cells over (cos theta, phi).
template <class Sample, class BinProbability>
double chi_square(Sample sample, BinProbability probability, int samples, int* dof) {
    constexpr int mu_bins = 10, phi_bins = 20;
    auto cell = [&] {
        Vec3 d = sample();
        double mu = std::clamp(static_cast<double>(d.z), -1.0, 1.0);
        return std::pair{(mu + 1.0) / 2.0, (std::atan2(d.y, d.x) + pi) / (2.0 * pi)};
    };
    auto mass = [&](int a, int) {
        return probability(-1.0 + 2.0 * a / mu_bins, -1.0 + 2.0 * (a + 1) / mu_bins) / phi_bins;
    };
    test::ChiSquare c = test::chi_square_grid(cell, mass, mu_bins, phi_bins, samples);
    *dof = c.dof;
    return c.statistic;
}

using test::chi_square_critical;

/// A sampler of the directions a material scatters a ray arriving straight down onto up_facing().
auto scattered_directions(Material m, Rng& rng) {
    return [m, &rng] {
        Scatter s;
        sample_scatter(m, Color(1.0f), Vec3(0, 0, -1), up_facing(), rng, &s);
        return s.direction;
    };
}

/// cos(theta) / pi over the upper hemisphere: the mass between mu0 and mu1 is mu1^2 - mu0^2.
double cosine_bin_mass(double mu0, double mu1) {
    return mu1 <= 0.0 ? 0.0 : mu1 * mu1 - std::max(mu0, 0.0) * std::max(mu0, 0.0);
}

}  // namespace

TEST(Material, LambertianPassesChiSquareAgainstCosinePdf) {
    Rng rng(11, 12);
    int dof = 0;
    double chi2 = chi_square(scattered_directions(Material{MaterialType::lambertian}, rng), cosine_bin_mass, 200000, &dof);
    EXPECT_LT(chi2, chi_square_critical(dof)) << "dof " << dof;
}

TEST(Material, IsotropicPassesChiSquareAgainstUniformSpherePdf) {
    Rng rng(13, 14);
    int dof = 0;
    double chi2 = chi_square(scattered_directions(Material{MaterialType::isotropic}, rng),
                             [](double mu0, double mu1) { return (mu1 - mu0) / 2.0; }, 200000, &dof);
    EXPECT_LT(chi2, chi_square_critical(dof)) << "dof " << dof;
}

TEST(Material, IsotropicChiSquareCatchesAForwardBias) {
    // Directions biased 5% towards +z are not uniform on the sphere.
    Rng rng(17, 18);
    int dof = 0;
    double chi2 = chi_square(
        [&] { return safe_normalize(sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float())) + Vec3(0, 0, 0.05f)); },
        [](double mu0, double mu1) { return (mu1 - mu0) / 2.0; }, 200000, &dof);
    EXPECT_GT(chi2, chi_square_critical(dof));
}

TEST(Material, ChiSquareCatchesAWrongPdf) {
    // The check must be able to fail: uniform hemisphere directions are not cosine-distributed.
    Rng rng(15, 16);
    int dof = 0;
    double chi2 = chi_square(
        [&] {
            Vec3 d = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            return Vec3(d.x, d.y, std::fabs(d.z));
        },
        cosine_bin_mass, 200000, &dof);
    EXPECT_GT(chi2, chi_square_critical(dof));
}

namespace {

/// The fuzzy mirror's lobe at normal incidence, as the books define it: the direction of r + f s for the
/// mirror direction r = +z and s uniform on the unit sphere. Its mass between two cosines about r, by
/// quadrature over s (cos beta uniform in [-1, 1], where beta is the angle of s from r): independent of the
/// sampling code, and exact to 1e-6.
double fuzzy_lobe_mass(double fuzz, double mu0, double mu1) {
    const int steps = 200000;
    double inside = 0.0;
    for (int i = 0; i < steps; ++i) {
        double cb = -1.0 + 2.0 * (i + 0.5) / steps, sb = std::sqrt(std::max(0.0, 1.0 - cb * cb));
        double z = 1.0 + fuzz * cb, x = fuzz * sb;
        double mu = z / std::sqrt(x * x + z * z);
        inside += (mu >= mu0 && mu < mu1) ? 1.0 : 0.0;
    }
    return inside / steps;
}

/// Chi-square of the metal's scattered directions at normal incidence against the lobe of fuzz `model_fuzz`,
/// in 12 bins of cos theta over the lobe's cone and 16 of phi.
test::ChiSquare metal_lobe_chi_square(float fuzz, double model_fuzz, uint64_t seed) {
    Material m{MaterialType::metal};
    m.fuzz = fuzz;
    Rng rng(seed, 3);
    // The lobe's cone, widened by far more than float rounding: its edge is where the density peaks.
    const double mu_min = std::sqrt(1.0 - model_fuzz * model_fuzz) - 1e-5;
    const int mu_bins = 12, phi_bins = 16;
    auto cell = [&] {
        Scatter s;
        if (!sample_scatter(m, Color(1.0f), Vec3(0, 0, -1), up_facing(), rng, &s)) return std::pair{-1.0, 0.0};
        double mu = s.direction.z;
        return std::pair{(mu - mu_min) / (1.0 - mu_min), (std::atan2(s.direction.y, s.direction.x) + pi) / (2.0 * pi)};
    };
    std::vector<double> mu_mass(mu_bins);
    for (int a = 0; a < mu_bins; ++a)
        mu_mass[static_cast<size_t>(a)] = fuzzy_lobe_mass(model_fuzz, mu_min + (1.0 - mu_min) * a / mu_bins,
                                                          a + 1 == mu_bins ? 1.0 + 1e-9 : mu_min + (1.0 - mu_min) * (a + 1) / mu_bins);
    return test::chi_square_grid(cell, [&](int a, int) { return mu_mass[static_cast<size_t>(a)] / phi_bins; }, mu_bins,
                                 phi_bins, 200000);
}

}  // namespace

TEST(Material, FuzzyMetalPassesChiSquareAgainstItsLobe) {
    for (float fuzz : {0.1f, 0.5f, 0.9f}) {
        test::ChiSquare c = metal_lobe_chi_square(fuzz, fuzz, 21);
        EXPECT_LT(c.statistic, chi_square_critical(c.dof)) << "fuzz " << fuzz << ", dof " << c.dof;
    }
}

TEST(Material, FuzzyMetalChiSquareCatchesAWrongLobe) {
    // Samples of fuzz 0.5 against the lobe of fuzz 0.55: a 10% error in the lobe's width must show.
    test::ChiSquare c = metal_lobe_chi_square(0.5f, 0.55, 22);
    EXPECT_GT(c.statistic, chi_square_critical(c.dof));
}

TEST(Material, FuzzyMetalAbsorbsTheShareOfItsLobeBelowTheSurface) {
    // At 60 degrees from the normal with fuzz 1, r + s falls below the surface for the offsets s in a
    // spherical cap; the absorbed share must match the cap's area fraction (binomial z within 4).
    Material m{MaterialType::metal};
    m.fuzz = 1.0f;
    Vec3 in = normalize(Vec3(std::sin(radians(60.0f)), 0.0f, -std::cos(radians(60.0f))));
    Vec3 r = reflect(in, Vec3(0, 0, 1));
    // r + s lies below the plane z = 0 when s.z < -r.z: a spherical cap of area fraction (1 - r.z) / 2.
    double expected = (1.0 - r.z) / 2.0;
    Rng rng(23, 4);
    const int n = 200000;
    int absorbed = 0;
    for (int i = 0; i < n; ++i) {
        Scatter s;
        absorbed += !sample_scatter(m, Color(1.0f), in, up_facing(), rng, &s);
    }
    double z = (absorbed - n * expected) / std::sqrt(n * expected * (1.0 - expected));
    EXPECT_LT(std::fabs(z), 4.0) << absorbed << " absorbed of " << n << ", expected " << n * expected;
}
