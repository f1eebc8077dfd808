// Light sampling and next-event estimation: the light set's sampling against its own density (chi-square),
// direct lighting against closed forms by each strategy, the analytic transmittance of shadow rays, the
// Sobol sampler's stratification, and nee against the books' estimator on whole scenes.

#include "chi_square.h"
#include "film/film_compare.h"
#include "geometry/spawn.h"
#include "integrator/path_kernel.h"
#include "integrator/light_lanes.h"
#include "scene/builtin_scenes.h"
#include "test_util.h"

#include <cmath>
#include <cstring>
#include <functional>

namespace glint {
namespace {

using test::compile_ok;
using test::make_ray;

constexpr float albedo = 0.5f, radiance_le = 3.0f;

/// A Lambertian floor (the plane y = 0) under one light.
Scene floor_under(const Shape& light, bool two_sided = true) {
    Scene s;
    s.background = {Background::Kind::solid, Color(0.0f)};
    s.add(PlaneShape{DVec3(0.0), Vec3(0, 1, 0)}, add_lambertian(s, Color(albedo)));
    s.add(light, add_diffuse_light(s, Color(radiance_le), two_sided));
    return s;
}

/// A sphere light of radius r centred at height h, and a square light of side a centred at height h.
Shape sphere_light(double h, float r) { return SphereShape{DVec3(0, h, 0), r, std::nullopt}; }
Shape square_light(double h, float a) {
    return QuadShape{DVec3(-a / 2.0, h, -a / 2.0), Vec3(a, 0, 0), Vec3(0, 0, a)};  // normal -y: faces the floor
}

/// Radiance leaving the floor at the origin, lit by the sphere: albedo Le sin^2(theta_max).
double sphere_closed_form(double h, double r) { return albedo * radiance_le * (r / h) * (r / h); }
/// The same under the square: albedo Le times the form factor of four rectangles with a corner overhead.
double square_closed_form(double h, double a) {
    double x = a / 2.0 / h, y = x;
    double corner = (x / std::sqrt(1 + x * x) * std::atan(y / std::sqrt(1 + x * x)) +
                     y / std::sqrt(1 + y * y) * std::atan(x / std::sqrt(1 + y * y))) /
                    (2.0 * 3.14159265358979323846);
    return albedo * radiance_le * 4.0 * corner;
}

/// The floor's shading point at the origin, as the path loop has it.
ShadingPoint floor_point() {
    ShadingPoint sp;
    sp.p = Vec3(0.0f);
    sp.n = Vec3(0, 1, 0);
    sp.front_face = true;
    return sp;
}

struct Estimate {
    double mean = 0, standard_error = 0;
};
Estimate estimate(int n, const std::function<double(PathSampler&, int)>& sample) {
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
        PathSampler sampler(SamplerKind::random, 7, 0, static_cast<uint64_t>(i));
        double x = sample(sampler, i);
        sum += x;
        sum2 += x * x;
    }
    double mean = sum / n, var = std::max(0.0, sum2 / n - mean * mean);
    return {mean, std::sqrt(var / (n - 1))};
}

enum class Strategy { light, bsdf, mis };

/// One sample of the floor point's outgoing radiance by a strategy, with the scene's own light set,
/// scattering, intersection and transmittance. `pdf_scale` perturbs the light density, for the test
/// that shows a wrong density is caught.
double direct_sample(const CompiledScene& c, Strategy strategy, PathSampler& sampler, float pdf_scale = 1.0f) {
    const ShadingPoint sp = floor_point();
    const Material& floor = c.materials[0];
    Color value(albedo);
    double total = 0.0;
    if (strategy != Strategy::bsdf) {
        float u_choice = sampler.get1d();
        Vec2 u = sampler.get2d();
        LightSample ls;
        if (c.lights.sample(sp.p, 0.0f, u_choice, u, &ls)) {
            float pdf = ls.pdf * pdf_scale;
            Ray shadow = make_ray(offset_ray_origin(sp.p, sp.p_error, sp.n, ls.wi), ls.wi);
            float t = c.transmittance(shadow, ls.distance * (1.0f - 1e-4f));
            const Material& lm = c.materials[c.lights.light(ls.light).material];
            Color le = eval_emission(lm, c.textures[lm.texture].color, ls.front_face);
            double w = strategy == Strategy::mis ? power_heuristic(pdf, scatter_pdf(floor, sp, ls.wi)) : 1.0;
            total += luminance(scatter_value(floor, value, sp, ls.wi) * le) * t * w / pdf;
        }
    }
    if (strategy != Strategy::light) {
        Scatter sc;
        if (sample_scatter(floor, value, Vec3(0, -1, 0), sp, sampler, &sc)) {
            Ray r = make_ray(offset_ray_origin(sp.p, sp.p_error, sp.n, sc.direction), sc.direction);
            Hit hit;
            uint32_t m = 0;
            if (c.intersect(r, 0.0f, infinity, &hit)) {
                ShadingPoint lp = c.shading_point(r, hit, &m);
                const Material& lm = c.materials[m];
                Color le = eval_emission(lm, c.textures[lm.texture].color, lp.front_face);
                double w = 1.0;
                if (strategy == Strategy::mis) {
                    uint32_t light = c.lights.light_of(hit);
                    EXPECT_NE(light, LightSet::none);
                    w = power_heuristic(scatter_pdf(floor, sp, sc.direction),
                                        c.lights.pdf(light, sp.p, lp.p, lp.n, 0.0f) * pdf_scale);
                }
                total += luminance(sc.attenuation * le) * w;
            }
        }
    }
    return total;
}

TEST(DirectLighting, EachStrategyMatchesTheClosedFormUnderASphereAndASquareLight) {
    struct Case {
        const char* name;
        Shape light;
        double expected;
    } cases[] = {{"sphere", sphere_light(3.0, 1.0f), sphere_closed_form(3.0, 1.0)},
                 {"small sphere", sphere_light(10.0, 0.5f), sphere_closed_form(10.0, 0.5)},
                 {"square", square_light(1.0, 2.0f), square_closed_form(1.0, 2.0)},
                 {"small square", square_light(4.0, 0.5f), square_closed_form(4.0, 0.5)}};
    for (const Case& k : cases) {
        CompiledScene c = compile_ok(floor_under(k.light));
        ASSERT_FALSE(c.lights.empty());
        for (Strategy s : {Strategy::light, Strategy::bsdf, Strategy::mis}) {
            Estimate e = estimate(200000, [&](PathSampler& sampler, int) { return direct_sample(c, s, sampler); });
            const char* names[] = {"light sampling", "BSDF sampling", "MIS"};
            EXPECT_NEAR(e.mean, k.expected, 3.0 * e.standard_error) << k.name << ", " << names[int(s)];
            EXPECT_LT(e.standard_error, 0.05 * k.expected) << k.name << ", " << names[int(s)] << ": too few samples to tell";
        }
    }
}

TEST(DirectLighting, TheCheckFailsWhenTheLightDensityIsWrong) {
    // 10% off in the light's density: every strategy that uses it drifts outside three standard errors.
    for (Shape light : {sphere_light(3.0, 1.0f), square_light(1.0, 2.0f)}) {
        CompiledScene c = compile_ok(floor_under(light));
        double expected = std::holds_alternative<SphereShape>(light) ? sphere_closed_form(3.0, 1.0) : square_closed_form(1.0, 2.0);
        for (Strategy s : {Strategy::light, Strategy::mis}) {
            Estimate e = estimate(200000, [&](PathSampler& sampler, int) { return direct_sample(c, s, sampler, 1.1f); });
            EXPECT_GT(std::fabs(e.mean - expected), 3.0 * e.standard_error) << "a wrong density went unnoticed";
        }
    }
}

/// Directions within the cone of half-angle acos(cos_max) about `axis` as grid coordinates:
/// u = (1 - cos theta) / (1 - cos_max), v = phi / 2 pi; u < 0 outside the cone.
struct ConeGrid {
    Frame frame;
    float cos_max;
    std::pair<double, double> cell_of(Vec3 d) const {
        Vec3 l = frame.to_local(d);
        double u = (1.0 - l.z) / (1.0 - cos_max);
        if (u >= 1.0) return {-1.0, 0.0};
        double phi = std::atan2(l.y, l.x);
        if (phi < 0) phi += 2.0 * 3.14159265358979323846;
        return {u, phi / (2.0 * 3.14159265358979323846)};
    }
    Vec3 direction(double u, double v) const {
        double cos_t = 1.0 - u * (1.0 - cos_max), sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
        double phi = v * 2.0 * 3.14159265358979323846;
        return normalize(frame.from_local(Vec3(float(sin_t * std::cos(phi)), float(sin_t * std::sin(phi)), float(cos_t))));
    }
    /// Integral of density(direction) over cell (i, j) of an nu x nv grid, by a sub x sub midpoint rule.
    double mass(const std::function<double(Vec3)>& density, int i, int j, int nu, int nv, int sub = 40) const {
        double du = 1.0 / nu / sub, dv = 1.0 / nv / sub, sum = 0;
        for (int a = 0; a < sub; ++a)
            for (int b = 0; b < sub; ++b) sum += density(direction(i * 1.0 / nu + (a + 0.5) * du, j * 1.0 / nv + (b + 0.5) * dv));
        return sum * du * dv * (1.0 - cos_max) * 2.0 * 3.14159265358979323846;
    }
};

/// The light density the light set gives the light a ray from `ref` along `d` meets first (0 for nothing).
double light_density(const CompiledScene& c, Vec3 ref, Vec3 d) {
    Ray r = make_ray(ref, d);
    Hit hit;
    if (!c.intersect(r, 0.0f, infinity, &hit)) return 0.0;
    uint32_t light = c.lights.light_of(hit), m;
    if (light == LightSet::none) return 0.0;
    ShadingPoint sp = c.shading_point(r, hit, &m);
    return c.lights.pdf(light, ref, sp.p, sp.n, 0.0f);
}

void expect_light_sampling_matches_density(const Scene& scene, Vec3 ref, ConeGrid grid, const char* what) {
    CompiledScene c = compile_ok(scene);
    constexpr int nu = 16, nv = 32, samples = 200000;
    Rng rng(3, 4);
    auto sample = [&]() -> std::pair<double, double> {
        LightSample ls;
        if (!c.lights.sample(ref, 0.0f, rng.next_float(), Vec2(rng.next_float(), rng.next_float()), &ls)) return {-1.0, 0.0};
        return grid.cell_of(ls.wi);
    };
    auto mass = [&](int i, int j) { return grid.mass([&](Vec3 d) { return light_density(c, ref, d); }, i, j, nu, nv); };
    test::ChiSquare chi = test::chi_square_grid(sample, mass, nu, nv, samples);
    EXPECT_LT(chi.statistic, test::chi_square_critical(chi.dof)) << what << ": dof " << chi.dof;
}

TEST(LightSampling, QuadByAreaMatchesItsDensityChiSquare) {
    // A 2 x 2 square 0.5 above the point: it fills most of the hemisphere, so the Jacobian matters.
    Scene s = floor_under(square_light(0.5, 2.0f));
    Vec3 ref(0.3f, 0.0f, -0.2f);
    float cos_max = 1.0f;
    for (Vec3 corner : {Vec3(-1, 0.5f, -1), Vec3(1, 0.5f, -1), Vec3(-1, 0.5f, 1), Vec3(1, 0.5f, 1)})
        cos_max = std::min(cos_max, normalize(corner - ref).y);
    expect_light_sampling_matches_density(s, ref, {Frame::from_normal(Vec3(0, 1, 0)), cos_max - 1e-3f}, "quad");
}

TEST(LightSampling, SphereByVisibleConeMatchesItsDensityChiSquare) {
    Vec3 ref(0.0f);
    for (double h : {1.5, 6.0}) {
        Scene s = floor_under(sphere_light(h, 1.0f));
        float cos_max = static_cast<float>(std::sqrt(1.0 - 1.0 / (h * h)));
        expect_light_sampling_matches_density(s, ref, {Frame::from_normal(Vec3(0, 1, 0)), cos_max}, "sphere");
    }
}

TEST(LightSampling, TheMixtureOfLightAndBsdfSamplingMatchesItsDensityChiSquare) {
    // One-sample MIS: half the directions from the light, half from the Lambertian BSDF; their mixture
    // density is what the balance of the two weights rests on.
    CompiledScene c = compile_ok(floor_under(sphere_light(2.0, 1.0f)));
    const ShadingPoint sp = floor_point();
    const Material& floor = c.materials[0];
    ConeGrid grid{Frame::from_normal(Vec3(0, 1, 0)), 0.0f};  // the hemisphere
    Rng rng(5, 6);
    auto sample = [&]() -> std::pair<double, double> {
        if (rng.next_float() < 0.5f) {
            LightSample ls;
            if (!c.lights.sample(sp.p, 0.0f, rng.next_float(), Vec2(rng.next_float(), rng.next_float()), &ls)) return {-1.0, 0.0};
            return grid.cell_of(ls.wi);
        }
        Scatter sc;
        if (!sample_scatter(floor, Color(albedo), Vec3(0, -1, 0), sp, rng, &sc)) return {-1.0, 0.0};
        return grid.cell_of(sc.direction);
    };
    auto mass = [&](int i, int j) {
        return grid.mass([&](Vec3 d) { return 0.5 * light_density(c, Vec3(0.0f), d) + 0.5 * scatter_pdf(floor, sp, d); }, i, j, 16, 32);
    };
    test::ChiSquare chi = test::chi_square_grid(sample, mass, 16, 32, 200000);
    EXPECT_LT(chi.statistic, test::chi_square_critical(chi.dof)) << "dof " << chi.dof;
}

TEST(LightSampling, OneSidedLightsEmitOnlyTowardsTheirNormal) {
    Scene s = floor_under(square_light(1.0, 2.0f), false);  // facing the floor
    CompiledScene c = compile_ok(s);
    LightSample below, above;
    ASSERT_TRUE(c.lights.sample(Vec3(0.0f), 0.0f, 0.5f, Vec2(0.5f), &below));
    ASSERT_TRUE(c.lights.sample(Vec3(0, 2, 0), 0.0f, 0.5f, Vec2(0.5f), &above));
    EXPECT_TRUE(below.front_face);
    EXPECT_FALSE(above.front_face);
    const Material& m = c.materials[c.lights.light(0).material];
    EXPECT_EQ(eval_emission(m, Color(1.0f), above.front_face), Color(0.0f));
}

TEST(LightSampling, PowerChoosesLightsAndPlanesAreNotSampled) {
    Scene s;
    s.add(PlaneShape{DVec3(0, 10, 0), Vec3(0, -1, 0)}, add_diffuse_light(s, Color(1.0f)));
    s.add(SphereShape{DVec3(0, 3, 0), 1.0f, std::nullopt}, add_diffuse_light(s, Color(1.0f)));  // area 4 pi
    s.add(QuadShape{DVec3(5, 3, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)}, add_diffuse_light(s, Color(4.0f), false));  // 1 x 4 x 1
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.lights.size(), 2u);
    float sphere_power = 4.0f * pi * 2.0f, quad_power = 4.0f;
    EXPECT_NEAR(c.lights.probability(0), sphere_power / (sphere_power + quad_power), 1e-5);
    Hit plane;
    plane.instance = plane_hit;
    EXPECT_EQ(c.lights.light_of(plane), LightSet::none);
}

