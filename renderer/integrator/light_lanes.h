#pragma once
// Next-event estimation's light sample and shadow ray, a register of paths at a time, for scenes whose
// lights are all quads of solid colours (LightSet::all_solid_quads): each lane computes what
// LightSet::sample() does for a quad, the shadow ray NeePath::scatter_at() spawns towards the point and
// the radiance NeePath::add_light() weighs for it, the same operations in the same order
// (-ffp-contract=off), so the same bits. A lane's square roots and divisions, one chain per path when they
// were taken a path at a time, are then one instruction for the register.

#include "geometry/ray_packet.h"
#include "light/lights.h"
#include "math/wide_sampling.h"

#include <bit>

namespace glint {

struct alignas(lane_align) QuadLightLanes {
    static constexpr int W = lane_width;
    // In, per lane: the chosen quad's corner, edges, unit normal and area, the probability of its choice,
    // and the point's two numbers.
    float qx[W], qy[W], qz[W], ux[W], uy[W], uz[W], vx[W], vy[W], vz[W], nx[W], ny[W], nz[W];
    float area[W], choice[W], u0[W], u1[W];
    uint32_t light[W];
    // In, per lane: the light's emitted radiance (a solid colour) and whether both its sides emit (all
    // bits set, else 0); the path's throughput and the surface's colour.
    float emission[3][W], two_sided[W], throughput[3][W], albedo[3][W];
    // Out, per lane: the radiance the light adds where its shadow ray is unblocked.
    float contribution[3][W];
    // Out, per lane: the point on the light, the unit direction to it and its density (LightSample), and
    // the shadow ray's origin, unit direction and end (NeePath::scatter_at).
    float px[W], py[W], pz[W], wx[W], wy[W], wz[W], pdf[W];
    float ox[W], oy[W], oz[W], dx[W], dy[W], dz[W], t_max[W];

    /// Lane `lane` samples the quad light `index`, emitting `le` (from both sides if `both_sides`), with
    /// probability `probability` and numbers `u`, for a path of throughput `beta` at a surface of colour
    /// `colour`.
    void set(int lane, const Light& l, uint32_t index, float probability, Vec2 u, Color le, bool both_sides, Color beta,
             Color colour) {
        for (int c = 0; c < 3; ++c) emission[c][lane] = le[c], throughput[c][lane] = beta[c], albedo[c][lane] = colour[c];
        two_sided[lane] = std::bit_cast<float>(both_sides ? ~0u : 0u);
        qx[lane] = l.q.x, qy[lane] = l.q.y, qz[lane] = l.q.z;
        ux[lane] = l.u.x, uy[lane] = l.u.y, uz[lane] = l.u.z;
        vx[lane] = l.v.x, vy[lane] = l.v.y, vz[lane] = l.v.z;
        nx[lane] = l.n.x, ny[lane] = l.n.y, nz[lane] = l.n.z;
        area[lane] = l.area, choice[lane] = probability, u0[lane] = u.x, u1[lane] = u.y;
        light[lane] = index;
    }

