#include "integrator/path_tracer.h"

#include "integrator/path_kernel.h"

#include <array>
#include <utility>

namespace glint {

namespace {

/// The built-in BVH's query for the kernel K: one ray, or a pair whose traversals interleave
/// (CompiledScene::intersect_pair_kernel), which trace_stream_of takes for its paths' segments.
template <uint32_t K>
struct KernelIntersect {
    const CompiledScene& scene;
    bool operator()(const Ray& r, Hit* hit, StartMedium start = {}) const {
        return scene.intersect_kernel<K>(r, 0.0f, infinity, hit, start);
    }
    int pair(const Ray& a, Hit* hit_a, const Ray& b, Hit* hit_b, StartMedium start_a = {}, StartMedium start_b = {}) const {
        return scene.intersect_pair_kernel<K>(a, hit_a, b, hit_b, start_a, start_b);
    }
    bool bundle_ready() const { return scene.bundle_ready_kernel<K>(); }
    int bundle(const Ray* rays, int count, Hit* hits) const { return scene.intersect_bundle_kernel<K>(rays, count, hits); }
};

template <uint32_t K>
struct BvhKernel {
    // A box scene whose rays all meet the same quads and boxes (CompiledScene::packet_ready) traces its paths
    // a packet at a time (trace_stream_room, trace_stream_packet); kernels with media or motion (the generic
    // one among them) keep to their own loop.
    static constexpr bool packets =
        (K & kernel_feature::transforms) != 0 && (K & (kernel_feature::media | kernel_feature::motion)) == 0;
    static Color trace(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats) {
        return trace_path_with<K>(
            scene, KernelIntersect<K>{scene}, ray, max_depth, sampler, stats);
    }
    static void trace_stream(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end, int max_depth,
                             PathStats* stats, Color* out) {
        if constexpr (packets)
            if (scene.packet_ready() && max_depth > 0) return trace_stream_room<K>(scene, stream, begin, end, max_depth, stats, out);
        trace_stream_with<K>(scene, KernelIntersect<K>{scene}, stream, begin, end, max_depth, stats, out);
    }
    static void trace_stream_nee(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end,
                                 int max_depth, PathStats* stats, Color* out) {
        if constexpr (packets)
            if (scene.packet_ready() && max_depth > 0) {
                if (scene.lights.empty()) return trace_stream_room<K>(scene, stream, begin, end, max_depth, stats, out);
                return trace_stream_packet<NeePath<K>>(scene, stream, begin, end, max_depth, stats, out);
            }
        trace_stream_nee_with<K>(scene, KernelIntersect<K>{scene}, stream, begin, end, max_depth, stats, out);
    }
    static Color trace_nee(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats) {
        return trace_path_nee_with<K>(
            scene, KernelIntersect<K>{scene}, ray, max_depth, sampler, stats);
    }
};
constexpr auto path_kernels = path_kernel_table<BvhKernel>();
constexpr auto nee_kernels = nee_kernel_table<BvhKernel>();
constexpr auto stream_kernels = stream_kernel_table<BvhKernel>();
constexpr auto stream_nee_kernels = stream_nee_kernel_table<BvhKernel>();

}  // namespace

PathKernel select_path_kernel(uint32_t mask, Integrator integrator) {
    return (integrator == Integrator::nee ? nee_kernels : path_kernels)[mask & kernel_feature::all];
}

PathStreamKernel select_path_stream_kernel(uint32_t mask, Integrator integrator) {
    return (integrator == Integrator::nee ? stream_nee_kernels : stream_kernels)[mask & kernel_feature::all];
}

Color trace_path(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats,
                 Integrator integrator) {
    return select_path_kernel(scene.features.kernel_mask(), integrator)(scene, ray, max_depth, sampler, stats);
}

}  // namespace glint
