#pragma once

#include "math/math.h"
#include "util/result.h"

#include <cstdint>
#include <string>
#include <vector>

namespace glint {

/// A linear-RGB raster, row 0 at the top.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<Color> texels;

    const Color& at(int x, int y) const { return texels[static_cast<size_t>(y) * width + x]; }
};

/// Loads an 8-bit image file (PNG, JPEG, ...) and decodes it to linear RGB with gamma 2.2, as the books do.
/// Texture pixels allowed by default (an 8192 x 8192 image; 12 bytes each once decoded).
inline constexpr uint64_t default_max_texture_pixels = uint64_t{1} << 26;
/// Loads an 8-bit image as linear colours (gamma 2.2). A file that is not a regular file, or whose header
/// claims more than `max_pixels` pixels, is refused before it is read, with `*refused` set (an error, not a
/// missing texture).
Result<Image> load_image(const std::string& path, uint64_t max_pixels = default_max_texture_pixels, bool* refused = nullptr);

/// The 2x2 magenta and black checker that stands in for a texture file that could not be loaded.
Image make_missing_texture_image();

}  // namespace glint
