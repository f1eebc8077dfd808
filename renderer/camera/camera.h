#pragma once
// The books' thin-lens camera, with a shutter interval for motion blur.

#include "geometry/ray.h"
#include "math/sampling.h"

namespace glint {

/// The camera as a scene describes it. Angles in degrees, distances in scene units.
struct CameraDesc {
    DVec3 look_from{0.0, 0.0, 0.0};
    DVec3 look_at{0.0, 0.0, -1.0};
    Vec3 up{0.0f, 1.0f, 0.0f};
    float vfov = 90.0f;  ///< vertical field of view, degrees, in (0, 180)
    float defocus_angle = 0.0f;  ///< cone angle through each pixel at the focus plane, degrees; 0 = pinhole
    float focus_distance = 10.0f;  ///< distance from look_from to the plane of perfect focus, > 0
    float shutter_open = 0.0f;  ///< time the shutter opens; moving spheres are at `center` at time 0
    float shutter_close = 1.0f;  ///< time it closes, >= shutter_open

    bool operator==(const CameraDesc&) const = default;
};

/// A camera prepared for an image of a given size, in render space (world minus the scene's render origin).
struct Camera {
    Vec3 origin;
    Vec3 pixel_origin;  ///< the upper-left corner of pixel (0, 0) on the focus plane
    Vec3 pixel_du, pixel_dv;  ///< one pixel right / down on the focus plane
    Vec3 defocus_u, defocus_v;  ///< lens disk radius vectors
    Vec3 forward;  ///< unit, from look_from towards look_at
    float shutter_open, shutter_close;
};

/// `render_origin` is the world point the render space is centred on (CompiledScene::render_origin); the
/// camera is computed in double and rounded once it is relative to it.
Camera make_camera(const CameraDesc& desc, int width, int height, DVec3 render_origin = DVec3(0.0));

/// The ray through film position (x, y) in pixels (origin top-left, y down), for lens sample `lens` and time
/// sample `time_u`, both in [0,1). The direction is unit length.
inline Ray generate_ray(const Camera& cam, Vec2 film, Vec2 lens, float time_u) {
    Vec3 origin = cam.origin;
    if (cam.defocus_u != Vec3(0.0f) || cam.defocus_v != Vec3(0.0f)) {
        // Uniform on the lens disk (the books use rejection sampling, with the same distribution).
        Vec2 d = sample_uniform_disk(lens);
        origin += d.x * cam.defocus_u + d.y * cam.defocus_v;
    }
    Vec3 target = cam.pixel_origin + film.x * cam.pixel_du + film.y * cam.pixel_dv;
    Ray ray;
    ray.origin = origin;
    ray.direction = normalize(target - origin);
    ray.time = cam.shutter_open + time_u * (cam.shutter_close - cam.shutter_open);
    return ray;
}

}  // namespace glint
