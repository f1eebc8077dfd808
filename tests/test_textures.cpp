#include "test_util.h"

#include "film/image_io.h"
#include "texture/texture.h"

#include <cstdio>
#include <set>

using namespace glint;

TEST(Texture, CheckerAlternatesByCellIndexSum) {
    Texture t{TextureType::checker};
    t.scale = 0.5f;
    t.even = Color(1, 0, 0);
    t.odd = Color(0, 0, 1);
    EXPECT_EQ(eval_checker(t, Vec3(0.1f, 0.1f, 0.1f)), t.even);  // cell (0,0,0)
    EXPECT_EQ(eval_checker(t, Vec3(0.6f, 0.1f, 0.1f)), t.odd);   // (1,0,0)
    EXPECT_EQ(eval_checker(t, Vec3(0.6f, 0.6f, 0.1f)), t.even);  // (1,1,0)
    EXPECT_EQ(eval_checker(t, Vec3(-0.1f, 0.1f, 0.1f)), t.odd);  // (-1,0,0): negative cells alternate too
    EXPECT_EQ(eval_checker(t, Vec3(-0.6f, 0.1f, 0.1f)), t.even);
    EXPECT_EQ(eval_checker(t, Vec3(1e20f, 0, 0)), eval_checker(t, Vec3(1e20f, 0, 0)));  // defined far away
}

TEST(Texture, ImageLookupIsNearestTexelWithRowZeroAtTop) {
    // A 4x2 PNG: top row red, bottom row green, the last column blue.
    std::vector<uint8_t> rgb(4 * 2 * 3, 0);
    for (int x = 0; x < 4; ++x) {
        rgb[(0 * 4 + x) * 3 + 0] = 255;
        rgb[(1 * 4 + x) * 3 + 1] = 255;
    }
    rgb[(0 * 4 + 3) * 3 + 0] = 0;
    rgb[(0 * 4 + 3) * 3 + 2] = 255;
    std::string path = glint::test::temp_path("texture_test.png");
    ASSERT_TRUE(save_png(path, 4, 2, rgb).ok());
    Result<Image> img = load_image(path);
    ASSERT_TRUE(img.ok()) << img.error();
    EXPECT_EQ(img->width, 4);
    EXPECT_EQ(eval_image(*img, Vec2(0.1f, 0.9f)), Color(1, 0, 0));  // v near 1 is the top row
    EXPECT_EQ(eval_image(*img, Vec2(0.1f, 0.1f)), Color(0, 1, 0));
    EXPECT_EQ(eval_image(*img, Vec2(0.99f, 0.99f)), Color(0, 0, 1));
    EXPECT_EQ(eval_image(*img, Vec2(1.0f, 1.0f)), Color(0, 0, 1));  // clamped at the edge
    // 8-bit values decode with gamma 2.2.
    rgb.assign(3, 128);
    ASSERT_TRUE(save_png(path, 1, 1, rgb).ok());
    img = load_image(path);
    ASSERT_TRUE(img.ok());
    EXPECT_NEAR(img->texels[0].r, std::pow(128.0f / 255.0f, 2.2f), 1e-6f);
    std::remove(path.c_str());
}

TEST(Texture, MissingImageFileIsAnErrorNamingThePath) {
    Result<Image> img = load_image("/nonexistent/earth.jpg");
    ASSERT_FALSE(img.ok());
    EXPECT_NE(img.error().find("/nonexistent/earth.jpg"), std::string::npos);
}

TEST(Texture, PerlinTableAndNoiseProperties) {
    GlibcRandom rand(1);
    PerlinTable table = make_perlin_table(rand);
    for (const Vec3& g : table.gradients) EXPECT_NEAR(length(g), 1.0f, 1e-5f);
    for (const auto* perm : {&table.perm_x, &table.perm_y, &table.perm_z}) {
        std::set<int> values(perm->begin(), perm->end());
        EXPECT_EQ(values.size(), 256u);  // a permutation
    }
    // The first gradient is the normalised first three draws, z then y then x.
    GlibcRandom again(1);
    double z = again.uniform(-1, 1), y = again.uniform(-1, 1), x = again.uniform(-1, 1);
    double len = std::sqrt(x * x + y * y + z * z);
    EXPECT_NEAR(table.gradients[0].x, x / len, 1e-6);
    EXPECT_NEAR(table.gradients[0].z, z / len, 1e-6);
    // Gradient noise vanishes on lattice points, varies between them, stays bounded.
    EXPECT_NEAR(perlin_noise(table, Vec3(3, -2, 7)), 0.0f, 1e-6f);
    float lo = 1, hi = -1;
    Rng rng(1, 1);
    for (int i = 0; i < 10000; ++i) {
        Vec3 p(rng.next_float() * 50, rng.next_float() * 50, rng.next_float() * 50);
        float n = perlin_noise(table, p);
        lo = std::min(lo, n);
        hi = std::max(hi, n);
        EXPECT_GE(perlin_turbulence(table, p), 0.0f);
    }
    EXPECT_LT(lo, -0.3f);
    EXPECT_GT(hi, 0.3f);
    EXPECT_GE(lo, -1.8f);
    EXPECT_LE(hi, 1.8f);
    // The marble texture is grey, in [0, 1].
    Texture t{TextureType::noise};
    t.scale = 4.0f;
    Color c = eval_noise(t, table, Vec3(0.3f, 1.2f, -0.7f));
    EXPECT_EQ(c.r, c.g);
    EXPECT_GE(c.r, 0.0f);
    EXPECT_LE(c.r, 1.0f);
}
