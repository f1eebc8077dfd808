#include "sceneio/scene_json.h"

#include "film/image_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace glint {
namespace {

using json = nlohmann::json;

constexpr int format_version = 1;

/// Thrown inside the reader only; caught at the API boundary and turned into an Error.
struct ReadError {
    std::string message;
};

class Reader {
public:
    explicit Reader(std::string source) : m_source(std::move(source)) {}

    [[noreturn]] void fail(const std::string& path, const std::string& message) const {
        throw ReadError{m_source + ": " + path + ": " + message};
    }

    const json& field(const json& obj, const std::string& path, const char* key) const {
        auto it = obj.find(key);
        if (it == obj.end()) fail(path, std::string("missing field '") + key + "'");
        return *it;
    }

    void expect_object(const json& j, const std::string& path) const {
        if (!j.is_object()) fail(path, "expected an object");
    }

    /// Rejects keys outside `allowed`, so that a misspelt field is an error rather than silently ignored.
    void allow_only(const json& obj, const std::string& path, std::initializer_list<const char*> allowed) const {
        for (auto it = obj.begin(); it != obj.end(); ++it) {
            bool known = false;
            for (const char* a : allowed) known |= it.key() == a;
            if (!known) fail(path, "unknown field '" + it.key() + "'");
        }
    }

    float number(const json& j, const std::string& path) const {
        if (!j.is_number()) fail(path, "expected a number");
        return j.get<float>();
    }
    float number(const json& obj, const std::string& path, const char* key) const {
        return number(field(obj, path, key), path + "." + key);
    }
    float number_or(const json& obj, const std::string& path, const char* key, float fallback) const {
        return obj.contains(key) ? number(obj, path, key) : fallback;
    }
    int integer(const json& obj, const std::string& path, const char* key) const {
        const json& j = field(obj, path, key);
        if (!j.is_number_integer()) fail(path + "." + key, "expected an integer");
        return j.get<int>();
    }
    uint32_t unsigned_or(const json& obj, const std::string& path, const char* key, uint32_t fallback) const {
        if (!obj.contains(key)) return fallback;
        const json& j = obj.at(key);
        if (!j.is_number_unsigned()) fail(path + "." + key, "expected a non-negative integer");
        return j.get<uint32_t>();
    }
    bool boolean_or(const json& obj, const std::string& path, const char* key, bool fallback) const {
        if (!obj.contains(key)) return fallback;
        const json& j = obj.at(key);
        if (!j.is_boolean()) fail(path + "." + key, "expected true or false");
        return j.get<bool>();
    }
    std::string string(const json& obj, const std::string& path, const char* key) const {
        const json& j = field(obj, path, key);
        if (!j.is_string()) fail(path + "." + key, "expected a string");
        return j.get<std::string>();
    }
    std::string string_or(const json& obj, const std::string& path, const char* key, const std::string& fallback) const {
        return obj.contains(key) ? string(obj, path, key) : fallback;
    }
    /// A number kept in double precision (positions, translations, angles).
    double dnumber(const json& j, const std::string& path) const {
        if (!j.is_number()) fail(path, "expected a number");
        return j.get<double>();
    }
    DVec3 dvec3(const json& j, const std::string& path) const {
        if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers");
        return DVec3(dnumber(j[0], path + "[0]"), dnumber(j[1], path + "[1]"), dnumber(j[2], path + "[2]"));
    }
    DVec3 dvec3(const json& obj, const std::string& path, const char* key) const {
        return dvec3(field(obj, path, key), path + "." + key);
    }
    Vec3 vec3(const json& j, const std::string& path) const {
        if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers");
        return Vec3(number(j[0], path + "[0]"), number(j[1], path + "[1]"), number(j[2], path + "[2]"));
    }
    Vec3 vec3(const json& obj, const std::string& path, const char* key) const {
        return vec3(field(obj, path, key), path + "." + key);
    }
    Vec3 vec3_or(const json& obj, const std::string& path, const char* key, Vec3 fallback) const {
        return obj.contains(key) ? vec3(obj, path, key) : fallback;
    }
    const json& array(const json& obj, const std::string& path, const char* key) const {
        const json& j = field(obj, path, key);
        if (!j.is_array()) fail(path + "." + key, "expected an array");
        return j;
    }

private:
    std::string m_source;
};

/// Resolves references by name (string) or index (integer) into a table.
class NameTable {
public:
    NameTable(const char* kind) : m_kind(kind) {}
    void add(const std::string& name, uint32_t index) {
        if (!name.empty()) m_index.emplace(name, index);
        m_size = std::max(m_size, index + 1);
    }
    bool contains(const std::string& name) const { return m_index.count(name) != 0; }
    uint32_t resolve(const Reader& r, const json& ref, const std::string& path) const {
        if (ref.is_string()) {
            auto it = m_index.find(ref.get<std::string>());
            if (it == m_index.end()) r.fail(path, std::string("unknown ") + m_kind + " '" + ref.get<std::string>() + "'");
            return it->second;
        }
        if (ref.is_number_unsigned() && ref.get<uint64_t>() < m_size) return ref.get<uint32_t>();
        r.fail(path, std::string("expected the name or index of a ") + m_kind);
    }

private:
    const char* m_kind;
    std::map<std::string, uint32_t> m_index;
    uint32_t m_size = 0;
};

class SceneReader {
public:
    SceneReader(const std::string& source, std::string base_dir) : m_r(source), m_base_dir(std::move(base_dir)) {}

