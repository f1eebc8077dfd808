#pragma once

#include "math/math.h"

namespace glint {

/// A ray o + t d. `direction` need not be unit length (instance transforms may scale it); `t` is measured
/// in units of |direction|. `time` is the shutter time the ray samples. `key` is a per-ray random word that
/// stochastic primitives (media) hash to make their decisions, so that intersection stays a pure function.
struct Ray {
    Vec3 origin{0.0f};
    Vec3 direction{0.0f, 0.0f, 1.0f};
    float time = 0.0f;
    uint32_t key = 0;

    Vec3 at(float t) const { return origin + t * direction; }
};

}  // namespace glint
