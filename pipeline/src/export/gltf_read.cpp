// glTF 2.0 binary reader on Debian's tinygltf (shared library: the implementation and its
// stb/nlohmann dependencies live in libtinygltf.so, so no TINYGLTF_IMPLEMENTATION here).
#include "headbooth/pipeline/export/gltf.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>

#include <tiny_gltf.h>
#include <Eigen/Geometry>

#include "gltf_internal.h"

namespace headbooth::pipeline::exporter {

namespace fs = std::filesystem;
using core::Image8;
using core::Mesh;
using detail::kRoleKey;

namespace {

// Keeps the encoded bytes; we decode with OpenCV after the structure has been checked.
bool keepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                    const unsigned char* bytes, int size, void*) {
    image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

Eigen::Matrix4d nodeMatrix(const tinygltf::Node& node) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (node.matrix.size() == 16) {
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[c * 4 + r];  // column-major
        return m;
    }
    Eigen::Affine3d a = Eigen::Affine3d::Identity();
    if (node.translation.size() == 3)
        a.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
    if (node.rotation.size() == 4)  // glTF quaternion order x, y, z, w
        a.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1],
                                    node.rotation[2]));
    if (node.scale.size() == 3)
        a.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
    return a.matrix();
}

// Typed, bounds-checked view of an accessor's elements.
class AccessorReader {
  public:
    static Result<AccessorReader> open(const tinygltf::Model& model, int index,
                                       const std::string& what) {
        if (index < 0 || index >= static_cast<int>(model.accessors.size()))
            return makeError("CorruptGlb",
                             what + ": accessor " + std::to_string(index) + " does not exist");
        const auto& acc = model.accessors[index];
        if (acc.sparse.isSparse)
            return makeError("Unsupported", what + ": sparse accessors are not supported");
        AccessorReader r;
        r.count_ = acc.count;
        r.componentType_ = acc.componentType;
        r.normalized_ = acc.normalized;
        r.components_ = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
        const int csize =
            tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(acc.componentType));
        if (r.components_ <= 0 || csize <= 0)
            return makeError("CorruptGlb", what + ": accessor has an invalid type");
        r.componentSize_ = static_cast<std::size_t>(csize);
        if (acc.count == 0) return r;
        if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(model.bufferViews.size()))
            return makeError("CorruptGlb", what + ": accessor has no valid bufferView");
        const auto& view = model.bufferViews[acc.bufferView];
        if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
            return makeError("CorruptGlb", what + ": bufferView refers to a missing buffer");
        const auto& buf = model.buffers[view.buffer].data;
        const std::size_t elem = r.componentSize_ * r.components_;
        r.stride_ = view.byteStride != 0 ? view.byteStride : elem;
        // Overflow-safe bounds: counts and offsets come from an untrusted file.
        if (r.stride_ < elem || view.byteOffset > buf.size() ||
            view.byteLength > buf.size() - view.byteOffset || acc.byteOffset > view.byteLength ||
            view.byteLength - acc.byteOffset < elem ||
            (view.byteLength - acc.byteOffset - elem) / r.stride_ < acc.count - 1)
            return makeError("CorruptGlb",
                             what + ": accessor data runs past the end of its buffer");
        r.data_ = buf.data() + view.byteOffset + acc.byteOffset;
        return r;
    }

    std::size_t count() const { return count_; }
    int components() const { return components_; }
    bool isFloat() const { return componentType_ == TINYGLTF_COMPONENT_TYPE_FLOAT; }

    /// Component c of element i as a float (normalised integers mapped to [0, 1] / [-1, 1]).
    float get(std::size_t i, int c) const {
        const std::uint8_t* p = data_ + i * stride_ + c * componentSize_;
        switch (componentType_) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: {
                float f;
                std::memcpy(&f, p, 4);
                return f;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                return normalized_ ? *p / 255.0f : *p;
            case TINYGLTF_COMPONENT_TYPE_BYTE: {
                const auto v = static_cast<std::int8_t>(*p);
                return normalized_ ? std::max(v / 127.0f, -1.0f) : v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                std::uint16_t v;
                std::memcpy(&v, p, 2);
                return normalized_ ? v / 65535.0f : v;
            }
            case TINYGLTF_COMPONENT_TYPE_SHORT: {
                std::int16_t v;
                std::memcpy(&v, p, 2);
                return normalized_ ? std::max(v / 32767.0f, -1.0f) : v;
            }
            default:
                return 0.0f;
        }
    }

    /// Element i as an index (integer component types only).
    std::int64_t index(std::size_t i) const {
        const std::uint8_t* p = data_ + i * stride_;
        switch (componentType_) {
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                return *p;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                std::uint16_t v;
                std::memcpy(&v, p, 2);
                return v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
                std::uint32_t v;
                std::memcpy(&v, p, 4);
                return v;
            }
            default:
                return -1;
        }
    }

  private:
    const std::uint8_t* data_ = nullptr;
    std::size_t count_ = 0, stride_ = 0, componentSize_ = 0;
    int components_ = 0, componentType_ = 0;
    bool normalized_ = false;
};

