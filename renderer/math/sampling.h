#pragma once
// Warps from the unit square to common domains. Each takes uniform samples in [0,1)^2.

#include "math/math.h"

#include <algorithm>
#include <bit>

namespace glint {

/// (cos x, sin x) for |x| <= pi / 4, within about one ulp: polynomials in x^2 fitted near-minimax on
/// [0, pi / 4] (Lawson's reweighted least squares; sin with 3.8e-9 relative error, cos with 5.4e-11 absolute,
/// before rounding). Inline and branch-free: the warps below call it for every scattered direction, where a
/// call into libm's sincosf cost more than the rest of the warp and made the caller spill its registers.
inline Vec2 cos_sin_small(float x) {
    float y = x * x;
    float s = x + x * y * (-0.16666654609549894f + y * (0.008332160761922438f + y * -0.00019515283199114043f));
    float c = 1.0f + y * (-0.499999997251234f + y * (0.04166662332561918f + y * (-0.001388676382632705f + y * 2.4390453190232325e-05f)));
    return Vec2(c, s);
}

/// (cos, sin) of 2 pi u for u in [0, 1], a fraction of a turn, within about one ulp: u is split exactly into
/// a quarter turn q and a remainder r in [-1/8, 1/8] of a turn, whose cosine and sine (cos_sin_small) are
/// turned by q quarter turns.
inline Vec2 cos_sin_turn(float u) {
    float quarters = 4.0f * u;  // exact
    // Rounded to the nearest integer by adding and removing 2^23 (exact below 2^22; no SSE4.1 round needed).
    float q = (quarters + 0x1p23f) - 0x1p23f;
    Vec2 cs = cos_sin_small((quarters - q) * (pi / 2.0f));  // the difference is exact (Sterbenz)
    auto k = static_cast<uint32_t>(static_cast<int>(q)) & 3u;
    // k quarter turns: (c, s) -> (-s, c) -> (-c, -s) -> (s, -c): a swap for odd k, then the x sign flipped
    // for k = 1, 2 and the y sign for k = 2, 3. In bits, not branches: k is as random as u, and each branch
    // on it missed its prediction every other scatter.
    const bool swap = (k & 1u) != 0;
    uint32_t c = std::bit_cast<uint32_t>(cs.x), s = std::bit_cast<uint32_t>(cs.y);
    uint32_t x = select_bits(swap, s, c), y = select_bits(swap, c, s);
    x ^= ((k + 1u) & 2u) << 30;
    y ^= (k & 2u) << 30;
    return Vec2(std::bit_cast<float>(x), std::bit_cast<float>(y));
}

/// Uniform direction on the unit sphere; pdf 1 / (4 pi) per steradian.
inline Vec3 sample_uniform_sphere(Vec2 u) {
    float z = 1.0f - 2.0f * u.x;
    float r = std::sqrt(std::max(0.0f, 1.0f - z * z));  // std::max: one instruction, fmax is a call
    Vec2 cs = cos_sin_turn(u.y);
    return Vec3(r * cs.x, r * cs.y, z);
}
inline constexpr float uniform_sphere_pdf() { return 1.0f / (4.0f * pi); }

/// Uniform point on the unit disk (Shirley-Chiu concentric map); pdf 1 / pi per unit area. The angle is
/// (pi / 4) o.y / o.x, within pi / 4 of zero, or pi / 2 less (pi / 4) o.x / o.y, whose cosine and sine are
/// the sine and cosine of the part subtracted: both within cos_sin_small's range.
inline Vec2 sample_uniform_disk(Vec2 u) {
    Vec2 o = 2.0f * u - Vec2(1.0f);
    if (o.x == 0.0f && o.y == 0.0f) return Vec2(0.0f);
    // The larger coordinate r and the other one, chosen in bits: which is larger is a coin toss per sample.
    const bool x_major = std::fabs(o.x) > std::fabs(o.y);
    float r = select_bits(x_major, o.x, o.y), other = select_bits(x_major, o.y, o.x);
    Vec2 cs = cos_sin_small((pi / 4.0f) * (other / r));
    // (r cos, r sin) when x is the larger, else (r sin, r cos).
    return Vec2(r * select_bits(x_major, cs.x, cs.y), r * select_bits(x_major, cs.y, cs.x));
}

}  // namespace glint
