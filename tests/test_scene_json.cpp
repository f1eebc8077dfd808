#include "test_util.h"

#include "render/render.h"
#include "scene/builtin_scenes.h"
#include "sceneio/scene_json.h"

using namespace glint;
using glint::test::compile_ok;

namespace {

std::vector<float> render_small(const Scene& scene) { return glint::test::render_scene(scene, 24, 24, 2).film.linear_rgb(); }

std::string error_of(const std::string& text) {
    Result<Scene> s = parse_scene_json(text, "test.json");
    return s.ok() ? std::string() : s.error();
}

}  // namespace

TEST(SceneJson, EveryBuiltinSceneRoundTripsToTheSameTextAndImage) {
    for (const BuiltinScene& b : builtin_scenes()) {
        SCOPED_TRACE(std::string(b.name));
        Scene original = *make_builtin_scene(b.name);
        std::string text = scene_to_json(original);
        Result<Scene> back = parse_scene_json(text, "export.json");
        ASSERT_TRUE(back.ok()) << back.error();
        EXPECT_EQ(scene_to_json(*back), text);
        EXPECT_EQ(back->defaults.samples_per_pixel, original.defaults.samples_per_pixel);
        if (b.name == "cover" || b.name == "final" || b.name == "cornell-smoke" || b.name == "earth") {
            EXPECT_EQ(render_small(*back), render_small(original));
        }
    }
}

TEST(SceneJson, HandWrittenSceneWithNamesInlineColoursAndTransforms) {
    const char* text = R"({
      "camera": {"look_from": [0, 0, 5], "look_at": [0, 0, 0], "vfov": 40},
      "background": {"type": "solid", "color": [1, 1, 1]},
      "materials": [
        {"name": "red", "type": "lambertian", "albedo": [0.8, 0.1, 0.1]},
        {"name": "mirror", "type": "metal", "albedo": [0.9, 0.9, 0.9], "fuzz": 0.1}
      ],
      "groups": [{"name": "crate", "objects": [{"type": "box", "min": [-1, -1, -1], "max": [1, 1, 1], "material": "mirror"}]}],
      "objects": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red"},
        {"type": "plane", "point": [0, -1, 0], "normal": [0, 1, 0], "material": 0}
      ],
      "instances": [{"group": "crate", "transform": [{"rotate_y": 30}, {"translate": [3, 0, 0]}]}]
    })";
    Result<Scene> s = parse_scene_json(text, "hand.json");
    ASSERT_TRUE(s.ok()) << s.error();
    EXPECT_EQ(s->materials.size(), 2u);
    EXPECT_EQ(s->groups.size(), 2u);
    ASSERT_EQ(s->groups[0].instances.size(), 1u);
    EXPECT_EQ(s->groups[0].instances[0].transform.size(), 2u);
    CompiledScene c = compile_ok(*s);
    EXPECT_EQ(c.planes.size(), 1u);
    EXPECT_EQ(c.instances.size(), 2u);
}

TEST(SceneJson, MalformedJsonNamesLineAndColumn) {
    std::string e = error_of("{\n  \"camera\": {\n    \"vfov\": 20,,\n  }\n}");
    EXPECT_NE(e.find("test.json:3:"), std::string::npos) << e;
    EXPECT_NE(e.find("invalid JSON"), std::string::npos) << e;
}

TEST(SceneJson, SemanticErrorsNameThePlace) {
    const std::string cam = R"("camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40})";
    std::string e = error_of("{" + cam + R"(, "materials": [{"type": "plastic", "albedo": [1,1,1]}]})");
    EXPECT_NE(e.find("materials[0].type"), std::string::npos) << e;
    EXPECT_NE(e.find("unknown material type 'plastic'"), std::string::npos) << e;
    e = error_of("{" + cam + R"(, "materials": [{"type": "lambertian", "albedo": [1,1,1]}], "objects": [{"type": "sphere", "center": [0,0,0], "material": 0}]})");
    EXPECT_NE(e.find("objects[0]: missing field 'radius'"), std::string::npos) << e;
    e = error_of("{" + cam + R"(, "objects": [{"type": "sphere", "center": [0,0,0], "radius": 1, "material": "gold"}]})");
    EXPECT_NE(e.find("unknown material 'gold'"), std::string::npos) << e;
    e = error_of("{" + cam + R"(, "materials": [{"type": "lambertian", "albedo": [1,1]}]})");
    EXPECT_NE(e.find("materials[0].albedo: expected an array of 3 numbers"), std::string::npos) << e;
    e = error_of("{" + cam + R"(, "materials": [{"type": "metal", "albedo": [1,1,1], "fuz": 0.3}]})");
    EXPECT_NE(e.find("unknown field 'fuz'"), std::string::npos) << e;
    e = error_of(R"({"camera": {"look_at": [0,0,0], "vfov": 40}})");
    EXPECT_NE(e.find("camera: missing field 'look_from'"), std::string::npos) << e;
    e = error_of("[1, 2]");
    EXPECT_NE(e.find("expected an object"), std::string::npos) << e;
}

