#include "texture/perlin.h"

#include <numeric>

namespace glint {
namespace {

std::array<uint8_t, 256> make_permutation(GlibcRandom& random) {
    std::array<int, 256> p{};
    std::iota(p.begin(), p.end(), 0);
    for (int i = 255; i > 0; --i) std::swap(p[i], p[random.uniform_int(0, i)]);
    std::array<uint8_t, 256> out{};
    for (int i = 0; i < 256; ++i) out[i] = static_cast<uint8_t>(p[i]);
    return out;
}

}  // namespace

PerlinTable make_perlin_table(GlibcRandom& random) {
    PerlinTable table;
    for (Vec3& g : table.gradients) {
        double z = random.uniform(-1, 1);
        double y = random.uniform(-1, 1);
        double x = random.uniform(-1, 1);
        double len = std::sqrt(x * x + y * y + z * z);
        g = Vec3(static_cast<float>(x / len), static_cast<float>(y / len), static_cast<float>(z / len));
    }
    table.perm_x = make_permutation(random);
    table.perm_y = make_permutation(random);
    table.perm_z = make_permutation(random);
    return table;
}

float perlin_noise(const PerlinTable& table, Vec3 p) {
    Vec3 fl = glm::floor(p);
    Vec3 f = p - fl;
    fl = glm::clamp(fl, Vec3(-1e9f), Vec3(1e9f));  // keeps the integer conversion defined for any input
    int i = static_cast<int>(fl.x), j = static_cast<int>(fl.y), k = static_cast<int>(fl.z);
    Vec3 s = f * f * (3.0f - 2.0f * f);  // Hermite smoothing of the blend weights
    float accum = 0.0f;
    for (int di = 0; di < 2; ++di)
        for (int dj = 0; dj < 2; ++dj)
            for (int dk = 0; dk < 2; ++dk) {
                const Vec3& g = table.gradients[table.perm_x[(i + di) & 255] ^ table.perm_y[(j + dj) & 255] ^
                                                table.perm_z[(k + dk) & 255]];
                Vec3 offset = f - Vec3(static_cast<float>(di), static_cast<float>(dj), static_cast<float>(dk));
                float wx = di ? s.x : 1.0f - s.x;
                float wy = dj ? s.y : 1.0f - s.y;
                float wz = dk ? s.z : 1.0f - s.z;
                accum += wx * wy * wz * dot(g, offset);
            }
    return accum;
}

float perlin_turbulence(const PerlinTable& table, Vec3 p, int octaves) {
    float accum = 0.0f, weight = 1.0f;
    for (int o = 0; o < octaves; ++o) {
        accum += weight * perlin_noise(table, p);
        weight *= 0.5f;
        p *= 2.0f;
    }
    return std::fabs(accum);
}

}  // namespace glint
