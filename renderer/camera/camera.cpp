#include "camera/camera.h"

namespace glint {

Camera make_camera(const CameraDesc& desc, int width, int height) {
    Camera cam{};
    cam.origin = desc.look_from;
    Vec3 w = safe_normalize(desc.look_from - desc.look_at);
    Vec3 u = safe_normalize(cross(desc.up, w), Vec3(1.0f, 0.0f, 0.0f));
    Vec3 v = cross(w, u);
    float viewport_height = 2.0f * std::tan(radians(desc.vfov) / 2.0f) * desc.focus_distance;
    float viewport_width = viewport_height * static_cast<float>(width) / static_cast<float>(height);
    Vec3 across = viewport_width * u, down = -viewport_height * v;
    cam.pixel_du = across / static_cast<float>(width);
    cam.pixel_dv = down / static_cast<float>(height);
    cam.pixel_origin = desc.look_from - desc.focus_distance * w - across / 2.0f - down / 2.0f;
    float lens_radius = desc.focus_distance * std::tan(radians(desc.defocus_angle) / 2.0f);
    cam.defocus_u = lens_radius * u;
    cam.defocus_v = lens_radius * v;
    cam.forward = -w;
    cam.shutter_open = desc.shutter_open;
    cam.shutter_close = desc.shutter_close;
    return cam;
}

}  // namespace glint
