#include "viewer/camera_controller.h"

#include <algorithm>

namespace glint::viewer {
namespace {

/// Yaw (about +y, from +z towards +x) and pitch (above the horizon) of a unit direction, and back.
Vec2 angles_of(Vec3 d) { return Vec2(std::atan2(d.x, d.z), std::asin(std::clamp(d.y, -1.0f, 1.0f))); }
Vec3 direction_of(Vec2 a) {
    return Vec3(std::cos(a.y) * std::sin(a.x), std::sin(a.y), std::cos(a.y) * std::cos(a.x));
}
constexpr float max_pitch = 1.55f;  // just under 90 degrees, so the view never flips over the pole

}  // namespace

void CameraController::reset(const CameraDesc& camera) {
    m_speed = std::max(0.25f * static_cast<float>(length(camera.look_at - camera.look_from)), 1e-3f);
}

bool CameraController::update(const CameraInput& in, float dt, CameraDesc& cam) {
    bool changed = false;
    if (in.scroll != 0.0f) m_speed *= std::pow(1.25f, in.scroll);
    // Directions in float; positions stay in double, so flying far from the origin keeps its precision.
    Vec3 view = to_float(cam.look_at - cam.look_from);
    float distance = length(view);
    if (distance <= 0.0f) return false;
    Vec3 forward = view / distance;

    if (m_mode == Mode::fly) {
        if (in.looking && in.mouse_delta != Vec2(0.0f)) {
            Vec2 a = angles_of(forward);
            a.x -= in.mouse_delta.x * m_radians_per_pixel;
            a.y = std::clamp(a.y - in.mouse_delta.y * m_radians_per_pixel, -max_pitch, max_pitch);
            forward = direction_of(a);
            cam.look_at = cam.look_from + DVec3(distance * forward);
            changed = true;
        }
    }
    if (in.orbiting && in.mouse_delta != Vec2(0.0f)) {
        Vec2 a = angles_of(-forward);  // direction from look-at to the eye
        a.x -= in.mouse_delta.x * m_radians_per_pixel;
        a.y = std::clamp(a.y + in.mouse_delta.y * m_radians_per_pixel, -max_pitch, max_pitch);
        cam.look_from = cam.look_at + DVec3(distance * direction_of(a));
        forward = normalize(to_float(cam.look_at - cam.look_from));
        changed = true;
    }

    Vec3 right = safe_normalize(cross(forward, cam.up), Vec3(1, 0, 0));
    Vec3 move(0.0f);
    if (in.forward) move += forward;
    if (in.back) move -= forward;
    if (in.right) move += right;
    if (in.left) move -= right;
    if (in.up) move += cam.up;
    if (in.down) move -= cam.up;
    if (move != Vec3(0.0f)) {
        Vec3 step = safe_normalize(move) * (m_speed * (in.fast ? 4.0f : 1.0f) * dt);
        cam.look_from += DVec3(step);
        cam.look_at += DVec3(step);
        changed = true;
    }
    return changed;
}

}  // namespace glint::viewer