TEST(LightSampling, TransformedLightsAreWhereTheirInstanceIs) {
    // A box light rotated and moved: its six faces are lights where the box is drawn.
    Scene s;
    uint32_t light = add_diffuse_light(s, Color(1.0f));
    uint32_t g = s.add_group("lamp");
    s.groups[g].objects.push_back({BoxShape{DVec3(0), DVec3(1, 2, 1)}, light});
    s.groups[0].instances.push_back(
        {g, {{TransformStep::Kind::rotate, DVec3(0, 1, 0), 30.0}, {TransformStep::Kind::translate, DVec3(5, 0, 0), 0.0}}});
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.lights.size(), 6u);
    Rng rng(1, 1);
    for (int i = 0; i < 200; ++i) {
        LightSample ls;
        Vec3 ref(-3.0f, 1.0f, 0.5f);
        ASSERT_TRUE(c.lights.sample(ref, 0.0f, rng.next_float(), Vec2(rng.next_float(), rng.next_float()), &ls));
        // A ray towards the sampled point meets the box there or, for a face turned away, before it.
        Hit hit;
        ASSERT_TRUE(c.intersect(make_ray(ref, ls.wi), 0.0f, infinity, &hit));
        EXPECT_LE(hit.t, ls.distance * (1.0f + 1e-4f));
        if (ls.front_face) {
            EXPECT_NEAR(hit.t, ls.distance, 1e-3f * ls.distance);
            EXPECT_EQ(c.lights.light_of(hit), ls.light);
        }
    }
}

