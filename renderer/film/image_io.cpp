#include "film/image_io.h"

#include <stb_image_write.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <unistd.h>

namespace glint {
namespace {

std::string lowercase_extension(const std::string& path) {
    size_t slash = path.find_last_of('/');
    size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot + 1);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

std::string temporary_path(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

}  // namespace

Result<ImageFormat> image_format_of(const std::string& path) {
    std::string ext = lowercase_extension(path);
    if (ext == "png") return ImageFormat::png;
    if (ext == "pfm") return ImageFormat::pfm;
    return Error{path + ": unknown image extension (use .png or .pfm)"};
}

Status check_writable(const std::string& path) {
    std::string tmp = temporary_path(path);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return Error{path + ": cannot write: " + std::strerror(errno)};
    std::fclose(f);
    std::remove(tmp.c_str());
    return Ok{};
}

Status write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes) {
    std::string tmp = temporary_path(path);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return Error{path + ": cannot write: " + std::strerror(errno)};
    bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    ok = (std::fflush(f) == 0) && ok;
    ok = (::fsync(::fileno(f)) == 0) && ok;
    int saved = errno;
    ok = (std::fclose(f) == 0) && ok;
    if (!ok) {
        std::remove(tmp.c_str());
        return Error{path + ": write failed: " + std::strerror(saved ? saved : EIO)};
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        saved = errno;
        std::remove(tmp.c_str());
        return Error{path + ": cannot rename into place: " + std::strerror(saved)};
    }
    return Ok{};
}

Status save_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb8) {
    std::vector<uint8_t> bytes;
    auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<uint8_t>*>(context);
        auto* p = static_cast<uint8_t*>(data);
        out->insert(out->end(), p, p + size);
    };
    if (!stbi_write_png_to_func(append, &bytes, width, height, 3, rgb8.data(), width * 3))
        return Error{path + ": PNG encoding failed"};
    return write_file_atomic(path, bytes);
}

Status save_pfm(const std::string& path, int width, int height, const std::vector<float>& rgb) {
    std::string header = "PF\n" + std::to_string(width) + " " + std::to_string(height) + "\n-1.0\n";
    std::vector<uint8_t> bytes(header.begin(), header.end());
    size_t row_bytes = static_cast<size_t>(width) * 3 * sizeof(float);
    size_t start = bytes.size();
    bytes.resize(start + row_bytes * height);
    static_assert(std::endian::native == std::endian::little, "PFM writer assumes a little-endian host");
    for (int y = 0; y < height; ++y)  // PFM stores the bottom row first
        std::memcpy(bytes.data() + start + row_bytes * (height - 1 - y), rgb.data() + static_cast<size_t>(y) * width * 3, row_bytes);
    return write_file_atomic(path, bytes);
}

Result<FloatImage> load_pfm(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path + ": cannot open"};
    std::string magic;
    FloatImage image;
    double scale = 0;
    in >> magic >> image.width >> image.height >> scale;
    in.get();
    if (magic != "PF" || !in || image.width <= 0 || image.height <= 0 || scale == 0)
        return Error{path + ": not a 3-channel PFM file"};
    size_t count = static_cast<size_t>(image.width) * image.height * 3;
    std::vector<float> raw(count);
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(count * sizeof(float)));
    if (!in) return Error{path + ": truncated PFM data"};
    if (scale > 0) {  // big-endian data
        for (float& f : raw) {
            uint32_t u;
            std::memcpy(&u, &f, 4);
            u = __builtin_bswap32(u);
            std::memcpy(&f, &u, 4);
        }
    }
    image.rgb.resize(count);
    size_t row = static_cast<size_t>(image.width) * 3;
    for (int y = 0; y < image.height; ++y)
        std::copy_n(raw.data() + row * (image.height - 1 - y), row, image.rgb.data() + row * y);
    return image;
}

}  // namespace glint