    Scene read(const json& root) {
        m_r.expect_object(root, "(top level)");
        m_r.allow_only(root, "(top level)", {"format", "version", "name", "description", "generator", "render", "camera",
                                             "background", "textures", "materials", "groups", "objects", "instances"});
        if (root.contains("version")) {
            int v = m_r.integer(root, "(top level)", "version");
            if (v != format_version) m_r.fail("version", "unsupported version " + std::to_string(v) + " (this Glint reads version 1)");
        }
        Scene s;
        s.name = m_r.string_or(root, "(top level)", "name", "");
        s.description = m_r.string_or(root, "(top level)", "description", "");
        if (root.contains("render")) read_render(root["render"], s.defaults);
        if (root.contains("generator")) {
            const json& g = root["generator"];
            m_r.expect_object(g, "generator");
            for (auto it = g.begin(); it != g.end(); ++it) {
                if (!it.value().is_string()) m_r.fail("generator." + it.key(), "expected a string");
                s.generator.push_back({it.key(), it.value().get<std::string>()});
            }
        }
        if (root.contains("camera")) read_camera(root["camera"], s.camera);
        if (root.contains("background")) read_background(root["background"], s.background);
        if (root.contains("textures")) {
            const json& list = m_r.array(root, "(top level)", "textures");
            for (size_t i = 0; i < list.size(); ++i) read_texture(list[i], "textures[" + std::to_string(i) + "]", s);
        }
        if (root.contains("materials")) {
            const json& list = m_r.array(root, "(top level)", "materials");
            for (size_t i = 0; i < list.size(); ++i) read_material(list[i], "materials[" + std::to_string(i) + "]", s);
        }
        // Group names first, so that instances may refer to groups defined later.
        std::vector<const json*> group_bodies;
        if (root.contains("groups")) {
            const json& list = m_r.array(root, "(top level)", "groups");
            for (size_t i = 0; i < list.size(); ++i) {
                std::string path = "groups[" + std::to_string(i) + "]";
                m_r.expect_object(list[i], path);
                m_r.allow_only(list[i], path, {"name", "objects", "instances"});
                std::string name = m_r.string(list[i], path, "name");
                if (m_groups.contains(name)) m_r.fail(path + ".name", "duplicate group name '" + name + "'");
                m_groups.add(name, s.add_group(name));
                group_bodies.push_back(&list[i]);
            }
        }
        read_group_body(root, "", s, 0);
        for (size_t i = 0; i < group_bodies.size(); ++i)
            read_group_body(*group_bodies[i], "groups[" + std::to_string(i) + "].", s, static_cast<uint32_t>(i + 1));
        return s;
    }

private:
    void read_render(const json& j, RenderDefaults& d) {
        m_r.expect_object(j, "render");
        m_r.allow_only(j, "render", {"width", "height", "samples_per_pixel", "max_depth", "seed", "integrator", "sampler"});
        if (j.contains("seed")) {
            if (!j["seed"].is_number_unsigned()) m_r.fail("render.seed", "expected a non-negative integer");
            d.seed = j["seed"].get<uint64_t>();
        }
        d.integrator = m_r.string_or(j, "render", "integrator", "");
        if (!d.integrator.empty() && d.integrator != "books" && d.integrator != "nee")
            m_r.fail("render.integrator", "expected books or nee, got '" + d.integrator + "'");
        d.sampler = m_r.string_or(j, "render", "sampler", "");
        if (!d.sampler.empty() && d.sampler != "random" && d.sampler != "sobol")
            m_r.fail("render.sampler", "expected random or sobol, got '" + d.sampler + "'");
        if (j.contains("width")) d.width = m_r.integer(j, "render", "width");
        if (j.contains("height")) d.height = m_r.integer(j, "render", "height");
        if (j.contains("samples_per_pixel")) d.samples_per_pixel = m_r.integer(j, "render", "samples_per_pixel");
        if (j.contains("max_depth")) d.max_depth = m_r.integer(j, "render", "max_depth");
        if (d.width <= 0 || d.height <= 0 || d.samples_per_pixel <= 0 || d.max_depth <= 0)
            m_r.fail("render", "width, height, samples_per_pixel and max_depth must be positive");
    }

