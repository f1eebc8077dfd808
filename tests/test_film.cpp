#include "test_util.h"

#include "film/film.h"
#include "film/image_io.h"

#include <stb_image.h>

#include <cstdio>
#include <fstream>

using namespace glint;
using glint::test::temp_path;

namespace {
bool file_exists(const std::string& p) { return std::ifstream(p).good(); }
}  // namespace

TEST(Film, NonFiniteSamplesAreDroppedAndCounted) {
    Film film(2, 1);
    film.add_sample(0, 0, Color(1.0f));
    film.add_sample(0, 0, Color(NAN, 0, 0));
    film.add_sample(0, 0, Color(0, INFINITY, 0));
    film.add_sample(0, 0, Color(3.0f));
    EXPECT_EQ(film.mean(0, 0), Color(2.0f));
    EXPECT_EQ(film.pixel(0, 0).count, 2u);
    EXPECT_EQ(film.dropped_samples(), 2u);
    EXPECT_EQ(film.mean(1, 0), Color(0.0f));
    EXPECT_EQ(film.total_samples(), 2u);
}

TEST(Film, BooksToneMap) {
    EXPECT_EQ(tonemap_channel(0.0f), 0);
    EXPECT_EQ(tonemap_channel(-1.0f), 0);
    EXPECT_EQ(tonemap_channel(0.25f), 128);  // sqrt(0.25) * 256
    EXPECT_EQ(tonemap_channel(1.0f), 255);   // clamped to 0.999
    EXPECT_EQ(tonemap_channel(100.0f), 255);
    EXPECT_EQ(tonemap_channel(0.0625f, 4.0f), 128);  // exposure scales before the curve
}

TEST(ImageIo, PfmRoundTripIsExactAndStoredBottomUp) {
    std::vector<float> rgb = {1, 2, 3, 4, 5, 6, 0.5f, 0.25f, 0.125f, -1, 1e-8f, 65504};  // 2x2
    std::string path = temp_path("roundtrip.pfm");
    ASSERT_TRUE(save_pfm(path, 2, 2, rgb).ok());
    std::ifstream in(path, std::ios::binary);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, "PF");
    std::getline(in, header);
    EXPECT_EQ(header, "2 2");
    std::getline(in, header);
    EXPECT_EQ(header, "-1.0");
    float first[3];
    in.read(reinterpret_cast<char*>(first), sizeof first);
    EXPECT_EQ(first[0], 0.5f);  // the file starts with the bottom row
    Result<FloatImage> back = load_pfm(path);
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(back->rgb, rgb);
    std::remove(path.c_str());
}

TEST(ImageIo, FailedWritesLeaveNothingBehind) {
    std::string missing_dir = temp_path("no/such/dir/out.png");
    Status s = save_png(missing_dir, 1, 1, {0, 0, 0});
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().find("out.png"), std::string::npos);
    EXPECT_FALSE(check_writable(missing_dir).ok());
    EXPECT_FALSE(file_exists(missing_dir));
    // A good write replaces the old file whole and leaves no temporary file.
    std::string path = temp_path("atomic.png");
    ASSERT_TRUE(save_png(path, 1, 1, {10, 20, 30}).ok());
    ASSERT_TRUE(save_png(path, 2, 1, {10, 20, 30, 40, 50, 60}).ok());
    EXPECT_TRUE(file_exists(path));
    EXPECT_TRUE(check_writable(path).ok());
    std::remove(path.c_str());
}

TEST(ImageIo, FormatFromExtension) {
    EXPECT_EQ(*image_format_of("a/b.PNG"), ImageFormat::png);
    EXPECT_EQ(*image_format_of("x.pfm"), ImageFormat::pfm);
    EXPECT_FALSE(image_format_of("x.jpg").ok());
    EXPECT_FALSE(image_format_of("dir.png/file").ok());
}

TEST(ImageIo, PngTextChunksRecordHowAnImageWasMadeAndLeaveThePixelsAlone) {
    std::string path = glint::test::temp_path("text.png");
    std::vector<uint8_t> rgb = {10, 20, 30, 40, 50, 60};
    glint::PngText text = {{"Software", "glint test"}, {"glint:spp", "64"}, {"glint:scene", "cornell-box"}};
    ASSERT_TRUE(glint::save_png(path, 2, 1, rgb, text).ok());
    EXPECT_EQ(glint::read_png_text(path), text);
    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load(path.c_str(), &w, &h, &n, 3);
    ASSERT_NE(px, nullptr) << stbi_failure_reason();
    EXPECT_EQ(std::vector<uint8_t>(px, px + 6), rgb);
    stbi_image_free(px);
    EXPECT_FALSE(glint::save_png(path, 2, 1, rgb, {{"", "no key"}}).ok());
}