// QuadLightLanes samples quad lights, spawns their shadow rays and weighs what they add a register at a
// time as LightSet::sample() and NeePath::scatter_at() do a path at a time, bit for bit: the same validity
// (including a point on the light's plane, where the cosine is 0, and one on its corner, at distance 0),
// point, direction, density and side, the same shadow ray, and the same radiance where scatter_at() would
// trace one (a black surface, or a light seen from behind its one emitting side, adds none). Lights of a
// rotated two-sided box and a one-sided quad, chosen by power.
TEST(LightSampling, QuadLightLanesSampleSpawnAndWeighAsTheScalarCode) {
    Scene s;
    uint32_t g = s.add_group("lamp");
    s.groups[g].objects.push_back({BoxShape{DVec3(0), DVec3(1, 2, 1)}, add_diffuse_light(s, Color(1.0f))});
    s.groups[0].instances.push_back(
        {g, {{TransformStep::Kind::rotate, DVec3(0, 1, 0), 30.0}, {TransformStep::Kind::translate, DVec3(5, 0, 0), 0.0}}});
    s.add(QuadShape{DVec3(-2, 3, -1), Vec3(0.5, 0, 0), Vec3(0, 0.25, 2)}, add_diffuse_light(s, Color(9.0f), false));
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.lights.size(), 7u);
    ASSERT_TRUE(c.lights.all_solid_quads());
    Rng rng(5, 3);
    int invalid = 0, fronts = 0, lit_count = 0, unlit_valid = 0;
    Material surface{MaterialType::lambertian};
    constexpr int total_lanes = 400 * lane_width;
    for (int round = 0; round < 400; ++round) {
        QuadLightLanes lanes{};
        LambertianLanes at{};
        Vec3 ref[lane_width], n[lane_width], e[lane_width];
        Color colour[lane_width], beta[lane_width];
        float u_choice[lane_width];
        Vec2 u[lane_width];
        for (int lane = 0; lane < lane_width; ++lane) {
            u_choice[lane] = rng.next_float();
            u[lane] = Vec2(rng.next_float(), rng.next_float());
            ref[lane] = Vec3(rng.next_float() * 12.0f - 6.0f, rng.next_float() * 6.0f - 1.0f, rng.next_float() * 6.0f - 3.0f);
            n[lane] = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            e[lane] = round % 3 == 0 ? Vec3(0.0f) : Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 1e-5f;
            uint32_t index = 0;
            float probability = 0.0f;
            ASSERT_TRUE(c.lights.choose(u_choice[lane], &index, &probability));
            const Light& l = c.lights.light(index);
            const int kind = (round * lane_width + lane) % 7;
            if (kind == 1) ref[lane] = l.q + 0.25f * l.u + 2.0f * l.v;  // on the light's plane (or nearly)
            if (kind == 2) ref[lane] = l.q, u[lane] = Vec2(0.0f);  // on the point sampled
            colour[lane] = kind == 3 ? Color(0.0f) : Color(rng.next_float(), rng.next_float(), 0.0f);
            beta[lane] = Color(rng.next_float(), 2.0f * rng.next_float(), 0.5f);
            const Material& lm = c.materials[l.material];
            lanes.set(lane, l, index, probability, u[lane], c.textures[lm.texture].color, lm.two_sided, beta[lane], colour[lane]);
            at.set(lane, n[lane], ref[lane], e[lane], Vec2(0.0f));
        }
        int front = 0, lit = 0;
        const int valid = lanes.sample_and_spawn(at, &front, &lit);
        for (int lane = 0; lane < lane_width; ++lane) {
            LightSample expected;
            const bool ok = c.lights.sample(ref[lane], 0.0f, u_choice[lane], u[lane], &expected);
            ASSERT_EQ(ok, ((valid >> lane) & 1) != 0) << "round " << round << " lane " << lane;
            invalid += !ok;
            if (!ok) continue;
            const LightSample got = lanes.sample(lane, (front >> lane) & 1);
            EXPECT_EQ(got.light, expected.light);
            EXPECT_EQ(got.front_face, expected.front_face);
            fronts += got.front_face;
            ASSERT_EQ(std::memcmp(&got.p, &expected.p, sizeof got.p), 0) << "round " << round << " lane " << lane;
            ASSERT_EQ(std::memcmp(&got.wi, &expected.wi, sizeof got.wi), 0) << "round " << round << " lane " << lane;
            ASSERT_EQ(std::memcmp(&got.pdf, &expected.pdf, sizeof got.pdf), 0) << "round " << round << " lane " << lane;
            EXPECT_EQ(got.uv, expected.uv);
            // The shadow ray as scatter_at() spawns it.
            Vec3 origin = offset_ray_origin(ref[lane], e[lane], n[lane], expected.wi);
            Vec3 to_light = expected.p - origin;
            float distance = length(to_light);
            Vec3 direction = to_light / distance;
            float end = 0.0f;
            Ray shadow = lanes.shadow(lane, 0.25f, &end);
            ASSERT_EQ(std::memcmp(&shadow.origin, &origin, sizeof origin), 0) << "round " << round << " lane " << lane;
            ASSERT_EQ(std::memcmp(&shadow.direction, &direction, sizeof direction), 0) << "round " << round << " lane " << lane;
            EXPECT_EQ(std::bit_cast<uint32_t>(end), std::bit_cast<uint32_t>(distance * (1.0f - 1e-4f)));
            EXPECT_EQ(shadow.time, 0.25f);
            // What scatter_at() adds through that ray, and whether it traces it at all.
            ShadingPoint sp;
            sp.p = ref[lane], sp.p_error = e[lane], sp.n = n[lane];
            const Material& lm = c.materials[c.lights.light(expected.light).material];
            Color f = scatter_value(surface, colour[lane], sp, expected.wi);
            Color le = f != Color(0.0f) ? eval_emission(lm, c.textures[lm.texture].color, expected.front_face) : Color(0.0f);
            const bool traced = le != Color(0.0f);
            ASSERT_EQ(traced, ((lit >> lane) & 1) != 0) << "round " << round << " lane " << lane;
            lit_count += traced;
            unlit_valid += !traced;
            if (!traced) continue;
            float weight = power_heuristic(expected.pdf, scatter_pdf(surface, sp, expected.wi));
            Color want = beta[lane] * f * le * (weight / expected.pdf), got_c = lanes.contribution_of(lane);
            ASSERT_EQ(std::memcmp(&want, &got_c, sizeof want), 0) << "round " << round << " lane " << lane;
        }
        EXPECT_EQ(lit & ~valid, 0);
    }
    EXPECT_GT(lit_count, total_lanes / 10);
    EXPECT_GT(unlit_valid, total_lanes / 10);  // black surfaces, lights from behind, points below the surface
    const int total = total_lanes;
    EXPECT_GT(invalid, total / 20);  // the plane's and the corner's cases were met
    EXPECT_LT(invalid, total / 2);
    EXPECT_GT(fronts, total / 10);
    EXPECT_LT(fronts, total - invalid);  // both sides
}