    void read_camera(const json& j, CameraDesc& c) {
        m_r.expect_object(j, "camera");
        m_r.allow_only(j, "camera", {"look_from", "look_at", "up", "vfov", "defocus_angle", "focus_distance", "shutter"});
        c.look_from = m_r.dvec3(j, "camera", "look_from");
        c.look_at = m_r.dvec3(j, "camera", "look_at");
        c.up = m_r.vec3_or(j, "camera", "up", c.up);
        c.vfov = m_r.number(j, "camera", "vfov");
        c.defocus_angle = m_r.number_or(j, "camera", "defocus_angle", 0.0f);
        c.focus_distance = m_r.number_or(j, "camera", "focus_distance", 10.0f);
        if (j.contains("shutter")) {
            const json& sh = j["shutter"];
            if (!sh.is_array() || sh.size() != 2) m_r.fail("camera.shutter", "expected [open, close]");
            c.shutter_open = m_r.number(sh[0], "camera.shutter[0]");
            c.shutter_close = m_r.number(sh[1], "camera.shutter[1]");
        }
    }

    void read_background(const json& j, Background& b) {
        m_r.expect_object(j, "background");
        std::string type = m_r.string(j, "background", "type");
        if (type == "sky") {
            m_r.allow_only(j, "background", {"type"});
            b.kind = Background::Kind::sky;
        } else if (type == "solid") {
            m_r.allow_only(j, "background", {"type", "color"});
            b.kind = Background::Kind::solid;
            b.color = m_r.vec3(j, "background", "color");
        } else {
            m_r.fail("background.type", "unknown background type '" + type + "' (known: sky, solid)");
        }
    }

