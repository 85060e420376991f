// glTF 2.0 binary writer/reader on Debian's tinygltf (shared library: the implementation and its
// stb/nlohmann dependencies live in libtinygltf.so, so no TINYGLTF_IMPLEMENTATION here).
#include "headbooth/pipeline/export/gltf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <optional>
#include <sstream>

#include <tiny_gltf.h>
#include <Eigen/Geometry>

#include "headbooth/config/version.h"

namespace headbooth::pipeline::exporter {

namespace fs = std::filesystem;
using core::Image8;
using core::Mesh;
using core::Vec2f;
using core::Vec3f;

namespace {

constexpr const char* kRoleKey = "headbooth_role";

// ---------------------------------------------------------------------------------------------
// Writing

struct MeshInput {
    std::string name;
    std::string role;  // "head" or "eye"
    const Mesh* mesh = nullptr;
    const Image8* baseColor = nullptr;  // null or empty: no texture
    const Image8* normalMap = nullptr;
};

// Per-vertex tangents in our UV space (v up): T = ∂P/∂u, B = ∂P/∂v, accumulated per triangle
// (Lengyel's method), orthogonalised against N; w = sign((N × T)·B). Degenerate UV triangles
// contribute nothing; vertices left without a tangent get any unit vector perpendicular to N.
std::vector<Eigen::Vector4f> computeTangents(const Mesh& mesh, const std::vector<Vec3f>& normals) {
    const std::size_t n = mesh.positions.size();
    std::vector<Vec3f> tan(n, Vec3f::Zero()), bit(n, Vec3f::Zero());
    for (const auto& t : mesh.triangles) {
        const Vec3f& p0 = mesh.positions[t[0]];
        const Vec3f e1 = mesh.positions[t[1]] - p0, e2 = mesh.positions[t[2]] - p0;
        const Vec2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]], d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        const float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (!(std::abs(det) > 1e-12f)) continue;
        const float r = 1.0f / det;
        const Vec3f sdir = (e1 * d2.y() - e2 * d1.y()) * r;
        const Vec3f tdir = (e2 * d1.x() - e1 * d2.x()) * r;
        for (int k = 0; k < 3; ++k) {
            tan[t[k]] += sdir;
            bit[t[k]] += tdir;
        }
    }
    std::vector<Eigen::Vector4f> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3f& nn = normals[i];
        Vec3f t = tan[i] - nn * nn.dot(tan[i]);
        if (t.norm() < 1e-8f) {
            // Any perpendicular: cross with the axis least aligned with N.
            const Vec3f axis = std::abs(nn.x()) < 0.9f ? Vec3f::UnitX() : Vec3f::UnitY();
            t = axis - nn * nn.dot(axis);
        }
        t.normalize();
        const float w = nn.cross(t).dot(bit[i]) < 0.0f ? -1.0f : 1.0f;
        out[i] = Eigen::Vector4f(t.x(), t.y(), t.z(), w);
    }
    return out;
}

class GlbBuilder {
  public:
    explicit GlbBuilder(const GlbOptions& options) : options_(options) {
        model_.buffers.emplace_back();
        model_.asset.version = "2.0";
        model_.asset.generator = std::string("headbooth ") + versionString();
        model_.scenes.emplace_back();
        model_.defaultScene = 0;
    }

    // Appends raw bytes as a bufferView (4-byte aligned); target 0 = none (images).
    int addView(const void* data, std::size_t size, int target) {
        auto& buf = model_.buffers[0].data;
        const std::size_t offset = buf.size();
        buf.resize(offset + size);
        std::memcpy(buf.data() + offset, data, size);
        buf.resize((buf.size() + 3) & ~std::size_t(3), 0);
        tinygltf::BufferView view;
        view.buffer = 0;
        view.byteOffset = offset;
        view.byteLength = size;
        if (target != 0) view.target = target;
        model_.bufferViews.push_back(view);
        return static_cast<int>(model_.bufferViews.size() - 1);
    }

