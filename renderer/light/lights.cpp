#include "light/lights.h"

#include "math/sampling.h"
#include "scene/compiled_scene.h"

#include <algorithm>
#include <cmath>

namespace glint {
namespace {

constexpr uint32_t box_bit = 0x80000000u;  // in a primitive's offset: a box, whose six faces follow it

/// Whether a linear map is a rotation (or reflection) times one scale factor, which maps spheres to
/// spheres; the factor then.
bool similarity_scale(const Mat3& m, float* scale) {
    float a = dot(m[0], m[0]), b = dot(m[1], m[1]), c = dot(m[2], m[2]);
    float tolerance = 1e-5f * std::max({a, b, c});
    if (std::fabs(a - b) > tolerance || std::fabs(a - c) > tolerance) return false;
    if (std::fabs(dot(m[0], m[1])) > tolerance || std::fabs(dot(m[0], m[2])) > tolerance ||
        std::fabs(dot(m[1], m[2])) > tolerance)
        return false;
    *scale = std::sqrt(a);
    return true;
}

/// The six faces of a box as the books' quads (corner, u, v), in face order (2 axis + upper side): their
/// (a, b) coordinates are box_face_uv()'s.
void box_faces(const Aabb& b, Vec3 q[6], Vec3 u[6], Vec3 v[6]) {
    Vec3 lo = b.lower, hi = b.upper, e = b.upper - b.lower;
    Vec3 x(e.x, 0, 0), y(0, e.y, 0), z(0, 0, e.z);
    q[0] = lo, u[0] = z, v[0] = y;  // -x: corner min, u = +z, v = +y
    q[1] = Vec3(hi.x, lo.y, hi.z), u[1] = -z, v[1] = y;  // +x
    q[2] = lo, u[2] = x, v[2] = z;  // -y
    q[3] = Vec3(lo.x, hi.y, hi.z), u[3] = x, v[3] = -z;  // +y
    q[4] = Vec3(hi.x, lo.y, lo.z), u[4] = -x, v[4] = y;  // -z
    q[5] = Vec3(lo.x, lo.y, hi.z), u[5] = x, v[5] = y;  // +z
}

float emitted_luminance(const CompiledScene& scene, const Material& m) {
    if (m.texture >= scene.textures.size()) return 0.0f;
    const Texture& t = scene.textures[m.texture];
    // A patterned emission is weighted as white: its choice stays unbiased whatever the weight.
    return t.type == TextureType::solid ? std::max(0.0f, luminance(t.color)) : 1.0f;
}

/// 1 - cos(theta_max) for a cone of half-angle theta_max with sin^2 = s2, without cancellation for small cones.
float one_minus_cos_from_sin2(float s2) { return s2 / (1.0f + std::sqrt(std::max(0.0f, 1.0f - s2))); }

}  // namespace

LightSet LightSet::build(const CompiledScene& scene) {
    LightSet set;
    set.m_prim_offset.resize(scene.blases.size());
    std::vector<uint32_t> per_blas(scene.blases.size(), 0);
    for (size_t b = 0; b < scene.blases.size(); ++b) {
        const Blas& blas = scene.blases[b];
        std::vector<uint32_t>& offsets = set.m_prim_offset[b];
        for (uint32_t p = 0; p < blas.prims.size(); ++p) {
            const Primitive& prim = blas.prims[p];
            bool surface = prim.type == PrimType::sphere || prim.type == PrimType::quad || prim.type == PrimType::box;
            if (!surface || prim.material >= scene.materials.size() ||
                scene.materials[prim.material].type != MaterialType::diffuse_light)
                continue;
            if (offsets.empty()) offsets.assign(blas.prims.size(), none);
            offsets[p] = per_blas[b] | (prim.type == PrimType::box ? box_bit : 0u);
            per_blas[b] += prim.type == PrimType::box ? 6 : 1;
        }
    }
    set.m_instance_first.assign(scene.instances.size(), none);
    set.m_instance_blas.resize(scene.instances.size());
    for (uint32_t i = 0; i < scene.instances.size(); ++i) {
        const InstancePrim& inst = scene.instances[i];
        set.m_instance_blas[i] = inst.blas;
        if (per_blas[inst.blas] == 0) continue;
        set.m_instance_first[i] = static_cast<uint32_t>(set.m_lights.size());
        const Blas& blas = scene.blases[inst.blas];
        const Transform& w = inst.world_from_object;
        auto add_quad = [&](Vec3 q, Vec3 u, Vec3 v, Vec3 n_object, const Material& m, uint32_t material) {
            Light l;
            l.shape = LightShape::quad;
            l.q = w.point(q), l.u = w.vector(u), l.v = w.vector(v);
            l.n = safe_normalize(inst.identity ? n_object : w.normal(n_object));
            l.area = length(cross(l.u, l.v));
            l.two_sided = m.two_sided;
            l.material = material;
            l.instance = i;
            set.m_lights.push_back(l);
        };
        for (uint32_t p = 0; p < blas.prims.size(); ++p) {
            if (set.m_prim_offset[inst.blas].empty() || set.m_prim_offset[inst.blas][p] == none) continue;
            const Primitive& prim = blas.prims[p];
            const Material& m = scene.materials[prim.material];
            if (prim.type == PrimType::quad) {
                const QuadPrim& q = blas.quads[prim.index];
                add_quad(q.q, q.u, q.v, q.normal, m, prim.material);
            } else if (prim.type == PrimType::box) {
                Vec3 q[6], u[6], v[6];
                box_faces(blas.boxes[prim.index], q, u, v);
                for (int f = 0; f < 6; ++f) add_quad(q[f], u[f], v[f], box_face_normal(f), m, prim.material);
            } else {
                const Sphere& s = blas.spheres[prim.index];
                Light l;
                l.shape = LightShape::sphere;
                l.two_sided = m.two_sided;
                l.material = prim.material;
                l.instance = i;
                float scale = 1.0f;
                if (inst.identity || similarity_scale(w.linear, &scale)) {
                    l.center = w.point(s.center);
                    l.motion = w.vector(s.motion);
                    l.radius = s.radius * scale;
                    l.area = 4.0f * pi * l.radius * l.radius;
                }  // else an ellipsoid: area 0, never sampled, found by BSDF sampling alone
                set.m_lights.push_back(l);
            }
        }
    }
    set.m_cdf.resize(set.m_lights.size() + 1, 0.0f);
    for (size_t i = 0; i < set.m_lights.size(); ++i) {
        Light& l = set.m_lights[i];
        float power = emitted_luminance(scene, scene.materials[l.material]) * l.area * (l.two_sided ? 2.0f : 1.0f);
        l.power = std::isfinite(power) && power > 0.0f ? power : 0.0f;
        set.m_cdf[i + 1] = set.m_cdf[i] + l.power;
    }
    set.m_total_power = set.m_cdf.back();
    for (const Light& l : set.m_lights) {
        const Material& m = scene.materials[l.material];
        const bool solid = material_uses_texture(m) && scene.textures[m.texture].type == TextureType::solid;
        set.m_all_solid_quads = set.m_all_solid_quads && l.shape == LightShape::quad && solid;
    }
    return set;
}

uint32_t LightSet::light_of(const Hit& hit) const {
    if (hit.instance >= m_instance_first.size()) return none;  // planes, and no instance at all
    uint32_t first = m_instance_first[hit.instance];
    if (first == none) return none;
    const std::vector<uint32_t>& offsets = m_prim_offset[m_instance_blas[hit.instance]];
    if (hit.prim >= offsets.size() || offsets[hit.prim] == none) return none;
    uint32_t offset = offsets[hit.prim];
    if (offset & box_bit) return first + (offset & ~box_bit) + hit.face;
    return first + offset;
}

bool LightSet::sample(Vec3 ref, float time, float u_choice, Vec2 u, LightSample* out) const {
    uint32_t index = 0;
    float choice = 0.0f;
    if (!choose(u_choice, &index, &choice)) return false;
    const Light& l = m_lights[index];
    LightSample s;
    s.light = index;
    if (l.shape == LightShape::quad) {
        s.p = l.q + u.x * l.u + u.y * l.v;
        s.n = l.n;
        s.uv = u;
        Vec3 d = s.p - ref;
        float d2 = dot(d, d);
        s.distance = std::sqrt(d2);
        if (!(s.distance > 0.0f)) return false;
        s.wi = d / s.distance;
        float cos_light = std::fabs(dot(s.n, s.wi));
        if (!(cos_light > 0.0f)) return false;
        s.pdf = choice * d2 / (cos_light * l.area);
    } else {
        Vec3 c = l.center + time * l.motion;
        Vec3 to_center = c - ref;
        float dc2 = dot(to_center, to_center), r2 = l.radius * l.radius;
        if (dc2 <= r2 * (1.0f + 1e-4f)) {
            // Inside (or on) the sphere: uniformly over its area.
            if (dc2 >= r2 * (1.0f - 1e-4f)) return false;  // on the surface: no well-defined cone
            s.n = sample_uniform_sphere(u);
            s.p = c + l.radius * s.n;
            Vec3 d = s.p - ref;
            float d2 = dot(d, d);
            s.distance = std::sqrt(d2);
            s.wi = d / s.distance;
            float cos_light = std::fabs(dot(s.n, s.wi));
            if (!(cos_light > 0.0f)) return false;
            s.pdf = choice * d2 / (cos_light * l.area);
        } else {
            // Uniformly within the cone of directions that meet the sphere.
            float dc = std::sqrt(dc2);
            Frame frame = Frame::from_normal(to_center / dc);
            float omc_max = one_minus_cos_from_sin2(r2 / dc2);
            float omc = u.x * omc_max;  // 1 - cos(theta)
            float cos_theta = 1.0f - omc, sin2_theta = std::max(0.0f, omc * (2.0f - omc));
            float sin_theta = std::sqrt(sin2_theta);
            Vec2 cs = cos_sin_turn(u.y);
            s.wi = normalize(frame.from_local(Vec3(sin_theta * cs.x, sin_theta * cs.y, cos_theta)));
            // The nearer crossing of the sphere along wi.
            float along = dc * cos_theta, off2 = std::max(0.0f, r2 - dc2 * sin2_theta);
            float t = along - std::sqrt(off2);
            s.n = safe_normalize(ref + t * s.wi - c);
            s.p = c + l.radius * s.n;
            s.distance = length(s.p - ref);
            s.pdf = choice / (2.0f * pi * omc_max);
        }
        s.uv = Vec2(0.0f);
    }
    s.front_face = dot(s.wi, s.n) < 0.0f;
    if (!(s.pdf > 0.0f) || !std::isfinite(s.pdf)) return false;
    *out = s;
    return true;
}

float LightSet::pdf(uint32_t light, Vec3 ref, Vec3 p, Vec3 n, float time) const {
    if (light >= m_lights.size()) return 0.0f;
    const Light& l = m_lights[light];
    if (l.power <= 0.0f) return 0.0f;
    float choice = l.power / m_total_power;
    if (l.shape == LightShape::sphere) {
        Vec3 c = l.center + time * l.motion;
        float dc2 = length_squared(c - ref), r2 = l.radius * l.radius;
        if (dc2 > r2 * (1.0f + 1e-4f)) return choice / (2.0f * pi * one_minus_cos_from_sin2(r2 / dc2));
        if (dc2 >= r2 * (1.0f - 1e-4f)) return 0.0f;
    }
    Vec3 d = p - ref;
    float d2 = dot(d, d);
    float cos_light = std::fabs(dot(n, d)) / std::sqrt(d2);
    if (!(cos_light > 0.0f)) return 0.0f;
    return choice * d2 / (cos_light * l.area);
}

}  // namespace glint