    void read_texture(const json& j, const std::string& path, Scene& s) {
        m_r.expect_object(j, path);
        TextureDesc t;
        t.name = m_r.string_or(j, path, "name", "");
        std::string type = m_r.string(j, path, "type");
        if (type == "solid") {
            m_r.allow_only(j, path, {"name", "type", "color"});
            t.params.type = TextureType::solid;
            t.params.color = m_r.vec3(j, path, "color");
        } else if (type == "checker") {
            m_r.allow_only(j, path, {"name", "type", "scale", "even", "odd", "frame_origin", "frame_scale"});
            t.params.type = TextureType::checker;
            t.params.scale = m_r.number(j, path, "scale");
            t.params.even = m_r.vec3(j, path, "even");
            t.params.odd = m_r.vec3(j, path, "odd");
        } else if (type == "image") {
            m_r.allow_only(j, path, {"name", "type", "file"});
            t.params.type = TextureType::image;
            t.image_path = m_r.string(j, path, "file");
            if (!t.image_path.empty() && t.image_path[0] != '/' && !m_base_dir.empty()) t.image_path = m_base_dir + "/" + t.image_path;
        } else if (type == "noise") {
            m_r.allow_only(j, path, {"name", "type", "scale", "seed", "skip", "frame_origin", "frame_scale"});
            t.params.type = TextureType::noise;
            t.params.scale = m_r.number(j, path, "scale");
            t.noise_seed = m_r.unsigned_or(j, path, "seed", 1);
            t.noise_skip = m_r.unsigned_or(j, path, "skip", 0);
        } else {
            m_r.fail(path + ".type", "unknown texture type '" + type + "' (known: solid, checker, image, noise)");
        }
        if (j.contains("frame_origin")) t.frame_origin = m_r.dvec3(j, path, "frame_origin");
        t.frame_scale = m_r.number_or(j, path, "frame_scale", 1.0f);
        if (!t.name.empty() && m_textures.contains(t.name)) m_r.fail(path + ".name", "duplicate texture name '" + t.name + "'");
        m_textures.add(t.name, s.add_texture(t));
    }

    /// A material's colour: a "texture" reference, or an inline colour under `color_key`.
    uint32_t read_color_source(const json& j, const std::string& path, const char* color_key, Scene& s) {
        if (j.contains("texture")) {
            if (j.contains(color_key)) m_r.fail(path, std::string("give either 'texture' or '") + color_key + "', not both");
            return m_textures.resolve(m_r, j["texture"], path + ".texture");
        }
        uint32_t index = s.add_solid(m_r.vec3(j, path, color_key));
        m_textures.add("", index);
        return index;
    }

    void read_material(const json& j, const std::string& path, Scene& s) {
        m_r.expect_object(j, path);
        std::string name = m_r.string_or(j, path, "name", "");
        std::string type = m_r.string(j, path, "type");
        Material m;
        if (type == "lambertian" || type == "isotropic") {
            m_r.allow_only(j, path, {"name", "type", "albedo", "texture"});
            m.type = type == "lambertian" ? MaterialType::lambertian : MaterialType::isotropic;
            m.texture = read_color_source(j, path, "albedo", s);
        } else if (type == "metal") {
            m_r.allow_only(j, path, {"name", "type", "albedo", "texture", "fuzz"});
            m.type = MaterialType::metal;
            m.texture = read_color_source(j, path, "albedo", s);
            m.fuzz = m_r.number_or(j, path, "fuzz", 0.0f);
        } else if (type == "dielectric") {
            // A dielectric reads no texture; one may still be named, to keep if the type is edited later.
            m_r.allow_only(j, path, {"name", "type", "eta", "texture"});
            m.type = MaterialType::dielectric;
            m.eta = m_r.number(j, path, "eta");
            if (j.contains("texture")) {
                m.texture = m_textures.resolve(m_r, j["texture"], path + ".texture");
            } else {
                m.texture = s.add_solid(Color(1.0f));
                m_textures.add("", m.texture);
            }
        } else if (type == "diffuse_light") {
            m_r.allow_only(j, path, {"name", "type", "emission", "texture", "two_sided"});
            m.type = MaterialType::diffuse_light;
            m.texture = read_color_source(j, path, "emission", s);
            m.two_sided = m_r.boolean_or(j, path, "two_sided", true);
        } else {
            m_r.fail(path + ".type",
                     "unknown material type '" + type + "' (known: lambertian, metal, dielectric, diffuse_light, isotropic)");
        }
        if (!name.empty() && m_materials.contains(name)) m_r.fail(path + ".name", "duplicate material name '" + name + "'");
        m_materials.add(name, s.add_material(m, name));
    }