    template <typename T>
    int addAccessor(const std::vector<T>& values, int components, int type, int componentType,
                    int target, bool withBounds) {
        const int view = addView(values.data(), values.size() * sizeof(T), target);
        tinygltf::Accessor acc;
        acc.bufferView = view;
        acc.byteOffset = 0;
        acc.componentType = componentType;
        acc.count = values.size() * sizeof(T) / (sizeof(float) * components);
        acc.type = type;
        if (withBounds) {
            // Exact float32 bounds: the validator compares them with the data.
            const auto* f = reinterpret_cast<const float*>(values.data());
            std::vector<double> lo(components, std::numeric_limits<double>::infinity());
            std::vector<double> hi(components, -std::numeric_limits<double>::infinity());
            for (std::size_t i = 0; i < acc.count; ++i)
                for (int c = 0; c < components; ++c) {
                    lo[c] = std::min<double>(lo[c], f[i * components + c]);
                    hi[c] = std::max<double>(hi[c], f[i * components + c]);
                }
            acc.minValues = lo;
            acc.maxValues = hi;
        }
        model_.accessors.push_back(acc);
        return static_cast<int>(model_.accessors.size() - 1);
    }

    int addTexture(const std::vector<std::uint8_t>& encoded, TextureFormat format,
                   const std::string& name) {
        tinygltf::Image img;
        img.name = name;
        img.mimeType = mimeType(format);
        img.bufferView = addView(encoded.data(), encoded.size(), 0);
        model_.images.push_back(img);
        if (model_.samplers.empty()) {
            tinygltf::Sampler s;
            s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
            s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
            // An atlas: clamping keeps mip-mapped lookups at the border from wrapping across.
            s.wrapS = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
            s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
            model_.samplers.push_back(s);
        }
        tinygltf::Texture tex;
        tex.sampler = 0;
        tex.source = static_cast<int>(model_.images.size() - 1);
        model_.textures.push_back(tex);
        return static_cast<int>(model_.textures.size() - 1);
    }

