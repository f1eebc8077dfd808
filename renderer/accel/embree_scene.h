#pragma once
// The Embree backend (GLINT_EMBREE, Debian's libembree-dev 3.13): a compiled scene's geometry handed to
// Embree in its own forms, one Embree scene per BLAS under instances of them: spheres as sphere points (two
// time steps when they move), quads as quads, each box as its six faces, media as user geometry that calls
// Glint's own test. Planes stay with Glint. The same path kernels trace through it, so the two backends
// differ only in how rays find their hits: their images agree within noise, not bit for bit. Embree's own
// intersection tests do not follow Glint's numerical contract (error-bounded hit points re-projected onto
// the surface); the self-hit counter says what that costs.

#include "integrator/path_tracer.h"
#include "scene/compiled_scene.h"
#include "util/result.h"

#include <memory>

namespace glint {

/// Whether this build has the Embree backend.
constexpr bool embree_available() {
#ifdef GLINT_HAVE_EMBREE
    return true;
#else
    return false;
#endif
}

#ifdef GLINT_HAVE_EMBREE
/// Builds Embree's form of a compiled scene. Fails with Embree's message when the device or a build fails.
Result<std::shared_ptr<const EmbreeScene>> build_embree_scene(const CompiledScene& scene);
/// The closest hit of the ray in (0, t_max) through Embree (and Glint's planes), as CompiledScene::intersect
/// reports it. Precondition: scene.embree is set.
bool embree_intersect(const CompiledScene& scene, const Ray& ray, float t_max, Hit* hit);
/// The path kernel for the kernel_feature bits `mask` and the estimator, tracing through scene.embree.
PathKernel select_embree_path_kernel(uint32_t mask, Integrator integrator = Integrator::books);
/// The stream kernel for the bits `mask` and the estimator, tracing through scene.embree.
PathStreamKernel select_embree_path_stream_kernel(uint32_t mask, Integrator integrator = Integrator::books);
#endif

}  // namespace glint
