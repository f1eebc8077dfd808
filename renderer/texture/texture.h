#pragma once
// Textures as tagged values, referenced by index from materials. Images and Perlin tables are shared
// resources held by the compiled scene and referenced by index.

#include "texture/image.h"
#include "texture/perlin.h"

#include <span>

namespace glint {

enum class TextureType : uint8_t { solid, checker, image, noise };

struct Texture {
    TextureType type = TextureType::solid;
    Color color{0.5f};  ///< solid: the colour
    float scale = 1.0f;  ///< checker: cell size in scene units; noise: spatial frequency
    Color even{0.0f}, odd{1.0f};  ///< checker: colours of cells whose index sum is even / odd
    uint32_t image = 0;  ///< image: index into TextureResources::images
    uint32_t perlin = 0;  ///< noise: index into TextureResources::perlin_tables
    /// checker, noise: the texture's frame, p_texture = (p_render + frame_offset) * inv_frame_scale (set by
    /// compile_scene from TextureDesc::frame_origin and frame_scale and the render origin).
    Vec3 frame_offset{0.0f};
    float inv_frame_scale = 1.0f;

    bool operator==(const Texture&) const = default;
};

struct TextureResources {
    std::span<const Image> images;
    std::span<const PerlinTable> perlin_tables;
};

/// The index of the checker cell of size `size` holding coordinate x: the exact floor(x / size), x in
/// [k size, (k + 1) size); 0 for a non-finite x.
int64_t checker_cell(float x, float size);
/// 3-D checker: even when floor(p.x/scale) + floor(p.y/scale) + floor(p.z/scale) is even (exactly).
Color eval_checker(const Texture& texture, Vec3 p);
/// Nearest texel at uv (u right, v up, both clamped to [0, 1]).
Color eval_image(const Image& image, Vec2 uv);
/// The books' marble: 0.5 (1 + sin(scale p.z + 10 turbulence(p))), grey.
Color eval_noise(const Texture& texture, const PerlinTable& table, Vec3 p);

/// Value of a texture at surface coordinates uv and render-space point p.
inline Color eval_texture(const Texture& texture, const TextureResources& resources, Vec2 uv, Vec3 p) {
    switch (texture.type) {
        case TextureType::solid: return texture.color;
        case TextureType::checker: return eval_checker(texture, (p + texture.frame_offset) * texture.inv_frame_scale);
        case TextureType::image: return eval_image(resources.images[texture.image], uv);
        case TextureType::noise:
            return eval_noise(texture, resources.perlin_tables[texture.perlin], (p + texture.frame_offset) * texture.inv_frame_scale);
    }
    return texture.color;
}

}  // namespace glint