struct ReadContext {
    const tinygltf::Model& model;
    const GlbReadOptions& options;
    std::string source;
};

// Appends one triangle primitive to `out` (head frame, mm, our UVs).
Result<void> appendPrimitive(const ReadContext& ctx, const tinygltf::Primitive& prim,
                             const Eigen::Matrix4d& world, Mesh& out, bool& anyNormals,
                             bool& anyUvs, const std::string& what) {
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) return makeError("CorruptGlb", what + ": no POSITION");
    auto P = AccessorReader::open(ctx.model, pos->second, what + " POSITION");
    if (!P) return P.error();
    if (P->components() != 3 || !P->isFloat())
        return makeError("CorruptGlb", what + ": POSITION must be float VEC3");
    const std::size_t n = P->count();
    const std::size_t base = out.positions.size();

    std::optional<AccessorReader> N, T;
    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
        auto r = AccessorReader::open(ctx.model, it->second, what + " NORMAL");
        if (!r) return r.error();
        if (r->components() != 3 || r->count() != n)
            return makeError("CorruptGlb", what + ": NORMAL does not match POSITION");
        N = *r;
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
        auto r = AccessorReader::open(ctx.model, it->second, what + " TEXCOORD_0");
        if (!r) return r.error();
        if (r->components() != 2 || r->count() != n)
            return makeError("CorruptGlb", what + ": TEXCOORD_0 does not match POSITION");
        T = *r;
    }
    // Seam bookkeeping across primitives: all merged primitives must agree on having UVs and
    // normals, otherwise the merged mesh would have partial attributes.
    if (base > 0 && (N.has_value() != anyNormals || T.has_value() != anyUvs))
        return makeError("Unsupported", what + ": primitives differ in NORMAL/TEXCOORD_0 presence");
    anyNormals = N.has_value();
    anyUvs = T.has_value();

    const double scale = ctx.options.unitsPerMetre;
    const Eigen::Matrix3d lin = world.topLeftCorner<3, 3>();
    const Eigen::Matrix3d normalMat = lin.inverse().transpose();
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector4d p(P->get(i, 0), P->get(i, 1), P->get(i, 2), 1.0);
        out.positions.push_back(((world * p).head<3>() * scale).cast<float>());
        if (N) {
            Eigen::Vector3d nn =
                normalMat * Eigen::Vector3d(N->get(i, 0), N->get(i, 1), N->get(i, 2));
            const double len = nn.norm();
            out.normals.push_back((len > 0 ? nn / len : nn).cast<float>());
        }
        if (T) out.uvs.emplace_back(T->get(i, 0), 1.0f - T->get(i, 1));
    }

    const bool flip = lin.determinant() < 0;  // mirrored node: keep outward winding
    auto addTri = [&](std::int64_t a, std::int64_t b, std::int64_t c) -> Result<void> {
        for (std::int64_t k : {a, b, c})
            if (k < 0 || static_cast<std::size_t>(k) >= n)
                return makeError("CorruptGlb", what + ": index " + std::to_string(k) +
                                                   " is out of range for " + std::to_string(n) +
                                                   " vertices");
        if (a == b || b == c || a == c) return {};  // zero-area: dropped
        if (flip) std::swap(b, c);
        out.triangles.emplace_back(static_cast<std::int32_t>(base + a),
                                   static_cast<std::int32_t>(base + b),
                                   static_cast<std::int32_t>(base + c));
        return {};
    };
    if (prim.indices >= 0) {
        auto I = AccessorReader::open(ctx.model, prim.indices, what + " indices");
        if (!I) return I.error();
        if (I->components() != 1 || I->isFloat())
            return makeError("CorruptGlb", what + ": indices must be unsigned integer scalars");
        if (I->count() % 3 != 0)
            return makeError("CorruptGlb", what + ": index count is not a multiple of 3");
        for (std::size_t f = 0; f + 2 < I->count(); f += 3)
            if (auto r = addTri(I->index(f), I->index(f + 1), I->index(f + 2)); !r) return r;
    } else {
        if (n % 3 != 0)
            return makeError("CorruptGlb", what + ": vertex count is not a multiple of 3");
        for (std::size_t f = 0; f + 2 < n; f += 3)
            if (auto r = addTri(f, f + 1, f + 2); !r) return r;
    }
    return {};
}

