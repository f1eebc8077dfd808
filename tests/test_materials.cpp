#include "test_util.h"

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

/// Pearson's chi-square of scattered directions against a pdf given as its integral over (cos theta, phi)
/// bins about +z; returns the statistic, with `dof` set to the number of bins used minus one.
template <class Sample, class BinProbability>
double chi_square(Sample sample, BinProbability probability, int samples, int* dof) {
    constexpr int mu_bins = 10, phi_bins = 20;
    std::vector<double> observed(mu_bins * phi_bins, 0.0);
    for (int i = 0; i < samples; ++i) {
        Vec3 d = sample();
        double mu = std::clamp(static_cast<double>(d.z), -1.0, 1.0);
        double phi = std::atan2(d.y, d.x) + pi;
        int a = std::min(static_cast<int>((mu + 1.0) / 2.0 * mu_bins), mu_bins - 1);
        int b = std::min(static_cast<int>(phi / (2.0 * pi) * phi_bins), phi_bins - 1);
        observed[a * phi_bins + b] += 1.0;
    }
    double chi2 = 0.0;
    int used = 0;
    for (int a = 0; a < mu_bins; ++a)
        for (int b = 0; b < phi_bins; ++b) {
            double mu0 = -1.0 + 2.0 * a / mu_bins, mu1 = -1.0 + 2.0 * (a + 1) / mu_bins;
            double expected = samples * probability(mu0, mu1) / phi_bins;  // both pdfs below are isotropic in phi
            double o = observed[a * phi_bins + b];
            if (expected < 5.0) {
                EXPECT_EQ(o, 0.0) << "samples where the pdf is zero, bin " << a << "," << b;
                continue;
            }
            chi2 += (o - expected) * (o - expected) / expected;
            ++used;
        }
    *dof = used - 1;
    return chi2;
}

/// Upper critical value of chi-square at significance 1e-4 (Wilson-Hilferty approximation).
double chi_square_critical(int dof) {
    const double z = 3.719;  // standard normal quantile at 1 - 1e-4
    double k = dof, h = 2.0 / (9.0 * k);
    return k * std::pow(1.0 - h + z * std::sqrt(h), 3.0);
}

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
