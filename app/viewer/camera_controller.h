#pragma once
// Turns keyboard and mouse input into camera moves: fly (W/A/S/D, Q/E, right-drag to look) and orbit
// around the look-at point (left-drag). Pure logic on CameraDesc values, no window code.

#include "camera/camera.h"

namespace glint::viewer {

/// The input of one frame, already filtered: nothing here that ImGui wanted for itself.
struct CameraInput {
    bool forward = false, back = false, left = false, right = false, down = false, up = false;
    bool fast = false;  ///< Shift: move four times faster
    bool looking = false;  ///< right mouse button held: mouse motion turns the view (fly)
    bool orbiting = false;  ///< left mouse button held: mouse motion orbits the look-at point
    Vec2 mouse_delta{0.0f};  ///< pixels since the last frame
    float scroll = 0.0f;  ///< wheel steps: each multiplies the fly speed by 1.25
};

class CameraController {
public:
    enum class Mode { fly, orbit };

    /// Starts from a scene's camera; the fly speed scales with the distance to the look-at point.
    void reset(const CameraDesc& camera);
    Mode mode() const { return m_mode; }
    void toggle_mode() { m_mode = m_mode == Mode::fly ? Mode::orbit : Mode::fly; }
    float speed() const { return m_speed; }

    /// Applies one frame of input over `dt` seconds to `camera`. Returns whether the camera changed.
    bool update(const CameraInput& input, float dt, CameraDesc& camera);

private:
    Mode m_mode = Mode::fly;
    float m_speed = 1.0f;  ///< scene units per second
    float m_radians_per_pixel = 0.004f;
};

}  // namespace glint::viewer
