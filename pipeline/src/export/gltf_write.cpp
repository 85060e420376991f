// glTF 2.0 binary writer on Debian's tinygltf (shared library: the implementation and its
// stb/nlohmann dependencies live in libtinygltf.so, so no TINYGLTF_IMPLEMENTATION here).
#include "headbooth/pipeline/export/gltf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <optional>
#include <sstream>

#include <tiny_gltf.h>
#include <Eigen/Geometry>

#include "gltf_internal.h"
#include "headbooth/config/version.h"

namespace headbooth::pipeline::exporter {

using core::Image8;
using core::Mesh;
using core::Vec2f;
using core::Vec3f;
using detail::kRoleKey;

namespace {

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
    // +X is the subject's left (docs/architecture.md §3).
    double x = 0;
    for (const auto& p : eye.positions) x += p.x();
    return base + (x > 0 ? "_eye_left" : "_eye_right");
}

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

}  // namespace headbooth::pipeline::exporter