Result<Image8> readTexture(const ReadContext& ctx, int textureIndex, const std::string& what) {
    const auto& m = ctx.model;
    if (textureIndex < 0 || textureIndex >= static_cast<int>(m.textures.size()))
        return makeError("CorruptGlb",
                         what + ": texture " + std::to_string(textureIndex) + " does not exist");
    const int source = m.textures[textureIndex].source;
    if (source < 0 || source >= static_cast<int>(m.images.size()))
        return makeError("CorruptGlb", what + ": texture has no valid image");
    const auto& img = m.images[source];
    const std::uint8_t* bytes = nullptr;
    std::size_t size = 0;
    if (img.as_is && !img.image.empty()) {
        bytes = img.image.data();
        size = img.image.size();
    } else if (img.bufferView >= 0 && img.bufferView < static_cast<int>(m.bufferViews.size())) {
        const auto& view = m.bufferViews[img.bufferView];
        if (view.buffer < 0 || view.buffer >= static_cast<int>(m.buffers.size()) ||
            view.byteOffset > m.buffers[view.buffer].data.size() ||
            view.byteLength > m.buffers[view.buffer].data.size() - view.byteOffset)
            return makeError("CorruptGlb", what + ": image bufferView runs past its buffer");
        bytes = m.buffers[view.buffer].data.data() + view.byteOffset;
        size = view.byteLength;
    } else {
        return makeError("CorruptGlb", what + ": image has no data");
    }
    // Size check from the header before decoding a hostile 100k × 100k image.
    int w = 0, h = 0;
    if (size >= 24 && bytes[0] == 0x89 && bytes[1] == 'P') {
        w = (bytes[16] << 24) | (bytes[17] << 16) | (bytes[18] << 8) | bytes[19];
        h = (bytes[20] << 24) | (bytes[21] << 16) | (bytes[22] << 8) | bytes[23];
        if (static_cast<std::int64_t>(w) * h > ctx.options.maxTexturePixels)
            return makeError("TooLarge", what + ": " + std::to_string(w) + "x" + std::to_string(h) +
                                             " texture is over the pixel limit");
    }
    return decodeTexture(bytes, size, ctx.source + ": " + what);
}

}  // namespace

