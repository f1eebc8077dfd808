#include "film/image_io.h"

#include <stb_image_write.h>
#include <tinyexr.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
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
    if (ext == "exr") return ImageFormat::exr;
    return Error{path + ": unknown image extension (use .png, .exr or .pfm)"};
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

namespace {

/// The CRC-32 of PNG chunks (ISO 3309, polynomial 0xedb88320, reflected).
uint32_t png_crc(const uint8_t* data, size_t n, uint32_t crc = 0xffffffffu) {
    for (size_t i = 0; i < n; ++i) {
        crc ^= data[i];
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return crc;
}

void put_be32(std::vector<uint8_t>& out, uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(v >> shift));
}

constexpr size_t png_signature_and_ihdr = 8 + 4 + 4 + 13 + 4;

}  // namespace

Status save_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb8, const PngText& text) {
    std::vector<uint8_t> bytes;
    auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<uint8_t>*>(context);
        auto* p = static_cast<uint8_t*>(data);
        out->insert(out->end(), p, p + size);
    };
    if (!stbi_write_png_to_func(append, &bytes, width, height, 3, rgb8.data(), width * 3))
        return Error{path + ": PNG encoding failed"};
    if (!text.empty() && bytes.size() > png_signature_and_ihdr) {
        // tEXt chunks right after IHDR: keyword, a zero byte, the text; then the CRC of type and data.
        std::vector<uint8_t> chunks;
        for (const auto& [key, value] : text) {
            if (key.empty() || key.size() > 79) return Error{path + ": PNG text key '" + key + "' must be 1 to 79 characters"};
            std::vector<uint8_t> chunk = {'t', 'E', 'X', 't'};
            chunk.insert(chunk.end(), key.begin(), key.end());
            chunk.push_back(0);
            chunk.insert(chunk.end(), value.begin(), value.end());
            put_be32(chunks, static_cast<uint32_t>(chunk.size() - 4));
            chunks.insert(chunks.end(), chunk.begin(), chunk.end());
            put_be32(chunks, png_crc(chunk.data(), chunk.size()) ^ 0xffffffffu);
        }
        bytes.insert(bytes.begin() + png_signature_and_ihdr, chunks.begin(), chunks.end());
    }
    return write_file_atomic(path, bytes);
}

PngText read_png_text(const std::string& path) {
    PngText out;
    std::ifstream in(path, std::ios::binary);
    std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (b.size() < 8 || std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) != 0) return out;
    for (size_t at = 8; at + 12 <= b.size();) {
        uint32_t n = uint32_t{b[at]} << 24 | uint32_t{b[at + 1]} << 16 | uint32_t{b[at + 2]} << 8 | b[at + 3];
        if (at + 12 + static_cast<size_t>(n) > b.size()) break;
        const uint8_t* type = b.data() + at + 4;
        if (std::memcmp(type, "tEXt", 4) == 0) {
            std::string data(reinterpret_cast<const char*>(type + 4), n);
            size_t zero = data.find('\0');
            if (zero != std::string::npos) out.push_back({data.substr(0, zero), data.substr(zero + 1)});
        }
        if (std::memcmp(type, "IEND", 4) == 0) break;
        at += 12 + n;
    }
    return out;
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

namespace {

/// tinyexr's error text, freed; "unknown error" when it gave none.
std::string exr_error(const char* err) {
    std::string text = err ? err : "unknown error";
    if (err) FreeEXRErrorMessage(err);
    return text;
}

}  // namespace

Status save_exr(const std::string& path, int width, int height, const std::vector<float>& rgb, ExrPixels pixels) {
    if (width <= 0 || height <= 0 || rgb.size() != static_cast<size_t>(width) * height * 3)
        return Error{path + ": no image to write"};
    // EXR keeps channels apart and by name; readers expect them sorted, so B, G, R.
    size_t n = static_cast<size_t>(width) * height;
    std::vector<float> planes[3];
    for (int c = 0; c < 3; ++c) {
        planes[c].resize(n);
        for (size_t i = 0; i < n; ++i) planes[c][i] = rgb[i * 3 + (2 - c)];
    }
    float* pointers[3] = {planes[0].data(), planes[1].data(), planes[2].data()};
    EXRImage image;
    InitEXRImage(&image);
    image.num_channels = 3;
    image.images = reinterpret_cast<unsigned char**>(pointers);
    image.width = width;
    image.height = height;
    EXRHeader header;
    InitEXRHeader(&header);
    header.num_channels = 3;
    EXRChannelInfo channels[3] = {};
    const char* names[3] = {"B", "G", "R"};
    int pixel_types[3], requested[3];
    for (int c = 0; c < 3; ++c) {
        std::snprintf(channels[c].name, sizeof channels[c].name, "%s", names[c]);
        pixel_types[c] = TINYEXR_PIXELTYPE_FLOAT;
        requested[c] = pixels == ExrPixels::half ? TINYEXR_PIXELTYPE_HALF : TINYEXR_PIXELTYPE_FLOAT;
    }
    header.channels = channels;
    header.pixel_types = pixel_types;
    header.requested_pixel_types = requested;
    header.compression_type = TINYEXR_COMPRESSIONTYPE_ZIP;
    unsigned char* memory = nullptr;
    const char* err = nullptr;
    size_t size = SaveEXRImageToMemory(&image, &header, &memory, &err);
    if (size == 0 || !memory) return Error{path + ": cannot encode EXR: " + exr_error(err)};
    std::vector<uint8_t> bytes(memory, memory + size);
    std::free(memory);
    return write_file_atomic(path, bytes);
}

Result<FloatImage> load_exr(const std::string& path) {
    float* rgba = nullptr;
    int width = 0, height = 0;
    const char* err = nullptr;
    if (LoadEXR(&rgba, &width, &height, path.c_str(), &err) != TINYEXR_SUCCESS) {
        std::free(rgba);
        return Error{path + ": cannot read EXR: " + exr_error(err)};
    }
    FloatImage image;
    image.width = width;
    image.height = height;
    size_t n = static_cast<size_t>(width) * height;
    image.rgb.resize(n * 3);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) image.rgb[i * 3 + c] = rgba[i * 4 + c];
    std::free(rgba);
    return image;
}

Result<FloatImage> load_float_image(const std::string& path) {
    Result<ImageFormat> format = image_format_of(path);
    if (!format) return Error{format.error()};
    if (*format == ImageFormat::pfm) return load_pfm(path);
    if (*format == ImageFormat::exr) return load_exr(path);
    return Error{path + ": a reference image must be linear: .exr or .pfm"};
}

}  // namespace glint