    /// Every lane's sample seen from the shading point in the same lane of `at` (its point, error bound and
    /// normal), its shadow ray and the radiance it adds. Returns in bits the lanes whose sample is valid
    /// (sample() would return true), in `front` those whose direction arrives on the side the light's
    /// normal points to, and in `lit` the valid ones that add radiance (add_light's le not 0: they trace
    /// a shadow ray).
    GLINT_HOT_INLINE int sample_and_spawn(const LambertianLanes& at, int* front, int* lit) {
        using F = LaneF;
        using V = V3<F>;
        using M = typename F::Mask;
        const F a = F::load(u0), b = F::load(u1);
        // s.p = l.q + u.x * l.u + u.y * l.v
        const V p = (V::load(qx, qy, qz) + a * V::load(ux, uy, uz)) + b * V::load(vx, vy, vz);
        const V ref = V::load(at.px, at.py, at.pz);
        const V d = p - ref;
        const F d2 = dot(d, d);
        const F distance = sqrt(d2);
        const V wi{d.x / distance, d.y / distance, d.z / distance};
        const V n = V::load(nx, ny, nz);
        const F cos_light = abs(dot(n, wi));
        const F density = (F::load(choice) * d2) / (cos_light * F::load(area));
        const F zero(0.0f);
        // !(pdf > 0) || !isfinite(pdf) fails: a valid density is above 0 and below infinity (NaN is neither).
        const M valid = (distance > zero) & (cos_light > zero) & (density > zero) &
                        (density < F(std::numeric_limits<float>::infinity()));
        const M front_side = dot(wi, n) < zero;
        *front = front_side.bits();
        p.x.store(px), p.y.store(py), p.z.store(pz);
        wi.x.store(wx), wi.y.store(wy), wi.z.store(wz);
        density.store(pdf);
        // The shadow ray: offset_ray_origin(sp.p, sp.p_error, sp.n, ls.wi), towards ls.p.
        const V origin = offset_ray_origin_wide(ref, V::load(at.ex, at.ey, at.ez), V::load(at.nx, at.ny, at.nz), wi);
        const V to_light = p - origin;
        const F length = sqrt(dot(to_light, to_light));
        origin.x.store(ox), origin.y.store(oy), origin.z.store(oz);
        (to_light.x / length).store(dx), (to_light.y / length).store(dy), (to_light.z / length).store(dz);
        (length * F(1.0f - 1e-4f)).store(t_max);
        // NeePath::add_light for a Lambertian surface: f = albedo * (max(0, dot(n, wi)) / pi), le where f is
        // not 0 and the light emits towards wi, the power heuristic against the scatter's density (that same
        // cos / pi), and throughput * f * le * (weight / pdf), each as the scalar code rounds it.
        const F cos_pi = max_or_second(dot(V::load(at.nx, at.ny, at.nz), wi), zero) * F(inv_pi);
        F f[3], le[3];
        M f_nonzero = M::from_bits(0), le_nonzero = M::from_bits(0);
        for (int c = 0; c < 3; ++c) {
            f[c] = F::load(albedo[c]) * cos_pi;
            f_nonzero = f_nonzero | ~(f[c] == zero);
        }
        const M emits = f_nonzero & (front_side | as_mask(F::load(two_sided)));
        for (int c = 0; c < 3; ++c) {
            le[c] = select(emits, F::load(emission[c]), zero);
            le_nonzero = le_nonzero | ~(le[c] == zero);
        }
        const F a2 = density * density, b2 = cos_pi * cos_pi, sum = a2 + b2;
        const F weight = select(sum > zero, a2 / sum, zero);
        const F scale = weight / density;
        for (int c = 0; c < 3; ++c) (((F::load(throughput[c]) * f[c]) * le[c]) * scale).store(contribution[c]);
        *lit = (valid & le_nonzero).bits();
        return valid.bits();
    }

    /// The shadow rays of the lanes `lanes` (bits) into those lanes of `packet` and `end`.
    GLINT_HOT_INLINE void copy_shadow_rays(int lanes, RayPacket& packet, float* end) const {
        using F = LaneF;
        const typename F::Mask m = F::Mask::from_bits(lanes);
        auto put = [m](float* row, const float* from) { select(m, F::load(from), F::load(row)).store(row); };
        put(packet.ox, ox), put(packet.oy, oy), put(packet.oz, oz);
        put(packet.dx, dx), put(packet.dy, dy), put(packet.dz, dz);
        put(end, t_max);
    }

    /// Lane `lane`'s sample as LightSample (its distance, which next-event estimation does not read, left 0).
    /// The loop reads only the shadow rays, the radiance and the bits; this and shadow() let the tests
    /// compare each step with the scalar code.
    LightSample sample(int lane, bool front_face) const {
        LightSample s;
        s.p = Vec3(px[lane], py[lane], pz[lane]);
        s.n = Vec3(nx[lane], ny[lane], nz[lane]);
        s.uv = Vec2(u0[lane], u1[lane]);
        s.wi = Vec3(wx[lane], wy[lane], wz[lane]);
        s.pdf = pdf[lane];
        s.light = light[lane];
        s.front_face = front_face;
        return s;
    }
    Color contribution_of(int lane) const { return Color(contribution[0][lane], contribution[1][lane], contribution[2][lane]); }
    /// Lane `lane`'s shadow ray at shutter time `time`, and its end.
    Ray shadow(int lane, float time, float* end) const {
        Ray r;
        r.origin = Vec3(ox[lane], oy[lane], oz[lane]);
        r.direction = Vec3(dx[lane], dy[lane], dz[lane]);
        r.time = time;
        *end = t_max[lane];
        return r;
    }
};

}  // namespace glint
