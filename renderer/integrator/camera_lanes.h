#pragma once
// The camera rays of a stream's pixel samples, a register of samples at a time. Each lane computes what
// PathSampler's constructor and camera_ray() compute for one sample with the independent sampler: the
// generator's seeding (mix64, PCG32's first steps), its five draws (film, lens, time), the lens warp, the
// target on the focus plane and the normalisation, the same operations in the same order
// (-ffp-contract=off), so the same bits. The generator's 64-bit words are GCC vector-extension lanes
// (AVX-512DQ multiplies them in one instruction; AVX2 and SSE2 builds get the compiler's sequence), the
// floats are WideF registers. The low-discrepancy sampler's rays are made one at a time, as before.

#include "integrator/path_tracer.h"
#include "math/wide_sampling.h"

#include <algorithm>
#include <type_traits>

namespace glint {

/// simd_width lanes of 64-bit and of 32-bit words, for the generator's arithmetic.
using U64Lanes = uint64_t __attribute__((vector_size(8 * simd_width)));
using U32Lanes = uint32_t __attribute__((vector_size(4 * simd_width)));
using I32Lanes = int32_t __attribute__((vector_size(4 * simd_width)));
using FloatLanes = float __attribute__((vector_size(4 * simd_width)));

// The lanes go by reference: a 64-byte vector passed or returned by value has an ABI that changes with
// AVX-512 (GCC's -Wpsabi), and everything here is inlined anyway.

/// mix64() per lane, in place.
GLINT_HOT_INLINE void mix64_lanes(U64Lanes& x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    x ^= x >> 31;
}

/// Per lane, unit_float() of PCG32's output for the state `old` (Rng::next_u32 before its step).
GLINT_HOT_INLINE WideF pcg_unit_float_lanes(const U64Lanes& old) {
    U32Lanes xorshifted = __builtin_convertvector(((old >> 18) ^ old) >> 27, U32Lanes);
    U32Lanes rot = __builtin_convertvector(old >> 59, U32Lanes);
    U32Lanes bits = (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    // Below 2^24 after the shift: the signed conversion is exact, as the scalar unsigned one is.
    FloatLanes f = __builtin_convertvector(reinterpret_cast<I32Lanes>(bits >> 8u), FloatLanes) * 0x1p-24f;
    return WideF(f);
}

/// generate_ray() per lane, for film positions (fx, fy), lens samples (lx, ly) and time samples t: the
/// rays of the first `count` lanes into out[].
GLINT_HOT_INLINE void generate_rays_wide(const Camera& cam, WideF fx, WideF fy, WideF lx, WideF ly, WideF t, int count, Ray* out) {
    using F = WideF;
    using V = V3<F>;
    V origin = V::broadcast(cam.origin.x, cam.origin.y, cam.origin.z);
    if (cam.defocus_u != Vec3(0.0f) || cam.defocus_v != Vec3(0.0f)) {
        // sample_uniform_disk
        F ox = F(2.0f) * lx - F(1.0f), oy = F(2.0f) * ly - F(1.0f);
        typename F::Mask centre = (ox == F(0.0f)) & (oy == F(0.0f));
        typename F::Mask x_major = abs(ox) > abs(oy);
        F r = select(x_major, ox, oy), other = select(x_major, oy, ox);
        F c, sn;
        cos_sin_small_wide(F(pi / 4.0f) * (other / r), c, sn);
        F dx = select(centre, F(0.0f), r * select(x_major, c, sn));
        F dy = select(centre, F(0.0f), r * select(x_major, sn, c));
        origin.x = origin.x + (dx * F(cam.defocus_u.x) + dy * F(cam.defocus_v.x));
        origin.y = origin.y + (dx * F(cam.defocus_u.y) + dy * F(cam.defocus_v.y));
        origin.z = origin.z + (dx * F(cam.defocus_u.z) + dy * F(cam.defocus_v.z));
    }
    V target{(F(cam.pixel_origin.x) + fx * F(cam.pixel_du.x)) + fy * F(cam.pixel_dv.x),
             (F(cam.pixel_origin.y) + fx * F(cam.pixel_du.y)) + fy * F(cam.pixel_dv.y),
             (F(cam.pixel_origin.z) + fx * F(cam.pixel_du.z)) + fy * F(cam.pixel_dv.z)};
    V v = target - origin;
    F inv = F(1.0f) / sqrt(dot(v, v));  // glm::normalize: v * inversesqrt(dot(v, v))
    V d = inv * v;
    F time = F(cam.shutter_open) + t * F(cam.shutter_close - cam.shutter_open);
    alignas(32) float o[3][simd_width], dir[3][simd_width], tm[simd_width];
    origin.x.store(o[0]), origin.y.store(o[1]), origin.z.store(o[2]);
    d.x.store(dir[0]), d.y.store(dir[1]), d.z.store(dir[2]);
    time.store(tm);
    for (int i = 0; i < count; ++i) {
        out[i] = Ray{};
        out[i].origin = Vec3(o[0][i], o[1][i], o[2][i]);
        out[i].direction = Vec3(dir[0][i], dir[1][i], dir[2][i]);
        out[i].time = tm[i];
    }
}

/// Hands out the camera rays and samplers of a stream's items [begin, end) in order, each exactly what
/// PathSampler(stream.sampler, stream.seed, pixel, sample) and camera_ray() give; with the independent
/// sampler it makes them simd_width at a time, bundle_width between refills. Given a `Bundle` (an intersect with bundle(rays, count,
/// hits), as KernelIntersect's), it also finds each group's first hits in one bundle query: consecutive
/// items are mostly one pixel's samples, whose rays go nearly the same way.
template <class Bundle = void>
class CameraRayQueue {
public:
    CameraRayQueue(const SampleStream& stream, int64_t begin, int64_t end, const Bundle* bundle = nullptr)
        : m_stream(stream), m_pixel(begin / stream.count), m_sample(static_cast<int>(begin % stream.count)), m_left(end - begin),
          m_bundle(bundle) {}


    /// The next item's camera ray and its sampler as camera_ray() leaves it. Precondition: an item is left.
    GLINT_HOT_INLINE void next(Ray* ray, PathSampler* sampler) {
        if (m_pos == m_count) refill();
        *ray = m_ray[m_pos];
        *sampler = m_sampler[m_pos];
        ++m_pos;
    }
    /// next(), with the ray's nearest hit in `hit` and whether it has one. Precondition: a Bundle was given.
    GLINT_HOT_INLINE void next(Ray* ray, PathSampler* sampler, Hit* hit, bool* found) {
        if (m_pos == m_count) refill();
        *ray = m_ray[m_pos];
        *sampler = m_sampler[m_pos];
        *found = (m_found >> m_pos & 1) != 0;
        if (*found) *hit = m_hit[m_pos];
        ++m_pos;
    }

private:
    void refill() {
        m_pos = 0;
        m_count = 0;
        do m_count += make_rays(m_count);
        while (m_count < bundle_width && m_left > 0);
        if constexpr (!std::is_void_v<Bundle>)
            if (m_bundle) m_found = m_bundle->bundle(m_ray, m_count, m_hit);
    }
    /// The next min(simd_width, items left) rays and samplers, from m_ray[offset] and m_sampler[offset] on.
    int make_rays(int offset) {
        const int count = static_cast<int>(std::min<int64_t>(simd_width, m_left));
        m_left -= count;
        Ray* ray = m_ray + offset;
        PathSampler* sampler = m_sampler + offset;
        const SampleStream& s = m_stream;
        if (s.sampler != SamplerKind::random) {
            for (int i = 0; i < count; ++i) {
                const SampleStream::Pixel& pixel = s.pixels[m_pixel];
                sampler[i] = PathSampler(s.sampler, s.seed, pixel.index, s.first + static_cast<uint64_t>(m_sample));
                ray[i] = camera_ray(*s.camera, pixel.x, pixel.y, sampler[i]);
                step();
            }
            return count;
        }
        alignas(32) float x[simd_width], y[simd_width];
        U64Lanes pixel_index, sample_index;
        for (int i = 0; i < simd_width; ++i) {  // lanes past the last item repeat it; nothing reads them
            const SampleStream::Pixel& pixel = s.pixels[m_pixel];
            pixel_index[i] = pixel.index;
            sample_index[i] = s.first + static_cast<uint64_t>(m_sample);
            x[i] = static_cast<float>(pixel.x), y[i] = static_cast<float>(pixel.y);
            if (i + 1 < count) step();
        }
        if (count > 0) step();
        // make_sample_rng: Rng(seed', stream') steps from state 0, adds seed' and steps again.
        U64Lanes seed = pixel_index;
        mix64_lanes(seed);
        seed ^= s.seed;
        mix64_lanes(seed);
        U64Lanes inc = sample_index + sample_stream_multiplier * (pixel_index + 1);
        mix64_lanes(inc);
        inc = (inc << 1) | 1;
        U64Lanes state = (inc + seed) * Rng::multiplier + inc;
        // camera_ray's draws: film (y, then x), lens (y, then x), time.
        WideF draw[5];
        for (int k = 0; k < 5; ++k) {
            draw[k] = pcg_unit_float_lanes(state);
            state = state * Rng::multiplier + inc;
        }
        generate_rays_wide(*s.camera, WideF::load(x) + draw[1], WideF::load(y) + draw[0], draw[3], draw[2], draw[4], count, ray);
        for (int i = 0; i < count; ++i) sampler[i] = PathSampler::independent(Rng::from_state(state[i], inc[i]));
        return count;
    }

    void step() {
        if (++m_sample == m_stream.count) m_sample = 0, ++m_pixel;
    }

    const SampleStream& m_stream;
    int64_t m_pixel;
    int m_sample;
    int64_t m_left;
    int m_pos = 0, m_count = 0;
    const Bundle* m_bundle;
    int m_found = 0;
    // bundle_width items at a time (a multiple of simd_width), made simd_width at a time.
    Ray m_ray[bundle_width];
    PathSampler m_sampler[bundle_width];
    Hit m_hit[bundle_width];
};

}  // namespace glint
