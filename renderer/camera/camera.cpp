#include "camera/camera.h"

namespace glint {

Camera make_camera(const CameraDesc& desc, int width, int height, DVec3 render_origin) {
    Camera cam{};
    DVec3 from = desc.look_from - render_origin;
    DVec3 view = desc.look_from - desc.look_at;
    DVec3 w = length(view) > 0.0 ? glm::normalize(view) : DVec3(0, 0, 1);
    DVec3 side = glm::cross(DVec3(desc.up), w);
    DVec3 u = length(side) > 0.0 ? glm::normalize(side) : DVec3(1, 0, 0);
    DVec3 v = glm::cross(w, u);
    double focus = desc.focus_distance;
    double viewport_height = 2.0 * std::tan(radians_double(desc.vfov) / 2.0) * focus;
    double viewport_width = viewport_height * width / height;
    DVec3 across = viewport_width * u, down = -viewport_height * v;
    cam.origin = to_float(from);
    cam.pixel_du = to_float(across / static_cast<double>(width));
    cam.pixel_dv = to_float(down / static_cast<double>(height));
    cam.pixel_origin = to_float(from - focus * w - across / 2.0 - down / 2.0);
    double lens_radius = focus * std::tan(radians_double(desc.defocus_angle) / 2.0);
    cam.defocus_u = to_float(lens_radius * u);
    cam.defocus_v = to_float(lens_radius * v);
    cam.forward = to_float(-w);
    cam.shutter_open = desc.shutter_open;
    cam.shutter_close = desc.shutter_close;
    return cam;
}

}  // namespace glint
