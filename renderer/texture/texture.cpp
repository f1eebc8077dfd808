#include "texture/texture.h"

#include <algorithm>

namespace glint {

Color eval_checker(const Texture& texture, Vec3 p) {
    // Clamped so that a far-away or non-finite point cannot overflow the integer conversion.
    Vec3 cell = glm::clamp(glm::floor(p / texture.scale), Vec3(-1e9f), Vec3(1e9f));
    long sum = static_cast<long>(cell.x) + static_cast<long>(cell.y) + static_cast<long>(cell.z);
    return (sum & 1) == 0 ? texture.even : texture.odd;
}

Color eval_image(const Image& image, Vec2 uv) {
    if (image.width <= 0 || image.height <= 0) return Color(0.0f, 1.0f, 1.0f);
    float u = std::clamp(uv.x, 0.0f, 1.0f);
    float v = 1.0f - std::clamp(uv.y, 0.0f, 1.0f);  // row 0 is the top of the image
    int x = std::min(static_cast<int>(u * static_cast<float>(image.width)), image.width - 1);
    int y = std::min(static_cast<int>(v * static_cast<float>(image.height)), image.height - 1);
    return image.at(x, y);
}

Color eval_noise(const Texture& texture, const PerlinTable& table, Vec3 p) {
    return Color(0.5f * (1.0f + std::sin(texture.scale * p.z + 10.0f * perlin_turbulence(table, p))));
}

}  // namespace glint