Result<core::HeadModel> decodeGlb(const std::uint8_t* data, std::size_t size,
                                  const std::string& sourceName, const GlbReadOptions& options) {
    if (data == nullptr || size == 0) return makeError("CorruptGlb", sourceName + ": empty file");
    if (size > std::numeric_limits<unsigned int>::max())
        return makeError("TooLarge", sourceName + ": file over 4 GiB");
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keepImageBytes, nullptr);
    std::string err, warn;
    const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    const std::string baseDir = fs::path(sourceName).parent_path().string();
    const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data,
                                                         static_cast<unsigned int>(size), baseDir)
                           : loader.LoadASCIIFromString(&model, &err, &warn,
                                                        reinterpret_cast<const char*>(data),
                                                        static_cast<unsigned int>(size), baseDir);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        return makeError("CorruptGlb", sourceName + ": not a valid glTF file: " + err);
    }

    ReadContext ctx{model, options, sourceName};
    core::HeadModel head;
    head.name.clear();
    bool headNormals = false, headUvs = false;
    int headMaterial = -1;
    std::string firstError;

    // Depth-first over the default scene (or all root nodes if none), accumulating transforms.
    std::vector<int> roots;
    if (model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size()))
        roots = model.scenes[model.defaultScene].nodes;
    else if (!model.scenes.empty())
        roots = model.scenes[0].nodes;
    else
        for (int i = 0; i < static_cast<int>(model.nodes.size()); ++i) roots.push_back(i);

    struct Item {
        int node;
        Eigen::Matrix4d parent;
        int depth;
    };
    std::vector<Item> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it)
        stack.push_back({*it, Eigen::Matrix4d::Identity(), 0});
    while (!stack.empty()) {
        const Item item = stack.back();
        stack.pop_back();
        if (item.node < 0 || item.node >= static_cast<int>(model.nodes.size()) || item.depth > 64)
            return makeError("CorruptGlb", sourceName + ": invalid node hierarchy");
        const auto& node = model.nodes[item.node];
        const Eigen::Matrix4d world = item.parent * nodeMatrix(node);
        if (node.mesh >= 0) {
            if (node.mesh >= static_cast<int>(model.meshes.size()))
                return makeError("CorruptGlb", sourceName + ": node '" + node.name +
                                                   "' refers to a missing mesh");
            const bool isEye = node.extras.Has(kRoleKey) && node.extras.Get(kRoleKey).IsString() &&
                               node.extras.Get(kRoleKey).Get<std::string>() == "eye";
            const auto& gm = model.meshes[node.mesh];
            Mesh eye;
            bool eyeNormals = false, eyeUvs = false;
            int eyeMaterial = -1;
            for (std::size_t p = 0; p < gm.primitives.size(); ++p) {
                const auto& prim = gm.primitives[p];
                if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
                const std::string what =
                    sourceName + ": mesh '" + gm.name + "' primitive " + std::to_string(p);
                Mesh& target = isEye ? eye : head.mesh;
                auto r = appendPrimitive(ctx, prim, world, target, isEye ? eyeNormals : headNormals,
                                         isEye ? eyeUvs : headUvs, what);
                if (!r) return r.error();
                int& mat = isEye ? eyeMaterial : headMaterial;
                if (mat < 0) mat = prim.material;
            }
            if (!isEye && head.name.empty()) head.name = !node.name.empty() ? node.name : gm.name;
            if (isEye && !eye.positions.empty()) {
                if (!eyeNormals) eye.recomputeNormals();
                Image8 tex;
                if (options.decodeTextures && eyeMaterial >= 0 &&
                    eyeMaterial < static_cast<int>(model.materials.size())) {
                    const int ti =
                        model.materials[eyeMaterial].pbrMetallicRoughness.baseColorTexture.index;
                    if (ti >= 0) {
                        auto t = readTexture(ctx, ti, "eye base colour");
                        if (!t) return t.error();
                        tex = std::move(t.value());
                    }
                }
                head.eyes.push_back(std::move(eye));
                head.eyeTextures.push_back(std::move(tex));
            }
        }
        for (auto it = node.children.rbegin(); it != node.children.rend(); ++it)
            stack.push_back({*it, world, item.depth + 1});
    }
    if (head.mesh.positions.empty() || head.mesh.triangles.empty())
        return makeError("NoMesh", sourceName + ": the file has no triangle mesh");
    if (!headNormals) head.mesh.recomputeNormals();
    if (auto r = head.mesh.validate(); !r)
        return makeError(r.error().code, sourceName + ": " + r.error().message);
    if (head.name.empty()) head.name = "head";

    if (options.decodeTextures && headMaterial >= 0 &&
        headMaterial < static_cast<int>(model.materials.size())) {
        const auto& mat = model.materials[headMaterial];
        if (mat.pbrMetallicRoughness.baseColorTexture.index >= 0) {
            auto t =
                readTexture(ctx, mat.pbrMetallicRoughness.baseColorTexture.index, "base colour");
            if (!t) return t.error();
            head.texture = std::move(t.value());
        }
        if (mat.normalTexture.index >= 0) {
            auto t = readTexture(ctx, mat.normalTexture.index, "normal map");
            if (!t) return t.error();
            head.normalMap = std::move(t.value());
        }
    }
    return head;
}

Result<core::HeadModel> readGlb(const std::string& path, const GlbReadOptions& options) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return makeError("NotFound", path + ": no such file");
    std::ifstream in(path, std::ios::binary);
    if (!in) return makeError("NotFound", path + ": cannot open for reading");
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    if (bytes.empty()) return makeError("CorruptGlb", path + ": the file is empty (0 bytes)");
    return decodeGlb(bytes.data(), bytes.size(), path, options);
}

}  // namespace headbooth::pipeline::exporter