    Result<void> addMesh(const MeshInput& in, const std::vector<std::uint8_t>* baseColorBytes,
                         const std::vector<std::uint8_t>* normalBytes) {
        const Mesh& mesh = *in.mesh;
        const std::size_t n = mesh.positions.size();
        const float s = static_cast<float>(options_.metresPerUnit);

        std::vector<Vec3f> normals = mesh.normals;
        if (normals.empty()) {
            Mesh copy;
            copy.positions = mesh.positions;
            copy.triangles = mesh.triangles;
            copy.recomputeNormals();
            normals = std::move(copy.normals);
        }
        for (std::size_t i = 0; i < n; ++i) {
            const float len = normals[i].norm();
            if (!(len > 1e-6f))
                return makeError(Errc::BadNormal, in.name + ": vertex " + std::to_string(i) +
                                                      " has a zero-length normal");
            normals[i] /= len;  // the validator demands unit length (±0.0005)
        }

        std::vector<Vec3f> positions(n);
        for (std::size_t i = 0; i < n; ++i) positions[i] = mesh.positions[i] * s;

        tinygltf::Primitive prim;
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        prim.attributes["POSITION"] =
            addAccessor(positions, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT,
                        TINYGLTF_TARGET_ARRAY_BUFFER, true);
        prim.attributes["NORMAL"] =
            addAccessor(normals, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT,
                        TINYGLTF_TARGET_ARRAY_BUFFER, false);
        const bool hasUvs = !mesh.uvs.empty();
        if (hasUvs) {
            std::vector<Vec2f> uvs(n);
            for (std::size_t i = 0; i < n; ++i)
                uvs[i] = Vec2f(mesh.uvs[i].x(), 1.0f - mesh.uvs[i].y());
            prim.attributes["TEXCOORD_0"] =
                addAccessor(uvs, 2, TINYGLTF_TYPE_VEC2, TINYGLTF_COMPONENT_TYPE_FLOAT,
                            TINYGLTF_TARGET_ARRAY_BUFFER, false);
        }
        if (normalBytes != nullptr && hasUvs && options_.writeTangents) {
            const auto tangents = computeTangents(mesh, normals);
            prim.attributes["TANGENT"] =
                addAccessor(tangents, 4, TINYGLTF_TYPE_VEC4, TINYGLTF_COMPONENT_TYPE_FLOAT,
                            TINYGLTF_TARGET_ARRAY_BUFFER, false);
        }
        {
            std::vector<std::uint32_t> idx;
            idx.reserve(mesh.triangles.size() * 3);
            for (const auto& t : mesh.triangles)
                for (int k = 0; k < 3; ++k) idx.push_back(static_cast<std::uint32_t>(t[k]));
            const int view =
                addView(idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
            tinygltf::Accessor acc;
            acc.bufferView = view;
            acc.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
            acc.count = idx.size();
            acc.type = TINYGLTF_TYPE_SCALAR;
            model_.accessors.push_back(acc);
            prim.indices = static_cast<int>(model_.accessors.size() - 1);
        }

        tinygltf::Material mat;
        mat.name = in.name + "_material";
        mat.pbrMetallicRoughness.metallicFactor = options_.metallic;
        mat.pbrMetallicRoughness.roughnessFactor = options_.roughness;
        if (baseColorBytes != nullptr)
            mat.pbrMetallicRoughness.baseColorTexture.index =
                addTexture(*baseColorBytes, options_.baseColor.format, in.name + "_base_color");
        if (normalBytes != nullptr) {
            mat.normalTexture.index =
                addTexture(*normalBytes, options_.normalMap.format, in.name + "_normal");
            mat.normalTexture.scale = 1.0;
        }
        model_.materials.push_back(mat);
        prim.material = static_cast<int>(model_.materials.size() - 1);

        tinygltf::Mesh gm;
        gm.name = in.name;
        gm.primitives.push_back(prim);
        model_.meshes.push_back(gm);

        tinygltf::Node node;
        node.name = in.name;
        node.mesh = static_cast<int>(model_.meshes.size() - 1);
        tinygltf::Value::Object extras;
        extras[kRoleKey] = tinygltf::Value(in.role);
        if (!options_.sessionId.empty()) extras["session_id"] = tinygltf::Value(options_.sessionId);
        node.extras = tinygltf::Value(extras);
        model_.nodes.push_back(node);
        model_.scenes[0].nodes.push_back(static_cast<int>(model_.nodes.size() - 1));
        return {};
    }

    Result<std::vector<std::uint8_t>> finish(const std::string& sceneName) {
        model_.scenes[0].name = sceneName;
        tinygltf::Value::Object extras;
        extras["generator"] = tinygltf::Value(std::string("headbooth"));
        extras["pipeline_version"] = tinygltf::Value(std::string(versionString()));
        extras["git_revision"] = tinygltf::Value(std::string(gitRevision()));
        if (!options_.sessionId.empty()) extras["session_id"] = tinygltf::Value(options_.sessionId);
        extras["source_frame"] = tinygltf::Value(
            std::string("headbooth head frame (mm, +Y up, +Z out of the face) scaled to metres"));
        model_.asset.extras = tinygltf::Value(extras);
        model_.buffers[0].data.shrink_to_fit();

        std::ostringstream out(std::ios::binary);
        tinygltf::TinyGLTF gltf;
        if (!gltf.WriteGltfSceneToStream(&model_, out, false, true))
            return makeError(Errc::EncodeFailed, "tinygltf could not serialise the glTF model");
        const std::string bytes = out.str();
        return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
    }

  private:
    const GlbOptions& options_;
    tinygltf::Model model_;
};

Result<void> checkMesh(const MeshInput& in, bool textured) {
    if (in.mesh == nullptr) return makeError(Errc::EmptyMesh, in.name + ": no mesh");
    if (auto r = in.mesh->validate(); !r)
        return makeError(r.error().code, in.name + " mesh: " + r.error().message);
    if (textured && in.mesh->uvs.empty())
        return makeError(Errc::NoUvs,
                         in.name + " mesh: a texture was given but the mesh has no UVs");
    if (in.mesh->positions.size() > std::numeric_limits<std::uint32_t>::max())
        return makeError(Errc::TooLarge, in.name + " mesh: too many vertices for 32-bit indices");
    return {};
}

std::string eyeName(const std::string& base, const Mesh& eye, std::size_t index,
                    std::size_t count) {
    if (count > 2) return base + "_eye_" + std::to_string(index);
    // +X is the subject's left (DESIGN.md §3).
    double x = 0;
    for (const auto& p : eye.positions) x += p.x();
    return base + (x > 0 ? "_eye_left" : "_eye_right");
}

// ---------------------------------------------------------------------------------------------
// Reading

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
            return makeError(Errc::CorruptGlb,
                             what + ": accessor " + std::to_string(index) + " does not exist");
        const auto& acc = model.accessors[index];
        if (acc.sparse.isSparse)
            return makeError(Errc::Unsupported, what + ": sparse accessors are not supported");
        AccessorReader r;
        r.count_ = acc.count;
        r.componentType_ = acc.componentType;
        r.normalized_ = acc.normalized;
        r.components_ = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
        const int csize =
            tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(acc.componentType));
        if (r.components_ <= 0 || csize <= 0)
            return makeError(Errc::CorruptGlb, what + ": accessor has an invalid type");
        r.componentSize_ = static_cast<std::size_t>(csize);
        if (acc.count == 0) return r;
        if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(model.bufferViews.size()))
            return makeError(Errc::CorruptGlb, what + ": accessor has no valid bufferView");
        const auto& view = model.bufferViews[acc.bufferView];
        if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
            return makeError(Errc::CorruptGlb, what + ": bufferView refers to a missing buffer");
        const auto& buf = model.buffers[view.buffer].data;
        const std::size_t elem = r.componentSize_ * r.components_;
        r.stride_ = view.byteStride != 0 ? view.byteStride : elem;
        // Overflow-safe bounds: counts and offsets come from an untrusted file.
        if (r.stride_ < elem || view.byteOffset > buf.size() ||
            view.byteLength > buf.size() - view.byteOffset || acc.byteOffset > view.byteLength ||
            view.byteLength - acc.byteOffset < elem ||
            (view.byteLength - acc.byteOffset - elem) / r.stride_ < acc.count - 1)
            return makeError(Errc::CorruptGlb,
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
    if (pos == prim.attributes.end()) return makeError(Errc::CorruptGlb, what + ": no POSITION");
    auto P = AccessorReader::open(ctx.model, pos->second, what + " POSITION");
    if (!P) return P.error();
    if (P->components() != 3 || !P->isFloat())
        return makeError(Errc::CorruptGlb, what + ": POSITION must be float VEC3");
    const std::size_t n = P->count();
    const std::size_t base = out.positions.size();

    std::optional<AccessorReader> N, T;
    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
        auto r = AccessorReader::open(ctx.model, it->second, what + " NORMAL");
        if (!r) return r.error();
        if (r->components() != 3 || r->count() != n)
            return makeError(Errc::CorruptGlb, what + ": NORMAL does not match POSITION");
        N = *r;
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
        auto r = AccessorReader::open(ctx.model, it->second, what + " TEXCOORD_0");
        if (!r) return r.error();
        if (r->components() != 2 || r->count() != n)
            return makeError(Errc::CorruptGlb, what + ": TEXCOORD_0 does not match POSITION");
        T = *r;
    }
    // Seam bookkeeping across primitives: all merged primitives must agree on having UVs and
    // normals, otherwise the merged mesh would have partial attributes.
    if (base > 0 && (N.has_value() != anyNormals || T.has_value() != anyUvs))
        return makeError(Errc::Unsupported,
                         what + ": primitives differ in NORMAL/TEXCOORD_0 presence");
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
                return makeError(Errc::CorruptGlb, what + ": index " + std::to_string(k) +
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
            return makeError(Errc::CorruptGlb, what + ": indices must be unsigned integer scalars");
        if (I->count() % 3 != 0)
            return makeError(Errc::CorruptGlb, what + ": index count is not a multiple of 3");
        for (std::size_t f = 0; f + 2 < I->count(); f += 3)
            if (auto r = addTri(I->index(f), I->index(f + 1), I->index(f + 2)); !r) return r;
    } else {
        if (n % 3 != 0)
            return makeError(Errc::CorruptGlb, what + ": vertex count is not a multiple of 3");
        for (std::size_t f = 0; f + 2 < n; f += 3)
            if (auto r = addTri(f, f + 1, f + 2); !r) return r;
    }
    return {};
}

