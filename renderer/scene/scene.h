#pragma once
// The scene as a user or a file describes it: plain values that the viewer can edit and scene I/O can read
// and write. The renderer never traverses this form; compile_scene() turns it into a CompiledScene.

#include "camera/camera.h"
#include "geometry/plane.h"
#include "geometry/quad.h"
#include "material/material.h"
#include "math/transform.h"
#include "texture/texture.h"

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace glint {

// Positions (points) are double precision; sizes, directions and edge vectors are float, whose relative
// precision does not depend on where the shape is.

/// A sphere; with `center1` it moves linearly from `center` at time 0 to `center1` at time 1.
struct SphereShape {
    DVec3 center{0.0};
    float radius = 1.0f;
    std::optional<DVec3> center1;
};

/// The parallelogram q + a u + b v, a and b in [0, 1]; its normal is along cross(u, v).
struct QuadShape {
    DVec3 q{0.0};
    Vec3 u{1.0f, 0.0f, 0.0f}, v{0.0f, 1.0f, 0.0f};
};

/// The axis-aligned box [min, max]: a closed surface with outward normals.
struct BoxShape {
    DVec3 min{0.0};
    DVec3 max{1.0};
};

/// The infinite plane through `point` with normal `normal` (any non-zero length).
struct PlaneShape {
    DVec3 point{0.0};
    Vec3 normal{0.0f, 1.0f, 0.0f};
};

using Shape = std::variant<SphereShape, QuadShape, BoxShape, PlaneShape>;

/// One shape with one material. With density > 0 the object is a constant-density medium bounded by the
/// shape (which must then be a closed convex one: a sphere or a box), scattering with `material`.
struct Object {
    Shape shape;
    uint32_t material = 0;
    float density = 0.0f;  ///< extinction per scene unit of length; 0 for a surface
};

/// One step of an instance transform; an instance applies its steps in order.
struct TransformStep {
    enum class Kind : uint8_t { translate, rotate, scale };
    Kind kind = Kind::translate;
    DVec3 vector{0.0};  ///< translate: offset; rotate: axis; scale: factors
    double degrees = 0.0;  ///< rotate: angle, right-handed about the axis
};

/// The steps composed in order, in double precision.
DTransform make_transform(const std::vector<TransformStep>& steps);

/// A group placed in its parent with a transform (world_from_group = the steps applied in order).
struct Instance {
    uint32_t group = 0;
    std::vector<TransformStep> transform;
};

struct Group {
    std::string name;
    std::vector<Object> objects;
    std::vector<Instance> instances;
};

/// A texture as described: its parameters, plus the file an image texture reads and the random stream a
/// noise texture's Perlin table is drawn from (the books' glibc stream: srand(seed), `skip` draws discarded).
/// Solid textures (checker, noise) are functions of position in their own frame: the world point p is
/// taken as (p - frame_origin) / frame_scale, so a pattern can be moved and sized with what it covers.
struct TextureDesc {
    std::string name;
    Texture params;
    std::string image_path;
    uint32_t noise_seed = 1;
    uint32_t noise_skip = 0;
    DVec3 frame_origin{0.0};
    float frame_scale = 1.0f;  ///< > 0
};

struct MaterialDesc {
    std::string name;
    Material params;
};

struct Background {
    enum class Kind : uint8_t { sky, solid };
    Kind kind = Kind::sky;
    Color color{0.0f};  ///< solid: the radiance of every escaping ray
};

/// The book settings a scene renders with unless told otherwise.
struct RenderDefaults {
    int width = 400;
    int height = 225;
    int samples_per_pixel = 100;
    int max_depth = 50;
    uint64_t seed = 0;
    std::string integrator;  ///< "books" or "nee"; empty: the renderer's default
    std::string sampler;  ///< "random" or "sobol"; empty: the renderer's default
};

struct Scene {
    std::string name;
    std::string description;
    CameraDesc camera;
    Background background;
    RenderDefaults defaults;
    std::vector<TextureDesc> textures;
    std::vector<MaterialDesc> materials;
    std::vector<Group> groups;  ///< groups[0] is the root, placed with the identity transform
    /// How the file was made (program, version, source scene, ...), kept and written as given.
    std::vector<std::pair<std::string, std::string>> generator;

    Scene() : groups(1) { groups[0].name = "root"; }

    /// Appends a texture / material / group and returns its index.
    uint32_t add_texture(TextureDesc texture);
    uint32_t add_solid(Color color) { return add_texture({"", Texture{TextureType::solid, color}, "", 1, 0}); }
    uint32_t add_material(Material material, std::string material_name = "");
    uint32_t add_group(std::string group_name);
    /// Adds an object to the root group.
    void add(Shape shape, uint32_t material, float density = 0.0f) {
        groups[0].objects.push_back({std::move(shape), material, density});
    }
};

/// Convenience constructors for the common materials, each with a new solid texture.
uint32_t add_lambertian(Scene& scene, Color albedo);
uint32_t add_metal(Scene& scene, Color albedo, float fuzz);
uint32_t add_dielectric(Scene& scene, float eta);
uint32_t add_diffuse_light(Scene& scene, Color emission, bool two_sided = true);
uint32_t add_isotropic(Scene& scene, Color albedo);

}  // namespace glint