    Object read_object(const json& j, const std::string& path) {
        m_r.expect_object(j, path);
        std::string type = m_r.string(j, path, "type");
        Object o;
        o.material = m_materials.resolve(m_r, m_r.field(j, path, "material"), path + ".material");
        o.density = m_r.number_or(j, path, "density", 0.0f);
        if (type == "sphere") {
            m_r.allow_only(j, path, {"type", "material", "density", "center", "radius", "center1"});
            SphereShape sphere;
            sphere.center = m_r.dvec3(j, path, "center");
            sphere.radius = m_r.number(j, path, "radius");
            if (j.contains("center1")) sphere.center1 = m_r.dvec3(j, path, "center1");
            o.shape = sphere;
        } else if (type == "quad") {
            m_r.allow_only(j, path, {"type", "material", "density", "q", "u", "v"});
            o.shape = QuadShape{m_r.dvec3(j, path, "q"), m_r.vec3(j, path, "u"), m_r.vec3(j, path, "v")};
        } else if (type == "box") {
            m_r.allow_only(j, path, {"type", "material", "density", "min", "max"});
            o.shape = BoxShape{m_r.dvec3(j, path, "min"), m_r.dvec3(j, path, "max")};
        } else if (type == "plane") {
            m_r.allow_only(j, path, {"type", "material", "density", "point", "normal"});
            o.shape = PlaneShape{m_r.dvec3(j, path, "point"), m_r.vec3(j, path, "normal")};
        } else {
            m_r.fail(path + ".type", "unknown object type '" + type + "' (known: sphere, quad, box, plane)");
        }
        return o;
    }

    std::vector<TransformStep> read_transform(const json& j, const std::string& path) {
        if (!j.is_array()) m_r.fail(path, "expected an array of steps such as {\"rotate_y\": 15} or {\"translate\": [x, y, z]}");
        std::vector<TransformStep> steps;
        for (size_t i = 0; i < j.size(); ++i) {
            std::string p = path + "[" + std::to_string(i) + "]";
            const json& step = j[i];
            if (!step.is_object() || step.size() != 1) m_r.fail(p, "expected an object with one key");
            TransformStep t;
            if (step.contains("translate")) {
                t.kind = TransformStep::Kind::translate;
                t.vector = m_r.dvec3(step, p, "translate");
            } else if (step.contains("rotate_y")) {
                t.kind = TransformStep::Kind::rotate;
                t.vector = DVec3(0, 1, 0);
                t.degrees = m_r.dnumber(m_r.field(step, p, "rotate_y"), p + ".rotate_y");
            } else if (step.contains("rotate")) {
                const json& r = step["rotate"];
                m_r.expect_object(r, p + ".rotate");
                m_r.allow_only(r, p + ".rotate", {"axis", "degrees"});
                t.kind = TransformStep::Kind::rotate;
                t.vector = m_r.dvec3(r, p + ".rotate", "axis");
                t.degrees = m_r.dnumber(m_r.field(r, p + ".rotate", "degrees"), p + ".rotate.degrees");
            } else if (step.contains("scale")) {
                t.kind = TransformStep::Kind::scale;
                const json& sc = step["scale"];
                t.vector = sc.is_number() ? DVec3(m_r.dnumber(sc, p + ".scale")) : m_r.dvec3(sc, p + ".scale");
            } else {
                m_r.fail(p, "unknown transform step '" + step.begin().key() + "' (known: translate, rotate_y, rotate, scale)");
            }
            steps.push_back(t);
        }
        return steps;
    }

    void read_group_body(const json& j, const std::string& prefix, Scene& s, uint32_t group) {
        if (j.contains("objects")) {
            const json& list = m_r.array(j, prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1), "objects");
            for (size_t i = 0; i < list.size(); ++i)
                s.groups[group].objects.push_back(read_object(list[i], prefix + "objects[" + std::to_string(i) + "]"));
        }
        if (j.contains("instances")) {
            const json& list = m_r.array(j, prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1), "instances");
            for (size_t i = 0; i < list.size(); ++i) {
                std::string path = prefix + "instances[" + std::to_string(i) + "]";
                m_r.expect_object(list[i], path);
                m_r.allow_only(list[i], path, {"group", "transform"});
                Instance inst;
                inst.group = m_groups.resolve(m_r, m_r.field(list[i], path, "group"), path + ".group");
                if (list[i].contains("transform")) inst.transform = read_transform(list[i]["transform"], path + ".transform");
                s.groups[group].instances.push_back(std::move(inst));
            }
        }
    }

    Reader m_r;
    std::string m_base_dir;
    NameTable m_textures{"texture"}, m_materials{"material"}, m_groups{"group"};
};

