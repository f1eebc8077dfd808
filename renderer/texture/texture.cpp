#include "texture/texture.h"

#include <algorithm>

namespace glint {

int64_t checker_cell(float x, float size) {
    // floor(x / size) rounded in float can land on the wrong side of a cell wall (x = 3 size may divide to
    // 2.9999998). In double, k size is exact for any float size and |k| < 2^29, so the quotient's floor is
    // corrected against the exact product: the result is the cell of x itself.
    double k = std::floor(static_cast<double>(x) / size);
    if (!(std::fabs(k) < 0x1p29)) return std::isfinite(k) ? static_cast<int64_t>(std::clamp(k, -0x1p40, 0x1p40)) : 0;
    if (k * size > x)
        k -= 1.0;
    else if ((k + 1.0) * size <= x)
        k += 1.0;
    return static_cast<int64_t>(k);
}

Color eval_checker(const Texture& texture, Vec3 p) {
    int64_t sum = checker_cell(p.x, texture.scale) + checker_cell(p.y, texture.scale) + checker_cell(p.z, texture.scale);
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