TEST(Transmittance, ShadowRaysTakeTheAnalyticTransmittanceOfMediaAndStopAtSurfaces) {
    Scene s;
    s.add(BoxShape{DVec3(0, -1, -1), DVec3(2, 1, 1)}, add_isotropic(s, Color(1.0f)), 0.5f);
    s.add(SphereShape{DVec3(5, 0, 0), 1.0f, std::nullopt}, add_isotropic(s, Color(1.0f)), 0.25f);
    s.add(QuadShape{DVec3(8, -1, -1), Vec3(0, 2, 0), Vec3(0, 0, 2)}, add_lambertian(s, Color(0.5f)));
    CompiledScene c = compile_ok(s);
    Ray r = make_ray(Vec3(-1, 0, 0), Vec3(1, 0, 0));
    EXPECT_NEAR(c.transmittance(r, 1.5f), std::exp(-0.5 * 0.5), 1e-5);  // half of the box
    EXPECT_NEAR(c.transmittance(r, 7.0f), std::exp(-0.5 * 2.0 - 0.25 * 2.0), 1e-5);  // box and sphere
    EXPECT_EQ(c.transmittance(r, 10.0f), 0.0f);  // the quad
    // A ray starting inside a medium, and a direction that is not unit: lengths are in world units.
    EXPECT_NEAR(c.transmittance(make_ray(Vec3(1, 0, 0), Vec3(0, 0, 2)), 10.0f), std::exp(-0.5 * 1.0), 1e-5);
}

