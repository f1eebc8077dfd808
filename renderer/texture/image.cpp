#include "texture/image.h"

#include <stb_image.h>

#include <cerrno>
#include <cstring>

namespace glint {

Result<Image> load_image(const std::string& path) {
    int w = 0, h = 0, channels = 0;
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
