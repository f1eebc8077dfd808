#include "math/transform.h"

#include <glm/matrix.hpp>

namespace glint {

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

Transform DTransform::to_float() const {
    Transform t{Mat3(linear), Vec3(translation), Mat3(inverse_linear), Mat3(1.0f)};
    for (int c = 0; c < 3; ++c) t.abs_linear[c] = abs(t.linear[c]);
    return t;
}

DTransform DTransform::translate(DVec3 offset) {
    DTransform t;
    t.translation = offset;
    return t;
}

DTransform DTransform::rotate(DVec3 axis, double degrees) {
    DVec3 a = glm::normalize(axis);
    double r = radians_double(degrees);
    double s = std::sin(r), c = std::cos(r), k = 1.0 - c;
    DMat3 m(DVec3(c + a.x * a.x * k, a.y * a.x * k + a.z * s, a.z * a.x * k - a.y * s),
            DVec3(a.x * a.y * k - a.z * s, c + a.y * a.y * k, a.z * a.y * k + a.x * s),
            DVec3(a.x * a.z * k + a.y * s, a.y * a.z * k - a.x * s, c + a.z * a.z * k));
    DTransform t;
    t.linear = m;
    t.inverse_linear = glm::transpose(m);
    return t;
}

DTransform DTransform::scale(DVec3 f) {
    DTransform t;
    t.linear = DMat3(DVec3(f.x, 0, 0), DVec3(0, f.y, 0), DVec3(0, 0, f.z));
    t.inverse_linear = DMat3(DVec3(1 / f.x, 0, 0), DVec3(0, 1 / f.y, 0), DVec3(0, 0, 1 / f.z));
    return t;
}

DTransform then(const DTransform& first, const DTransform& second) {
    DTransform t;
    t.linear = second.linear * first.linear;
    t.translation = second.linear * first.translation + second.translation;
    t.inverse_linear = first.inverse_linear * second.inverse_linear;
    return t;
}

}  // namespace glint
