#pragma once
// Ken Perlin's gradient noise on a 256-entry lattice, as the books build it (random unit gradients and three
// permutations XOR'd for the lattice index, Hermite-smoothed trilinear blending of gradient dot products).

#include "math/glibc_random.h"
#include "math/math.h"

#include <array>

namespace glint {

struct PerlinTable {
    std::array<Vec3, 256> gradients{};
    std::array<uint8_t, 256> perm_x{}, perm_y{}, perm_z{};
};

/// Draws a table from the books' random stream in their order: 256 gradients (each unit(random vec in
/// [-1,1)^3), drawn z, y, x as g++ evaluates them), then the x, y and z permutations.
PerlinTable make_perlin_table(GlibcRandom& random);

/// Noise in about [-1, 1] at point p.
float perlin_noise(const PerlinTable& table, Vec3 p);

/// |sum of `octaves` octaves of noise|, each of half the weight and twice the frequency of the last.
float perlin_turbulence(const PerlinTable& table, Vec3 p, int octaves = 7);

}  // namespace glint