// ---------------------------------------------------------------------------------------------------------
// Writing. Insertion-ordered JSON, floats written as the shortest decimal that reads back to the same float.

using ojson = nlohmann::ordered_json;

ojson num(float f) {
    char buf[32];
    for (int precision = 6; precision <= 9; ++precision) {
        std::snprintf(buf, sizeof buf, "%.*g", precision, static_cast<double>(f));
        if (std::strtof(buf, nullptr) == f) break;
    }
    return std::strtod(buf, nullptr);
}

ojson to_json(Vec3 v) { return ojson::array({num(v.x), num(v.y), num(v.z)}); }
/// Doubles are written as the shortest decimal that reads back to the same double.
ojson to_json(DVec3 v) { return ojson::array({v.x, v.y, v.z}); }

/// Pretty-prints with one tab per level, keeping arrays of numbers on one line.
void write_pretty(const ojson& j, std::string& out, int depth) {
    auto indent = [&](int d) { out.append(static_cast<size_t>(d), '\t'); };
    if (j.is_object() && !j.empty()) {
        out += "{\n";
        size_t i = 0;
        for (auto it = j.begin(); it != j.end(); ++it, ++i) {
            indent(depth + 1);
            out += ojson(it.key()).dump() + ": ";
            write_pretty(it.value(), out, depth + 1);
            out += i + 1 < j.size() ? ",\n" : "\n";
        }
        indent(depth);
        out += "}";
    } else if (j.is_array() && !j.empty() && !std::all_of(j.begin(), j.end(), [](const ojson& e) { return e.is_primitive(); })) {
        out += "[\n";
        for (size_t i = 0; i < j.size(); ++i) {
            indent(depth + 1);
            write_pretty(j[i], out, depth + 1);
            out += i + 1 < j.size() ? ",\n" : "\n";
        }
        indent(depth);
        out += "]";
    } else if (j.is_array()) {
        out += "[";
        for (size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + j[i].dump();
        out += "]";
    } else {
        out += j.dump();
    }
}

ojson shape_json(const Object& o, const ojson& material_ref) {
    ojson j;
    std::visit(
        [&](const auto& shape) {
            using T = std::decay_t<decltype(shape)>;
            if constexpr (std::is_same_v<T, SphereShape>) {
                j["type"] = "sphere";
                j["center"] = to_json(shape.center);
                j["radius"] = num(shape.radius);
                if (shape.center1) j["center1"] = to_json(*shape.center1);
            } else if constexpr (std::is_same_v<T, QuadShape>) {
                j["type"] = "quad";
                j["q"] = to_json(shape.q);
                j["u"] = to_json(shape.u);
                j["v"] = to_json(shape.v);
            } else if constexpr (std::is_same_v<T, BoxShape>) {
                j["type"] = "box";
                j["min"] = to_json(shape.min);
                j["max"] = to_json(shape.max);
            } else {
                j["type"] = "plane";
                j["point"] = to_json(shape.point);
                j["normal"] = to_json(shape.normal);
            }
        },
        o.shape);
    j["material"] = material_ref;
    if (o.density > 0.0f) j["density"] = num(o.density);
    return j;
}

/// A solid texture's frame, written only when it is not the default.
void frame_json(const TextureDesc& t, ojson& j) {
    if (t.frame_origin != DVec3(0.0)) j["frame_origin"] = to_json(t.frame_origin);
    if (t.frame_scale != 1.0f) j["frame_scale"] = num(t.frame_scale);
}

ojson transform_json(const std::vector<TransformStep>& steps) {
    ojson list = ojson::array();
    for (const TransformStep& t : steps) {
        switch (t.kind) {
            case TransformStep::Kind::translate: list.push_back({{"translate", to_json(t.vector)}}); break;
            case TransformStep::Kind::rotate:
                if (t.vector == DVec3(0, 1, 0))
                    list.push_back({{"rotate_y", t.degrees}});
                else
                    list.push_back({{"rotate", {{"axis", to_json(t.vector)}, {"degrees", t.degrees}}}});
                break;
            case TransformStep::Kind::scale: list.push_back({{"scale", to_json(t.vector)}}); break;
        }
    }
    return list;
}

/// A reference by name when the name is unique in its table, else by index.
template <class T>
std::vector<ojson> references(const std::vector<T>& items) {
    std::map<std::string, int> uses;
    for (const T& item : items) ++uses[item.name];
    std::vector<ojson> refs;
    for (size_t i = 0; i < items.size(); ++i) {
        const std::string& n = items[i].name;
        refs.push_back(!n.empty() && uses[n] == 1 ? ojson(n) : ojson(i));
    }
    return refs;
}

}  // namespace