TEST(SceneJson, MissingFileIsAnError) {
    Result<Scene> s = load_scene_json("/nonexistent/scene.json");
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().find("/nonexistent/scene.json"), std::string::npos);
}

TEST(SceneJson, CoordinatesBeyondSinglePrecisionAreRefusedWherePlaced) {
    auto compile_error = [](const std::string& camera, const std::string& body) {
        std::string text = R"({"camera": )" + camera + R"(, "materials": [{"type": "lambertian", "albedo": [0.5,0.5,0.5]}], )" + body + "}";
        Result<Scene> s = parse_scene_json(text, "far.json");
        if (!s.ok()) return "parse: " + s.error();
        Result<CompiledScene> c = compile_scene(*s);
        return c.ok() ? std::string() : c.error();
    };
    const std::string near_camera = R"({"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40})";
    auto sphere = [](const std::string& centre, const std::string& radius) {
        return R"({"type": "sphere", "center": )" + centre + R"(, "radius": )" + radius + R"(, "material": 0})";
    };
    // Far, but within reach of each other and the camera: accepted (the compiler measures from their centre).
    EXPECT_EQ(compile_error(R"({"look_from": [1e17,0,5], "look_at": [1e17,0,0], "vfov": 40})",
                            R"("objects": [)" + sphere("[1e17,0,0]", "1") + "]"), "");
    // The fuzzer's case: a quad corner at 2e69 next to a sphere at the origin.
    std::string e = compile_error(near_camera, R"("objects": [)" + sphere("[0,0,0]", "1") +
                                                   R"(, {"type": "quad", "q": [2e69,0,0], "u": [1,0,0], "v": [0,1,0], "material": 0}])");
    EXPECT_NE(e.find("group 'root': its objects reach 2e+69 from the group's centre; at most 1e+18 is supported"), std::string::npos) << e;
    // Two groups each compact, placed 1e30 apart by a translation.
    e = compile_error(near_camera, R"("groups": [{"name": "ball", "objects": [)" + sphere("[0,0,0]", "1") +
                                       R"(]}], "instances": [{"group": "ball"}, {"group": "ball", "transform": [{"translate": [1e30,0,0]}]}])");
    EXPECT_NE(e.find("scene: instances place objects 1e+30 from the scene's centre"), std::string::npos) << e;
    // A scale that blows a unit sphere up to 1e25.
    e = compile_error(near_camera, R"("groups": [{"name": "ball", "objects": [)" + sphere("[0,0,0]", "1") +
                                       R"(]}], "instances": [{"group": "ball", "transform": [{"scale": [1e25,1e25,1e25]}]}])");
    EXPECT_NE(e.find("scene: instances place objects 1e+25"), std::string::npos) << e;
    // A camera 1e20 away from everything.
    e = compile_error(R"({"look_from": [0,0,1e20], "look_at": [0,0,0], "vfov": 40})", R"("objects": [)" + sphere("[0,0,0]", "1") + "]");
    EXPECT_NE(e.find("camera: look_from lies 1e+20 from the scene's centre"), std::string::npos) << e;
    // A plane through a point at 1e19.
    e = compile_error(near_camera, R"("objects": [{"type": "plane", "point": [0,1e19,0], "normal": [0,1,0], "material": 0}])");
    EXPECT_NE(e.find("object 0: plane point lies 1e+19 from the scene's centre"), std::string::npos) << e;
}