TEST(Sobol, EveryPrefixOfTwoToTheKSamplesIsANet) {
    // The first 2^k samples of a dimension put exactly one point in every elementary interval of area
    // 2^-k (every 2^a x 2^(k-a) grid), for any pixel and dimension: the (0, k, 2)-net property.
    for (uint64_t pixel : {0ull, 17ull, 123456ull})
        for (uint32_t d : {0u, 1u, 7u, 30u}) {
            for (int k = 0; k <= 8; ++k) {
                int n = 1 << k;
                std::vector<Vec2> pts;
                for (int i = 0; i < n; ++i) pts.push_back(SobolPixel(11, pixel, static_cast<uint32_t>(i)).get2d(d));
                for (int a = 0; a <= k; ++a) {
                    int nx = 1 << a, ny = 1 << (k - a);
                    std::vector<int> count(static_cast<size_t>(n), 0);
                    for (Vec2 p : pts) ++count[static_cast<size_t>(int(p.x * nx) * ny + int(p.y * ny))];
                    EXPECT_EQ(*std::max_element(count.begin(), count.end()), 1)
                        << "pixel " << pixel << " dimension " << d << ", " << n << " samples, grid " << nx << "x" << ny;
                }
            }
        }
}

TEST(Sobol, DimensionsAndPixelsAreDecorrelated) {
    // Pairs of dimensions, and the same dimension in two pixels, look independent: correlation near 0.
    constexpr int n = 4096;
    auto correlation = [&](auto a, auto b) {
        double sa = 0, sb = 0, sab = 0, saa = 0, sbb = 0;
        for (int i = 0; i < n; ++i) {
            double x = a(i), y = b(i);
            sa += x, sb += y, sab += x * y, saa += x * x, sbb += y * y;
        }
        double cov = sab / n - sa / n * sb / n;
        return cov / std::sqrt((saa / n - sa / n * sa / n) * (sbb / n - sb / n * sb / n));
    };
    auto at = [](uint64_t pixel, uint32_t d) { return [=](int i) { return SobolPixel(3, pixel, uint32_t(i)).get1d(d); }; };
    auto at_y = [](uint64_t pixel, uint32_t d) { return [=](int i) { return SobolPixel(3, pixel, uint32_t(i)).get2d(d).y; }; };
    EXPECT_LT(std::fabs(correlation(at(5, 0), at(5, 1))), 0.06);
    EXPECT_LT(std::fabs(correlation(at(5, 3), at(5, 8))), 0.06);
    EXPECT_LT(std::fabs(correlation(at(5, 2), at(6, 2))), 0.06);
    EXPECT_LT(std::fabs(correlation(at(5, 2), at_y(5, 2))), 0.06);
    // ... and every number lies in [0, 1).
    for (int i = 0; i < n; ++i) {
        Vec2 p = SobolPixel(3, 9, uint32_t(i)).get2d(4);
        ASSERT_TRUE(p.x >= 0.0f && p.x < 1.0f && p.y >= 0.0f && p.y < 1.0f);
    }
}