Result<Image8> readTexture(const ReadContext& ctx, int textureIndex, const std::string& what) {
    const auto& m = ctx.model;
    if (textureIndex < 0 || textureIndex >= static_cast<int>(m.textures.size()))
        return makeError(Errc::CorruptGlb,
                         what + ": texture " + std::to_string(textureIndex) + " does not exist");
    const int source = m.textures[textureIndex].source;
    if (source < 0 || source >= static_cast<int>(m.images.size()))
        return makeError(Errc::CorruptGlb, what + ": texture has no valid image");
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
            return makeError(Errc::CorruptGlb, what + ": image bufferView runs past its buffer");
        bytes = m.buffers[view.buffer].data.data() + view.byteOffset;
        size = view.byteLength;
    } else {
        return makeError(Errc::CorruptGlb, what + ": image has no data");
    }
    // Size check from the header before decoding a hostile 100k × 100k image.
    int w = 0, h = 0;
    if (size >= 24 && bytes[0] == 0x89 && bytes[1] == 'P') {
        w = (bytes[16] << 24) | (bytes[17] << 16) | (bytes[18] << 8) | bytes[19];
        h = (bytes[20] << 24) | (bytes[21] << 16) | (bytes[22] << 8) | bytes[23];
        if (static_cast<std::int64_t>(w) * h > ctx.options.maxTexturePixels)
            return makeError(Errc::TooLarge, what + ": " + std::to_string(w) + "x" +
                                                 std::to_string(h) +
                                                 " texture is over the pixel limit");
    }
    return decodeTexture(bytes, size, ctx.source + ": " + what);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

