#pragma once
// Image files. Every write goes to a temporary file beside the target and is renamed over it only once
// complete, so a failed write never leaves a truncated image or destroys an existing one.

#include "util/result.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace glint {

enum class ImageFormat { png, pfm, exr };

/// The format a path's extension names (.png, .pfm or .exr, any case), or an error naming the path.
Result<ImageFormat> image_format_of(const std::string& path);

/// Checks, before any long render, that a file can be created at `path` (the folder exists and is writable).
/// Leaves nothing behind.
Status check_writable(const std::string& path);

/// Writes `bytes` to `path` atomically (temporary file, flush, rename).
Status write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes);

/// 8-bit RGB, row-major from the top.
/// Key and text of a PNG tEXt chunk (Latin-1; the key 1 to 79 characters), such as how an image was made.
using PngText = std::vector<std::pair<std::string, std::string>>;
Status save_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb8, const PngText& text = {});
/// The tEXt chunks of a PNG file, in order (empty when it has none or is not a PNG).
PngText read_png_text(const std::string& path);
/// Linear float RGB, row-major from the top; written as standard little-endian PFM (scale -1, rows bottom up).
Status save_pfm(const std::string& path, int width, int height, const std::vector<float>& rgb);

struct FloatImage {
    int width = 0;
    int height = 0;
    std::vector<float> rgb;  ///< row-major from the top
};
/// Reads a 3-channel PFM of either byte order.
Result<FloatImage> load_pfm(const std::string& path);

/// Linear RGB as OpenEXR (channels R, G, B; ZIP compression) in 32-bit float or 16-bit half.
enum class ExrPixels { float32, half };
Status save_exr(const std::string& path, int width, int height, const std::vector<float>& rgb, ExrPixels pixels = ExrPixels::float32);
/// Reads an OpenEXR image's R, G and B (tinyexr: a missing channel reads as 0; alpha is dropped).
Result<FloatImage> load_exr(const std::string& path);
/// A linear image by its extension: .exr or .pfm.
Result<FloatImage> load_float_image(const std::string& path);

}  // namespace glint