/// A render of a built-in scene at a small size and a given depth, by an estimator and a sampler.
RenderState render_builtin(const std::string& name, int size, int spp, Integrator integrator, SamplerKind sampler, uint64_t seed,
                           int depth = 8) {
    Scene s = *make_builtin_scene(name);
    CompiledScene c = compile_ok(s);
    RenderSettings settings;
    settings.width = settings.height = size;
    settings.samples_per_pixel = spp;
    settings.max_depth = depth;
    settings.seed = seed;
    settings.integrator = integrator;
    settings.sampler = sampler;
    RenderState state = make_render_state(settings);
    ThreadPool pool(2);
    EXPECT_TRUE(render_pass(pool, c, make_camera(s.camera, size, size, c.render_origin), settings, state, spp));
    return state;
}

TEST(NextEventEstimation, ConvergesToTheBooksEstimatorsImageOnTheLitScenes) {
    // The same paths estimated two ways: over the image and per 4x4 block, the difference within the
    // threshold that the largest of the z scores stays under with probability 1 - 1e-3 when nothing
    // differs. Depth 4 keeps Russian roulette in play (from the fourth segment) and the books' estimator
    // cheap enough for the samples that make the test sharp: it notices the MIS weight of lights found by
    // BSDF sampling off by 10%.
    for (const char* name : {"cornell-box", "cornell-smoke", "cornell-glass"}) {
        RenderState books = render_builtin(name, 16, 4096, Integrator::books, SamplerKind::random, 1, 4);
        for (SamplerKind sampler : {SamplerKind::random, SamplerKind::sobol}) {
            RenderState nee = render_builtin(name, 16, 512, Integrator::nee, sampler, 2, 4);
            FilmComparison cmp = compare_films(books.film, nee.film, 4);
            double threshold = max_of_normals_threshold(cmp.blocks, 1e-3);
            EXPECT_LT(std::fabs(cmp.mean_z), normal_two_sided_quantile(1e-3)) << name << ", " << sampler_names[int(sampler)];
            EXPECT_LT(std::fabs(cmp.worst_block_z), threshold)
                << name << ", " << sampler_names[int(sampler)] << ": block at " << cmp.worst_block_x << "," << cmp.worst_block_y
                << " differs by " << cmp.worst_block_relative * 100 << "%";
            EXPECT_EQ(nee.self_hits, 0u) << name;
        }
    }
}