namespace {

Result<void> checkOptions(const GlbOptions& options) {
    if (!(options.metresPerUnit > 0) || !std::isfinite(options.metresPerUnit))
        return makeError(Errc::BadOption, "glb: metresPerUnit must be a positive number");
    if (!(options.roughness >= 0 && options.roughness <= 1) ||
        !(options.metallic >= 0 && options.metallic <= 1))
        return makeError(Errc::BadOption, "glb: metallic and roughness must be within 0..1");
    return {};
}

std::vector<MeshInput> meshInputs(const core::HeadModel& head) {
    const std::string name = head.name.empty() ? "head" : head.name;
    std::vector<MeshInput> inputs;
    inputs.push_back({name, "head", &head.mesh, &head.texture, &head.normalMap});
    for (std::size_t i = 0; i < head.eyes.size(); ++i) {
        const Image8* tex = i < head.eyeTextures.size() ? &head.eyeTextures[i] : nullptr;
        inputs.push_back(
            {eyeName(name, head.eyes[i], i, head.eyes.size()), "eye", &head.eyes[i], tex, nullptr});
    }
    return inputs;
}

// A texture counts as present when it has pixel data or claims a size; encodeTexture then rejects
// the inconsistent ones ("no texture" is a default-constructed Image8).
bool present(const Image8* img) {
    return img != nullptr && (!img->data.empty() || img->width != 0 || img->height != 0);
}

}  // namespace

Result<EncodedTextures> encodeTextures(const core::HeadModel& head, const GlbOptions& options) {
    const auto inputs = meshInputs(head);
    EncodedTextures out;
    out.eyes.resize(head.eyes.size());
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        const auto& in = inputs[i];
        std::future<Result<std::vector<std::uint8_t>>> normalJob;
        const bool wantNormal = present(in.normalMap);
        if (wantNormal) {
            auto job = [&in, &options]() {
                return encodeTexture(*in.normalMap, options.normalMap, in.name + " normal map");
            };
            normalJob = std::async(
                options.parallelEncode ? std::launch::async : std::launch::deferred, job);
        }
        std::vector<std::uint8_t>& base = i == 0 ? out.baseColor : out.eyes[i - 1];
        if (present(in.baseColor)) {
            auto r = encodeTexture(*in.baseColor, options.baseColor, in.name + " base colour");
            if (!r) {
                if (normalJob.valid()) normalJob.wait();
                return r.error();
            }
            base = std::move(r.value());
        }
        if (wantNormal) {
            auto r = normalJob.get();
            if (!r) return r.error();
            out.normalMap = std::move(r.value());
        }
    }
    return out;
}

