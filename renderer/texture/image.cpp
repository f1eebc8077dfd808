#include "texture/image.h"

#include <stb_image.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <cstring>

namespace glint {

Result<Image> load_image(const std::string& path, uint64_t max_pixels, bool* refused) {
    if (refused) *refused = false;
    auto refuse = [&](std::string message) -> Result<Image> {
        if (refused) *refused = true;
        return Error{path + ": " + message};
    };
    // Only a regular file can be an image: a device such as /dev/zero would be read without end.
    std::error_code ec;
    std::filesystem::file_status status = std::filesystem::status(path, ec);
    if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
        return refuse("not a regular file, so not an image");
    int w = 0, h = 0, channels = 0;
    // The header first: a file that claims more pixels than allowed is refused before anything is decoded.
    // stb_image's own header check refuses some sizes without giving them (and then reports the last format
    // it tried): a PNG's size is read from its header here.
    uint64_t claimed_w = 0, claimed_h = 0;
    if (stbi_info(path.c_str(), &w, &h, &channels)) {
        claimed_w = static_cast<uint64_t>(w), claimed_h = static_cast<uint64_t>(h);
    } else if (FILE* f = std::fopen(path.c_str(), "rb")) {
        unsigned char head[24] = {};
        size_t got = std::fread(head, 1, sizeof head, f);
        std::fclose(f);
        auto be32 = [&](int at) { return uint64_t{head[at]} << 24 | uint64_t{head[at + 1]} << 16 | uint64_t{head[at + 2]} << 8 | head[at + 3]; };
        if (got == sizeof head && std::memcmp(head, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(head + 12, "IHDR", 4) == 0)
            claimed_w = be32(16), claimed_h = be32(20);
    }
    if (claimed_w * claimed_h > max_pixels)
        return refuse("image of " + std::to_string(claimed_w) + "x" + std::to_string(claimed_h) + " pixels; at most " +
                      std::to_string(max_pixels) + " pixels are allowed (see --max-texture-pixels)");
    unsigned char* data = stbi_load(path.c_str(), &w, &h, &channels, 3);
    if (!data) {
        const char* reason = stbi_failure_reason();
        return Error{path + ": cannot load image: " + (reason ? reason : "unknown error")};
    }
    Image image;
    image.width = w;
    image.height = h;
    image.texels.resize(static_cast<size_t>(w) * h);
    float lut[256];
    for (int i = 0; i < 256; ++i) lut[i] = std::pow(i / 255.0f, 2.2f);
    for (size_t i = 0; i < image.texels.size(); ++i)
        image.texels[i] = Color(lut[data[3 * i]], lut[data[3 * i + 1]], lut[data[3 * i + 2]]);
    stbi_image_free(data);
    return image;
}

Image make_missing_texture_image() {
    Image image;
    image.width = 2;
    image.height = 2;
    Color magenta(1.0f, 0.0f, 1.0f), black(0.0f);
    image.texels = {magenta, black, black, magenta};
    return image;
}

}  // namespace glint