Result<Scene> parse_scene_json(const std::string& text, const std::string& source, const std::string& base_dir) {
    json root;
    try {
        root = json::parse(text);
    } catch (const json::parse_error& e) {
        // Count lines and columns up to the byte where parsing stopped.
        size_t line = 1, column = 1;
        size_t end = std::min(static_cast<size_t>(e.byte == 0 ? 0 : e.byte - 1), text.size());
        for (size_t i = 0; i < end; ++i) {
            if (text[i] == '\n') {
                ++line;
                column = 1;
            } else {
                ++column;
            }
        }
        std::string what = e.what();
        size_t colon = what.rfind(": ");
        std::string reason = colon == std::string::npos ? what : what.substr(colon + 2);
        return Error{source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": invalid JSON: " + reason};
    } catch (const json::exception& e) {
        // Anything else the parser throws (a number too large for a double: out_of_range.406) is bad input
        // too, never an exception out of the library (the fuzzer found this one).
        return Error{source + ": " + e.what()};
    }
    try {
        return SceneReader(source, base_dir).read(root);
    } catch (const ReadError& e) {
        return Error{e.message};
    } catch (const json::exception& e) {
        return Error{source + ": " + e.what()};
    }
}

Result<Scene> load_scene_json(const std::string& path) {
    // Only a regular file of bounded size: a device (/dev/zero) or a pipe would be read without end, and
    // parsing takes about ten times a file's size in memory.
    std::error_code ec;
    std::filesystem::file_status status = std::filesystem::status(path, ec);
    if (!ec && std::filesystem::exists(status)) {
        if (!std::filesystem::is_regular_file(status)) return Error{path + ": not a regular file, so not a scene file"};
        uintmax_t size = std::filesystem::file_size(path, ec);
        if (!ec && size > max_scene_file_bytes)
            return Error{path + ": scene file of " + std::to_string(size) + " bytes; at most " + std::to_string(max_scene_file_bytes) +
                         " are read (instance groups describe big scenes in little space)"};
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path + ": cannot open scene file"};
    std::stringstream buffer;
    buffer << in.rdbuf();
    size_t slash = path.find_last_of('/');
    std::string dir = slash == std::string::npos ? "" : path.substr(0, slash);
    return parse_scene_json(buffer.str(), path, dir);
}

