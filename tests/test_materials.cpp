#include "test_util.h"

#include "material/material.h"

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