Result<std::vector<std::uint8_t>> encodeGlb(const core::HeadModel& head,
                                            const EncodedTextures& textures,
                                            const GlbOptions& options) {
    if (auto r = checkOptions(options); !r) return r.error();
    const auto inputs = meshInputs(head);
    if (!textures.eyes.empty() && textures.eyes.size() != head.eyes.size())
        return makeError(Errc::BadTexture, "glb: " + std::to_string(textures.eyes.size()) +
                                               " encoded eye textures for " +
                                               std::to_string(head.eyes.size()) + " eyes");
    GlbBuilder builder(options);
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        const std::vector<std::uint8_t>* base =
            i == 0 ? &textures.baseColor
                   : (i - 1 < textures.eyes.size() ? &textures.eyes[i - 1] : nullptr);
        const std::vector<std::uint8_t>* normal = i == 0 ? &textures.normalMap : nullptr;
        if (base != nullptr && base->empty()) base = nullptr;
        if (normal != nullptr && normal->empty()) normal = nullptr;
        if (auto r = checkMesh(inputs[i], base != nullptr || normal != nullptr); !r)
            return r.error();
        if (auto r = builder.addMesh(inputs[i], base, normal); !r) return r.error();
    }
    return builder.finish(inputs[0].name);
}

Result<std::vector<std::uint8_t>> encodeGlb(const core::HeadModel& head,
                                            const GlbOptions& options) {
    if (auto r = checkOptions(options); !r) return r.error();
    // Check the meshes before spending time on the textures.
    for (const auto& in : meshInputs(head))
        if (auto r = checkMesh(in, present(in.baseColor) || present(in.normalMap)); !r)
            return r.error();
    auto textures = encodeTextures(head, options);
    if (!textures) return textures.error();
    return encodeGlb(head, textures.value(), options);
}

Result<void> writeGlb(const std::string& path, const core::HeadModel& head,
                      const GlbOptions& options, const FileOps& ops) {
    auto bytes = encodeGlb(head, options);
    if (!bytes) return makeError(bytes.error().code, path + ": " + bytes.error().message);
    return writeFileAtomically(path, bytes->data(), bytes->size(), ops);
}

Result<void> writeGlb(const std::string& path, const core::Mesh& mesh,
                      const core::Image8& baseColor, const core::Image8& normalMap,
                      const GlbOptions& options, const std::string& name) {
    // HeadModel owns its parts; copying the mesh is cheap next to image encoding, but skip
    // copying pixels we do not have.
    core::HeadModel head;
    head.name = name;
    head.mesh = mesh;
    if (!baseColor.empty()) head.texture = baseColor;
    if (!normalMap.empty()) head.normalMap = normalMap;
    return writeGlb(path, head, options);
}

Result<core::HeadModel> decodeGlb(const std::uint8_t* data, std::size_t size,
                                  const std::string& sourceName, const GlbReadOptions& options) {
    if (data == nullptr || size == 0)
        return makeError(Errc::CorruptGlb, sourceName + ": empty file");
    if (size > std::numeric_limits<unsigned int>::max())
        return makeError(Errc::TooLarge, sourceName + ": file over 4 GiB");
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
        return makeError(Errc::CorruptGlb, sourceName + ": not a valid glTF file: " + err);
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
            return makeError(Errc::CorruptGlb, sourceName + ": invalid node hierarchy");
        const auto& node = model.nodes[item.node];
        const Eigen::Matrix4d world = item.parent * nodeMatrix(node);
        if (node.mesh >= 0) {
            if (node.mesh >= static_cast<int>(model.meshes.size()))
                return makeError(Errc::CorruptGlb, sourceName + ": node '" + node.name +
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
        return makeError(Errc::EmptyMesh, sourceName + ": the file has no triangle mesh");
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
    if (!fs::is_regular_file(path, ec)) return makeError(Errc::NotFound, path + ": no such file");
    std::ifstream in(path, std::ios::binary);
    if (!in) return makeError(Errc::NotFound, path + ": cannot open for reading");
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    if (bytes.empty()) return makeError(Errc::CorruptGlb, path + ": the file is empty (0 bytes)");
    return decodeGlb(bytes.data(), bytes.size(), path, options);
}

}  // namespace headbooth::pipeline::exporter
