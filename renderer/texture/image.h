#pragma once

#include "math/math.h"
#include "util/result.h"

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
Result<Image> load_image(const std::string& path);

/// The 2x2 magenta and black checker that stands in for a texture file that could not be loaded.
Image make_missing_texture_image();

}  // namespace glint
