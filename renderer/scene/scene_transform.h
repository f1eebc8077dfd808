#pragma once
// Whole-scene transforms for stress tests: the same scene made S times larger and moved, with everything
// that has a length (shapes, translations, camera, texture frames, media) changed with it, so that an exact
// renderer would draw the same picture.

#include "scene/scene.h"

namespace glint {

/// `scene` with every length multiplied by `scale` (> 0) and then moved by `offset`: positions, radii, quad
/// edges, box corners, instance translations, the camera's look-from, look-at and focus distance, the
/// frames of solid textures; media densities (per unit length) divided by `scale`. Angles, colours and
/// image-texture coordinates are unchanged.
Scene scale_and_move(const Scene& scene, double scale, DVec3 offset);

}  // namespace glint