TEST(NextEventEstimation, RussianRouletteKeepsTheMeanOfLongPaths) {
    // The nee path loop with Russian roulette after three segments and without it, on camera paths of
    // cornell-box at depth 50 (brightened walls, so that long paths carry much of the light; the lamp
    // one-sided): the means agree
    // within 4 standard errors (a survival weight of 1 / sqrt(p) for 1 / p is 24 standard errors off).
    Scene s = *make_builtin_scene("cornell-box");
    for (MaterialDesc& m : s.materials) {
        if (m.params.type == MaterialType::lambertian) s.textures[m.params.texture].params.color *= 1.3f;
        m.params.two_sided = false;  // no light into the gap above the lamp, whose rare paths are fireflies
    }
    CompiledScene c = compile_ok(s);
    Camera cam = make_camera(s.camera, 32, 32, c.render_origin);
    auto mean_of = [&](int roulette_after, uint64_t seed) {
        double sum = 0, sum2 = 0;
        constexpr int n = 200000;
        for (int i = 0; i < n; ++i) {
            PathSampler sampler(SamplerKind::random, seed, static_cast<uint64_t>(i % 1024), static_cast<uint64_t>(i / 1024));
            // The lower half of the picture: the lamp itself, seen directly, would only add noise.
            Vec2 film = Vec2(float(i % 32), float(16 + (i / 32) % 16)) + sampler.get2d();
            Ray ray = generate_ray(cam, film, sampler.get2d(), 0.0f);
            auto intersect = [&](const Ray& r, Hit* hit) { return c.intersect(r, 0.0f, infinity, hit); };
            Color l = trace_path_nee_with<kernel_feature::all>(c, intersect, ray, 50, sampler, nullptr, roulette_after);
            double x = luminance(l);
            sum += x, sum2 += x * x;
        }
        double mean = sum / n;
        return std::pair{mean, std::sqrt((sum2 / n - mean * mean) / (n - 1))};
    };
    auto [with, se_with] = mean_of(3, 1);
    auto [without, se_without] = mean_of(1 << 20, 2);
    double se = std::hypot(se_with, se_without);
    EXPECT_LT(std::fabs(with - without), 4.0 * se) << with << " against " << without << " (se " << se << ")";
    EXPECT_LT(se, 0.01 * without) << "too few samples to tell";
}

TEST(NextEventEstimation, IsLessNoisyThanTheBooksEstimatorAtEqualSamples) {
    RenderState books = render_builtin("cornell-box", 24, 64, Integrator::books, SamplerKind::random, 1);
    RenderState nee = render_builtin("cornell-box", 24, 64, Integrator::nee, SamplerKind::random, 1);
    EXPECT_LT(nee.film.mean_relative_error() * 2.0, books.film.mean_relative_error());
}

