#include "math/transform.h"

#include <glm/matrix.hpp>

namespace glint {

Transform Transform::translate(Vec3 offset) {
    Transform t;
    t.translation = offset;
    return t;
}

Transform Transform::rotate(Vec3 axis, float degrees) {
    Vec3 a = normalize(axis);
    float s = std::sin(radians(degrees)), c = std::cos(radians(degrees)), k = 1.0f - c;
    // Rodrigues' formula; columns are the images of the basis vectors.
    Mat3 m(Vec3(c + a.x * a.x * k, a.y * a.x * k + a.z * s, a.z * a.x * k - a.y * s),
           Vec3(a.x * a.y * k - a.z * s, c + a.y * a.y * k, a.z * a.y * k + a.x * s),
           Vec3(a.x * a.z * k + a.y * s, a.y * a.z * k - a.x * s, c + a.z * a.z * k));
    Transform t;
    t.linear = m;
    t.inverse_linear = glm::transpose(m);
    return t;
}

Transform Transform::scale(Vec3 f) {
    Transform t;
    t.linear = Mat3(Vec3(f.x, 0, 0), Vec3(0, f.y, 0), Vec3(0, 0, f.z));
    t.inverse_linear = Mat3(Vec3(1 / f.x, 0, 0), Vec3(0, 1 / f.y, 0), Vec3(0, 0, 1 / f.z));
    return t;
}

Vec3 Transform::point(Vec3 p, Vec3 p_error, Vec3* out_error) const {
    // Each output coordinate is three products and three sums: gamma(3) of the magnitudes summed, and the
    // incoming error grows by the matrix's magnitudes (plus its own rounding).
    *out_error = (1.0f + gamma_bound(3)) * abs_linear_times(p_error) +
                 gamma_bound(3) * (abs_linear_times(abs(p)) + abs(translation));
    return point(p);
}

Vec3 Transform::rounding_error_seen_from(Vec3 p, const Transform& back) const {
    return back.abs_linear_times(gamma_bound(4) * (abs_linear_times(abs(p)) + abs(translation)));
}

Vec3 Transform::abs_linear_times(Vec3 v) const {
    Mat3 a;
    for (int c = 0; c < 3; ++c) a[c] = abs(linear[c]);
    return a * v;
}

Transform then(const Transform& first, const Transform& second) {
    Transform t;
    t.linear = second.linear * first.linear;
    t.translation = second.linear * first.translation + second.translation;
    t.inverse_linear = first.inverse_linear * second.inverse_linear;
    return t;
}

}  // namespace glint