std::string scene_to_json(const Scene& s) {
    ojson root;
    root["format"] = "glint-scene";
    root["version"] = format_version;
    root["name"] = s.name;
    if (!s.description.empty()) root["description"] = s.description;
    if (!s.generator.empty()) {
        ojson g = ojson::object();
        for (const auto& [key, value] : s.generator) g[key] = value;
        root["generator"] = g;
    }
    root["render"] = {{"width", s.defaults.width}, {"height", s.defaults.height},
                      {"samples_per_pixel", s.defaults.samples_per_pixel}, {"max_depth", s.defaults.max_depth}};
    if (s.defaults.seed != 0) root["render"]["seed"] = s.defaults.seed;
    if (!s.defaults.integrator.empty()) root["render"]["integrator"] = s.defaults.integrator;
    if (!s.defaults.sampler.empty()) root["render"]["sampler"] = s.defaults.sampler;
    const CameraDesc& c = s.camera;
    root["camera"] = {{"look_from", to_json(c.look_from)}, {"look_at", to_json(c.look_at)}, {"up", to_json(c.up)},
                      {"vfov", num(c.vfov)}, {"defocus_angle", num(c.defocus_angle)}, {"focus_distance", num(c.focus_distance)},
                      {"shutter", ojson::array({num(c.shutter_open), num(c.shutter_close)})}};
    if (s.background.kind == Background::Kind::sky)
        root["background"] = {{"type", "sky"}};
    else
        root["background"] = {{"type", "solid"}, {"color", to_json(s.background.color)}};

    // Every texture is written, named "t<index>" when it has no unique name, so materials keep their indices.
    std::vector<ojson> tex_refs = references(s.textures);
    ojson textures = ojson::array();
    for (size_t i = 0; i < s.textures.size(); ++i) {
        const TextureDesc& t = s.textures[i];
        ojson j;
        if (tex_refs[i].is_string()) j["name"] = t.name;
        switch (t.params.type) {
            case TextureType::solid: j["type"] = "solid"; j["color"] = to_json(t.params.color); break;
            case TextureType::checker:
                j["type"] = "checker";
                j["scale"] = num(t.params.scale);
                j["even"] = to_json(t.params.even);
                j["odd"] = to_json(t.params.odd);
                frame_json(t, j);
                break;
            case TextureType::image: j["type"] = "image"; j["file"] = t.image_path; break;
            case TextureType::noise:
                j["type"] = "noise";
                j["scale"] = num(t.params.scale);
                j["seed"] = t.noise_seed;
                j["skip"] = t.noise_skip;
                frame_json(t, j);
                break;
        }
        textures.push_back(j);
    }
    root["textures"] = textures;

    std::vector<ojson> mat_refs = references(s.materials);
    ojson materials = ojson::array();
    for (size_t i = 0; i < s.materials.size(); ++i) {
        const Material& m = s.materials[i].params;
        ojson j;
        if (mat_refs[i].is_string()) j["name"] = s.materials[i].name;
        j["type"] = material_type_names[static_cast<int>(m.type)];
        j["texture"] = m.texture < tex_refs.size() ? tex_refs[m.texture] : ojson(m.texture);
        if (m.type == MaterialType::metal) j["fuzz"] = num(m.fuzz);
        if (m.type == MaterialType::dielectric) j["eta"] = num(m.eta);
        if (m.type == MaterialType::diffuse_light) j["two_sided"] = m.two_sided;
        materials.push_back(j);
    }
    root["materials"] = materials;

    auto material_ref = [&](uint32_t m) { return m < mat_refs.size() ? mat_refs[m] : ojson(m); };
    // Groups are referred to by name: unnamed or repeated names get a generated one.
    std::vector<std::string> group_names;
    std::map<std::string, int> group_uses;
    for (const Group& g : s.groups) ++group_uses[g.name];
    for (size_t i = 0; i < s.groups.size(); ++i)
        group_names.push_back(!s.groups[i].name.empty() && group_uses[s.groups[i].name] == 1 ? s.groups[i].name
                                                                                           : "group" + std::to_string(i));
    auto write_body = [&](const Group& g, ojson& out) {
        ojson objects = ojson::array();
        for (const Object& o : g.objects) objects.push_back(shape_json(o, material_ref(o.material)));
        out["objects"] = objects;
        ojson instances = ojson::array();
        for (const Instance& inst : g.instances) {
            ojson ref = inst.group < s.groups.size() ? ojson(group_names[inst.group]) : ojson(inst.group);
            instances.push_back({{"group", ref}, {"transform", transform_json(inst.transform)}});
        }
        if (!instances.empty()) out["instances"] = instances;
    };
    if (s.groups.size() > 1) {
        ojson groups = ojson::array();
        for (size_t i = 1; i < s.groups.size(); ++i) {
            ojson g;
            g["name"] = group_names[i];
            write_body(s.groups[i], g);
            groups.push_back(g);
        }
        root["groups"] = groups;
    }
    if (!s.groups.empty()) write_body(s.groups[0], root);
    std::string text;
    write_pretty(root, text, 0);
    return text + "\n";
}

Status save_scene_json(const Scene& scene, const std::string& path) {
    std::string text = scene_to_json(scene);
    return write_file_atomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

}  // namespace glint