TEST(NextEventEstimation, RendersTheSameForAnyThreadCountAndPassSplitWithBothSamplers) {
    Scene s = *make_builtin_scene("cornell-smoke");
    CompiledScene c = compile_ok(s);
    for (SamplerKind sampler : {SamplerKind::random, SamplerKind::sobol}) {
        RenderSettings settings;
        settings.width = settings.height = 20;
        settings.max_depth = 8;
        settings.sampler = sampler;
        Camera cam = make_camera(s.camera, 20, 20, c.render_origin);
        RenderState one = make_render_state(settings), split = make_render_state(settings);
        ThreadPool pool1(1), pool2(2);
        ASSERT_TRUE(render_pass(pool1, c, cam, settings, one, 8));
        ASSERT_TRUE(render_pass(pool2, c, cam, settings, split, 3));
        ASSERT_TRUE(render_pass(pool2, c, cam, settings, split, 5));
        EXPECT_EQ(one.film.linear_rgb(), split.film.linear_rgb()) << sampler_names[int(sampler)];
    }
}

}  // namespace
}  // namespace glint

namespace glint {
namespace {

TEST(AdaptiveSampling, StopsQuietPixelsButNotTheNeighboursOfANoisyOne) {
    RenderSettings settings;
    settings.width = 8;
    settings.height = 6;
    RenderState state = make_render_state(settings);
    Rng rng(1, 2);
    for (int s = 0; s < 16; ++s)
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 8; ++x) state.film.add_sample(x, y, x == 5 && y == 2 ? Color(rng.next_float() * 10.0f) : Color(0.5f));
    state.samples = 16;
    EXPECT_EQ(update_converged(state, 0.05f), 9u);  // the noisy pixel and its eight neighbours
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x)
            EXPECT_EQ(state.converged[static_cast<size_t>(y) * 8 + x], std::abs(x - 5) <= 1 && std::abs(y - 2) <= 1 ? 0 : 1) << x << "," << y;
    // Below the minimum of samples nothing stops; reset forgets it all.
    RenderState early = make_render_state(settings);
    early.samples = 8;
    EXPECT_EQ(update_converged(early, 0.05f), 48u);
    reset(state);
    EXPECT_TRUE(state.converged.empty());
    EXPECT_EQ(state.converged_count, 0u);
}

TEST(AdaptiveSampling, ConvergedPixelsTakeNoMoreSamplesAndTheImageIsTheSameForAnyThreadCount) {
    Scene s = *make_builtin_scene("cornell-box");
    CompiledScene c = compile_ok(s);
    RenderSettings settings;
    settings.width = settings.height = 24;
    settings.max_depth = 8;
    settings.noise_threshold = 0.2f;
    Camera cam = make_camera(s.camera, 24, 24, c.render_origin);
    auto render = [&](int threads) {
        ThreadPool pool(threads);
        RenderState state = make_render_state(settings);
        for (int count : {16, 16, 32, 64}) {
            EXPECT_TRUE(render_pass(pool, c, cam, settings, state, count));
            update_converged(state, settings.noise_threshold);
        }
        return state;
    };
    RenderState one = render(1), two = render(2);
    EXPECT_EQ(one.film.linear_rgb(), two.film.linear_rgb());
    EXPECT_EQ(one.converged, two.converged);
    ASSERT_GT(one.converged_count, 0u);
    ASSERT_LT(one.converged_count, 24u * 24u);
    size_t stopped_early = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x) {
            const PixelAccum& p = one.film.pixel(x, y);
            if (one.converged[static_cast<size_t>(y) * 24 + x]) {
                EXPECT_LT(relative_error(p), settings.noise_threshold) << x << "," << y;
                stopped_early += p.count < 128;
            } else {
                EXPECT_EQ(p.count + p.dropped, 128u) << x << "," << y;
            }
        }
    EXPECT_GT(stopped_early, 0u);
}

}  // namespace
}  // namespace glint

namespace glint {
namespace {
TEST(Sobol, TheByteTableGivesTheSecondDimensionsDirectionNumbers) {
    Rng rng(9, 9);
    for (int i = 0; i < 10000; ++i) {
        uint32_t index = i < 5000 ? static_cast<uint32_t>(i) : rng.next_u32();
        ASSERT_EQ(sobol_dimension1(index), sobol_dimension1_bitwise(index)) << index;
    }
    // The first points in index order (not Gray-code order): 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8.
    const double expected[] = {0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875};
    for (uint32_t i = 0; i < 8; ++i) EXPECT_EQ(sobol_dimension1(i) * 0x1p-32, expected[i]) << i;
}
}  // namespace
}  // namespace glint
