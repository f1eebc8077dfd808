#include "scene/builtin_scenes.h"

#include "math/glibc_random.h"
#include "texture/perlin.h"

namespace glint {
namespace {

const Color book2_sky(0.70f, 0.80f, 1.00f);

DVec3 v3(double x, double y, double z) { return DVec3(x, y, z); }

CameraDesc look(DVec3 from, DVec3 at, float vfov, float defocus_angle = 0.0f, float focus_distance = 10.0f) {
    CameraDesc c;
    c.look_from = from;
    c.look_at = at;
    c.vfov = vfov;
    c.defocus_angle = defocus_angle;
    c.focus_distance = focus_distance;
    return c;
}

/// The books' image for a scene: size, samples per pixel, depth.
struct BookImage {
    int width, height, samples_per_pixel, max_depth;
};

Scene base(std::string_view name, CameraDesc camera, BookImage image) {
    Scene s;
    s.name = std::string(name);
    s.camera = camera;
    s.defaults.width = image.width;
    s.defaults.height = image.height;
    s.defaults.samples_per_pixel = image.samples_per_pixel;
    s.defaults.max_depth = image.max_depth;
    return s;
}

void set_solid_background(Scene& s, Color c) {
    s.background.kind = Background::Kind::solid;
    s.background.color = c;
}

uint32_t add_checker(Scene& s, float scale, Color even, Color odd) {
    Texture t{TextureType::checker};
    t.scale = scale;
    t.even = even;
    t.odd = odd;
    return s.add_texture({"checker", t, "", 1, 0});
}

uint32_t add_noise(Scene& s, float scale, uint32_t skip) {
    Texture t{TextureType::noise};
    t.scale = scale;
    return s.add_texture({"marble", t, "", 1, skip});
}

uint32_t add_earth(Scene& s) {
    return s.add_texture({"earth", Texture{TextureType::image}, earth_texture_path, 1, 0});
}

uint32_t add_textured_lambertian(Scene& s, uint32_t texture) {
    return s.add_material({MaterialType::lambertian, texture});
}

PlaneShape floor_at(double y) { return PlaneShape{DVec3(0.0, y, 0.0), Vec3(0.0f, 1.0f, 0.0f)}; }

/// Book 1's grid of small spheres; `moving` adds book 2's vertical bounce to the Lambertian ones.
void add_sphere_grid(Scene& s, GlibcRandom& rand, bool moving) {
    for (int a = -11; a < 11; ++a)
        for (int b = -11; b < 11; ++b) {
            double choose_mat = rand.uniform();
            // g++ evaluates the point3 arguments right to left: z is drawn before x.
            double z = b + 0.9 * rand.uniform();
            double x = a + 0.9 * rand.uniform();
            double dx = x - 4.0, dy = 0.2 - 0.2, dz = z - 0.0;
            if (std::sqrt(dx * dx + dy * dy + dz * dz) <= 0.9) continue;
            DVec3 center = v3(x, 0.2, z);
            if (choose_mat < 0.8) {
                // color::random() * color::random(): the right operand is drawn first, each z, y, x.
                double rz = rand.uniform(), ry = rand.uniform(), rx = rand.uniform();
                double lz = rand.uniform(), ly = rand.uniform(), lx = rand.uniform();
                uint32_t m = add_lambertian(s, v3(lx * rx, ly * ry, lz * rz));
                SphereShape sphere{center, 0.2f, std::nullopt};
                if (moving) sphere.center1 = center + v3(0.0, rand.uniform(0.0, 0.5), 0.0);
                s.add(sphere, m);
            } else if (choose_mat < 0.95) {
                double z2 = rand.uniform(0.5, 1), y2 = rand.uniform(0.5, 1), x2 = rand.uniform(0.5, 1);
                double fuzz = rand.uniform(0.0, 0.5);
                s.add(SphereShape{center, 0.2f, std::nullopt}, add_metal(s, v3(x2, y2, z2), static_cast<float>(fuzz)));
            } else {
                s.add(SphereShape{center, 0.2f, std::nullopt}, add_dielectric(s, 1.5f));
            }
        }
    s.add(SphereShape{DVec3(0, 1, 0), 1.0f, std::nullopt}, add_dielectric(s, 1.5f));
    s.add(SphereShape{DVec3(-4, 1, 0), 1.0f, std::nullopt}, add_lambertian(s, Color(0.4f, 0.2f, 0.1f)));
    s.add(SphereShape{DVec3(4, 1, 0), 1.0f, std::nullopt}, add_metal(s, Color(0.7f, 0.6f, 0.5f), 0.0f));
}

Scene make_cover() {
    Scene s = base("cover", look(DVec3(13, 2, 3), DVec3(0, 0, 0), 20.0f, 0.6f, 10.0f), {1200, 675, 10, 20});
    s.add(floor_at(0.0), add_lambertian(s, Color(0.5f)));
    GlibcRandom rand(1);
    add_sphere_grid(s, rand, false);
    return s;
}

Scene make_three_spheres() {
    Scene s = base("three-spheres", look(DVec3(-2, 2, 1), DVec3(0, 0, -1), 20.0f, 10.0f, 3.4f), {400, 225, 100, 50});
    s.add(floor_at(-0.5), add_lambertian(s, Color(0.8f, 0.8f, 0.0f)));
    s.add(SphereShape{DVec3(0, 0, -1.2), 0.5f, std::nullopt}, add_lambertian(s, Color(0.1f, 0.2f, 0.5f)));
    s.add(SphereShape{DVec3(-1, 0, -1), 0.5f, std::nullopt}, add_dielectric(s, 1.5f));
    s.add(SphereShape{DVec3(-1, 0, -1), 0.4f, std::nullopt}, add_dielectric(s, 1.0f / 1.5f));
    s.add(SphereShape{DVec3(1, 0, -1), 0.5f, std::nullopt}, add_metal(s, Color(0.8f, 0.6f, 0.2f), 0.0f));
    return s;
}

Scene make_bouncing_spheres() {
    Scene s = base("bouncing-spheres", look(DVec3(13, 2, 3), DVec3(0, 0, 0), 20.0f, 0.02f, 10.0f), {400, 225, 100, 50});
    set_solid_background(s, book2_sky);
    uint32_t checker = add_checker(s, 0.32f, Color(0.2f, 0.3f, 0.1f), Color(0.9f));
    s.add(floor_at(0.0), add_textured_lambertian(s, checker));
    GlibcRandom rand(1);
    add_sphere_grid(s, rand, true);
    return s;
}

Scene make_checkered_spheres() {
    Scene s = base("checkered-spheres", look(DVec3(13, 2, 3), DVec3(0, 0, 0), 20.0f), {400, 225, 100, 50});
    set_solid_background(s, book2_sky);
    uint32_t m = add_textured_lambertian(s, add_checker(s, 0.32f, Color(0.2f, 0.3f, 0.1f), Color(0.9f)));
    s.add(SphereShape{DVec3(0, -10, 0), 10.0f, std::nullopt}, m);
    s.add(SphereShape{DVec3(0, 10, 0), 10.0f, std::nullopt}, m);
    return s;
}

Scene make_earth() {
    Scene s = base("earth", look(DVec3(0, 0, 12), DVec3(0, 0, 0), 20.0f), {400, 225, 100, 50});
    set_solid_background(s, book2_sky);
    s.add(SphereShape{DVec3(0, 0, 0), 2.0f, std::nullopt}, add_textured_lambertian(s, add_earth(s)));
    return s;
}

Scene make_perlin_spheres() {
    Scene s = base("perlin-spheres", look(DVec3(13, 2, 3), DVec3(0, 0, 0), 20.0f), {400, 225, 100, 50});
    set_solid_background(s, book2_sky);
    uint32_t m = add_textured_lambertian(s, add_noise(s, 4.0f, 0));
    s.add(floor_at(0.0), m);
    s.add(SphereShape{DVec3(0, 2, 0), 2.0f, std::nullopt}, m);
    return s;
}

Scene make_quads() {
    Scene s = base("quads", look(DVec3(0, 0, 9), DVec3(0, 0, 0), 80.0f), {400, 400, 100, 50});
    set_solid_background(s, book2_sky);
    s.add(QuadShape{DVec3(-3, -2, 5), Vec3(0, 0, -4), Vec3(0, 4, 0)}, add_lambertian(s, Color(1.0f, 0.2f, 0.2f)));
    s.add(QuadShape{DVec3(-2, -2, 0), Vec3(4, 0, 0), Vec3(0, 4, 0)}, add_lambertian(s, Color(0.2f, 1.0f, 0.2f)));
    s.add(QuadShape{DVec3(3, -2, 1), Vec3(0, 0, 4), Vec3(0, 4, 0)}, add_lambertian(s, Color(0.2f, 0.2f, 1.0f)));
    s.add(QuadShape{DVec3(-2, 3, 1), Vec3(4, 0, 0), Vec3(0, 0, 4)}, add_lambertian(s, Color(1.0f, 0.5f, 0.0f)));
    s.add(QuadShape{DVec3(-2, -3, 5), Vec3(4, 0, 0), Vec3(0, 0, -4)}, add_lambertian(s, Color(0.2f, 0.8f, 0.8f)));
    return s;
}

Scene make_simple_light() {
    Scene s = base("simple-light", look(DVec3(26, 3, 6), DVec3(0, 2, 0), 20.0f), {400, 225, 100, 50});
    set_solid_background(s, Color(0.0f));
    uint32_t m = add_textured_lambertian(s, add_noise(s, 4.0f, 0));
    s.add(floor_at(0.0), m);
    s.add(SphereShape{DVec3(0, 2, 0), 2.0f, std::nullopt}, m);
    uint32_t light = add_diffuse_light(s, Color(4.0f));
    s.add(SphereShape{DVec3(0, 7, 0), 2.0f, std::nullopt}, light);
    s.add(QuadShape{DVec3(3, 1, -2), Vec3(2, 0, 0), Vec3(0, 2, 0)}, light);
    return s;
}

struct CornellMaterials {
    uint32_t red, white, green;
};

CornellMaterials add_cornell_walls(Scene& s, const QuadShape& light_quad, Color light, const QuadShape& ceiling) {
    CornellMaterials m{add_lambertian(s, Color(0.65f, 0.05f, 0.05f)), add_lambertian(s, Color(0.73f)),
                       add_lambertian(s, Color(0.12f, 0.45f, 0.15f))};
    s.add(QuadShape{DVec3(555, 0, 0), Vec3(0, 555, 0), Vec3(0, 0, 555)}, m.green);
    s.add(QuadShape{DVec3(0, 0, 0), Vec3(0, 555, 0), Vec3(0, 0, 555)}, m.red);
    s.add(light_quad, add_diffuse_light(s, light));
    s.add(QuadShape{DVec3(0, 0, 0), Vec3(555, 0, 0), Vec3(0, 0, 555)}, m.white);
    s.add(ceiling, m.white);
    s.add(QuadShape{DVec3(0, 0, 555), Vec3(555, 0, 0), Vec3(0, 555, 0)}, m.white);
    return m;
}

/// Places `object` in its own group, rotated about y by `degrees`, then translated.
void add_placed(Scene& s, const std::string& name, Object object, double degrees, DVec3 offset) {
    uint32_t g = s.add_group(name);
    s.groups[g].objects.push_back(std::move(object));
    s.groups[0].instances.push_back(
        {g, {{TransformStep::Kind::rotate, DVec3(0, 1, 0), degrees}, {TransformStep::Kind::translate, offset, 0.0}}});
}

CameraDesc cornell_camera() { return look(DVec3(278, 278, -800), DVec3(278, 278, 0), 40.0f); }

Scene make_cornell_box() {
    Scene s = base("cornell-box", cornell_camera(), {600, 600, 200, 50});
    set_solid_background(s, Color(0.0f));
    CornellMaterials m = add_cornell_walls(s, QuadShape{DVec3(343, 554, 332), Vec3(-130, 0, 0), Vec3(0, 0, -105)}, Color(15.0f),
                                           QuadShape{DVec3(555, 555, 555), Vec3(-555, 0, 0), Vec3(0, 0, -555)});
    add_placed(s, "tall box", Object{BoxShape{DVec3(0), DVec3(165, 330, 165)}, m.white}, 15.0, DVec3(265, 0, 295));
    add_placed(s, "short box", Object{BoxShape{DVec3(0), DVec3(165, 165, 165)}, m.white}, -18.0, DVec3(130, 0, 65));
    return s;
}

Scene make_cornell_smoke() {
    Scene s = base("cornell-smoke", cornell_camera(),
                   {600, 600, 200, 50});
    set_solid_background(s, Color(0.0f));
    add_cornell_walls(s, QuadShape{DVec3(113, 554, 127), Vec3(330, 0, 0), Vec3(0, 0, 305)}, Color(7.0f),
                      QuadShape{DVec3(0, 555, 0), Vec3(555, 0, 0), Vec3(0, 0, 555)});
    add_placed(s, "black smoke", Object{BoxShape{DVec3(0), DVec3(165, 330, 165)}, add_isotropic(s, Color(0.0f)), 0.01f}, 15.0,
               DVec3(265, 0, 295));
    add_placed(s, "white smoke", Object{BoxShape{DVec3(0), DVec3(165, 165, 165)}, add_isotropic(s, Color(1.0f)), 0.01f}, -18.0,
               DVec3(130, 0, 65));
    return s;
}

Scene make_final() {
    Scene s = base("final", look(DVec3(478, 278, -600), DVec3(278, 278, 0), 40.0f), {400, 400, 250, 4});
    set_solid_background(s, Color(0.0f));
    GlibcRandom rand(1);
    uint32_t ground = add_lambertian(s, Color(0.48f, 0.83f, 0.53f));
    uint32_t boxes = s.add_group("ground boxes");
    for (int i = 0; i < 20; ++i)
        for (int j = 0; j < 20; ++j) {
            double x0 = -1000.0 + i * 100.0, z0 = -1000.0 + j * 100.0;
            double y1 = rand.uniform(1, 101);
            s.groups[boxes].objects.push_back({BoxShape{v3(x0, 0, z0), v3(x0 + 100, y1, z0 + 100)}, ground});
        }
    s.groups[0].instances.push_back({boxes, {}});
    s.add(QuadShape{DVec3(123, 554, 147), Vec3(300, 0, 0), Vec3(0, 0, 265)}, add_diffuse_light(s, Color(7.0f)));
    s.add(SphereShape{DVec3(400, 400, 200), 50.0f, DVec3(430, 400, 200)}, add_lambertian(s, Color(0.7f, 0.3f, 0.1f)));
    s.add(SphereShape{DVec3(260, 150, 45), 50.0f, std::nullopt}, add_dielectric(s, 1.5f));
    s.add(SphereShape{DVec3(0, 150, 145), 50.0f, std::nullopt}, add_metal(s, Color(0.8f, 0.8f, 0.9f), 1.0f));
    SphereShape blue{DVec3(360, 150, 145), 70.0f, std::nullopt};
    s.add(blue, add_dielectric(s, 1.5f));
    s.add(blue, add_isotropic(s, Color(0.2f, 0.4f, 0.9f)), 0.2f);
    s.add(SphereShape{DVec3(0), 5000.0f, std::nullopt}, add_isotropic(s, Color(1.0f)), 0.0001f);
    s.add(SphereShape{DVec3(400, 200, 400), 100.0f, std::nullopt}, add_textured_lambertian(s, add_earth(s)));
    // The noise texture's Perlin table is the next 1533 draws of the stream, after the 400 box heights.
    s.add(SphereShape{DVec3(220, 280, 300), 80.0f, std::nullopt}, add_textured_lambertian(s, add_noise(s, 0.2f, 400)));
    (void)make_perlin_table(rand);
    uint32_t white = add_lambertian(s, Color(0.73f));
    uint32_t cluster = s.add_group("sphere cluster");
    for (int j = 0; j < 1000; ++j) {
        double z = rand.uniform(0, 165), y = rand.uniform(0, 165), x = rand.uniform(0, 165);
        s.groups[cluster].objects.push_back({SphereShape{v3(x, y, z), 10.0f, std::nullopt}, white});
    }
    s.groups[0].instances.push_back({cluster,
                                     {{TransformStep::Kind::rotate, DVec3(0, 1, 0), 15.0},
                                      {TransformStep::Kind::translate, DVec3(-100, 270, 395), 0.0}}});
    return s;
}

Scene make_cornell_glass() {
    Scene s = base("cornell-glass", cornell_camera(), {600, 600, 100, 50});
    set_solid_background(s, Color(0.0f));
    uint32_t red = add_lambertian(s, Color(0.65f, 0.05f, 0.05f));
    uint32_t white = add_lambertian(s, Color(0.73f));
    uint32_t green = add_lambertian(s, Color(0.12f, 0.45f, 0.15f));
    s.add(QuadShape{DVec3(555, 0, 0), Vec3(0, 0, 555), Vec3(0, 555, 0)}, green);
    s.add(QuadShape{DVec3(0, 0, 555), Vec3(0, 0, -555), Vec3(0, 555, 0)}, red);
    s.add(QuadShape{DVec3(0, 555, 0), Vec3(555, 0, 0), Vec3(0, 0, 555)}, white);
    s.add(QuadShape{DVec3(0, 0, 555), Vec3(555, 0, 0), Vec3(0, 0, -555)}, white);
    s.add(QuadShape{DVec3(555, 0, 555), Vec3(-555, 0, 0), Vec3(0, 555, 0)}, white);
    s.add(QuadShape{DVec3(213, 554, 227), Vec3(130, 0, 0), Vec3(0, 0, 105)}, add_diffuse_light(s, Color(15.0f), false));
    add_placed(s, "tall box", Object{BoxShape{DVec3(0), DVec3(165, 330, 165)}, white}, 15.0, DVec3(265, 0, 295));
    s.add(SphereShape{DVec3(190, 90, 190), 90.0f, std::nullopt}, add_dielectric(s, 1.5f));
    return s;
}

constexpr BuiltinScene scenes[] = {
    {"cover", "book 1 final: hundreds of random spheres, defocus blur", make_cover},
    {"three-spheres", "book 1: diffuse, hollow glass and metal spheres on a plane", make_three_spheres},
    {"bouncing-spheres", "book 2: the cover's spheres with motion blur on a checker plane", make_bouncing_spheres},
    {"checkered-spheres", "book 2: two checker-textured spheres", make_checkered_spheres},
    {"earth", "book 2: an image-textured globe", make_earth},
    {"perlin-spheres", "book 2: Perlin-noise marble sphere and plane", make_perlin_spheres},
    {"quads", "book 2: five coloured quads", make_quads},
    {"simple-light", "book 2: marble spheres lit by an area light", make_simple_light},
    {"cornell-box", "book 2: the Cornell box with two rotated boxes", make_cornell_box},
    {"cornell-smoke", "book 2: the Cornell box with smoke boxes", make_cornell_smoke},
    {"final", "book 2 final: every feature of the book in one scene", make_final},
    {"cornell-glass", "book 3: the Cornell box with a glass sphere", make_cornell_glass},
};

}  // namespace

std::span<const BuiltinScene> builtin_scenes() { return scenes; }

std::optional<Scene> make_builtin_scene(std::string_view name) {
    for (const BuiltinScene& s : scenes)
        if (s.name == name) {
            Scene scene = s.make();
            scene.description = std::string(s.description);
            return scene;
        }
    return std::nullopt;
}

}  // namespace glint
