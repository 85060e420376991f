#include "headbooth/pipeline/synth/render.h"

#include <algorithm>
#include <cmath>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/synth/random.h"
#include "parallel.h"

namespace headbooth::pipeline::synth {

namespace {

// Bilinear lookup at UV (mesh.h: texel (i, j) covers u ∈ [i/W, (i+1)/W), row 0 is v = 1; texel
// centres at ((i + 0.5)/W, 1 − (j + 0.5)/H)), clamped at the atlas border.
Rgb sampleBilinear(const core::Image8& tex, const Eigen::Vector2f& uv) {
    const float x = uv.x() * static_cast<float>(tex.width) - 0.5f;
    const float y = (1.0f - uv.y()) * static_cast<float>(tex.height) - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y);
    const float ax = x - fx, ay = y - fy;
    const int x0 = std::clamp(static_cast<int>(fx), 0, tex.width - 1);
    const int y0 = std::clamp(static_cast<int>(fy), 0, tex.height - 1);
    const int x1 = std::clamp(static_cast<int>(fx) + 1, 0, tex.width - 1);
    const int y1 = std::clamp(static_cast<int>(fy) + 1, 0, tex.height - 1);
    Rgb c;
    for (int k = 0; k < 3; ++k) {
        const float top = tex.at(x0, y0, k) + ax * (tex.at(x1, y0, k) - tex.at(x0, y0, k));
        const float bot = tex.at(x0, y1, k) + ax * (tex.at(x1, y1, k) - tex.at(x0, y1, k));
        c[k] = (top + ay * (bot - top)) / 255.0f;
    }
    return c;
}

core::View supersampled(const core::View& v, int s) {
    // Sub-sample X of the big image sits at (X + 0.5)/s − 0.5 in the original pixel grid, so
    // X = s·x + (s − 1)/2 for an original coordinate x.
    core::View big = v;
    big.width = v.width * s;
    big.height = v.height * s;
    const double off = (s - 1) * 0.5;
    big.scale = v.scale * s;
    big.fx = v.fx * s;
    big.fy = v.fy * s;
    big.cx = v.cx * s + off;
    big.cy = v.cy * s + off;
    return big;
}

}  // namespace

RenderLayers renderLayers(const core::Mesh& mesh, const core::Image8& texture,
                          const core::View& view, double flashDistanceMm,
                          const RenderOptions& options) {
    const int s = std::max(1, options.supersample);
    const core::View big = supersampled(view, s);
    core::RasterOptions ro;
    ro.threads = options.threads;
    const core::ViewBuffer buf = core::rasterizeView(mesh, big, ro);

    RenderLayers L;
    L.width = view.width;
    L.height = view.height;
    const std::size_t n = static_cast<std::size_t>(view.width) * view.height;
    L.albedo.assign(n, Rgb::Zero());
    L.lit.assign(n, Rgb::Zero());
    L.coverage.assign(n, 0.0f);
    const float inv = 1.0f / static_cast<float>(s * s);
    const bool pinhole = view.projection == core::Projection::Pinhole;
    const Eigen::Vector3d toCamOrtho = view.directionToCamera(Eigen::Vector3d::Zero());
    const Eigen::Vector3d camCentre = view.centre();

    detail::parallelRows(view.height, options.threads, [&](int y) {
        for (int x = 0; x < view.width; ++x) {
            Rgb a = Rgb::Zero(), l = Rgb::Zero();
            int covered = 0;
            for (int sy = 0; sy < s; ++sy)
                for (int sx = 0; sx < s; ++sx) {
                    const int X = x * s + sx, Y = y * s + sy;
                    const std::int32_t t = buf.triangleAt(X, Y);
                    if (t == core::kNoTriangle) continue;
                    const core::Triangle& tri = mesh.triangles[static_cast<std::size_t>(t)];
                    const Eigen::Vector2f& b = buf.baryAt(X, Y);
                    const float b0 = 1 - b.x() - b.y();
                    const auto ia = static_cast<std::size_t>(tri[0]),
                               ib = static_cast<std::size_t>(tri[1]),
                               ic = static_cast<std::size_t>(tri[2]);
                    const Eigen::Vector2f uv =
                        b0 * mesh.uvs[ia] + b.x() * mesh.uvs[ib] + b.y() * mesh.uvs[ic];
                    const Eigen::Vector3f nrm = (b0 * mesh.normals[ia] + b.x() * mesh.normals[ib] +
                                                 b.y() * mesh.normals[ic])
                                                    .normalized();
                    double falloff = 1.0;
                    Eigen::Vector3d toCam = toCamOrtho;
                    if (pinhole) {
                        const Eigen::Vector3d p =
                            (b0 * mesh.positions[ia] + b.x() * mesh.positions[ib] +
                             b.y() * mesh.positions[ic])
                                .cast<double>();
                        const Eigen::Vector3d d = camCentre - p;
                        const double dist = d.norm();
                        toCam = d / dist;
                        falloff = (flashDistanceMm / dist) * (flashDistanceMm / dist);
                    }
                    const float cosine = std::max(0.0f, nrm.dot(toCam.cast<float>()));
                    const Rgb alb = sampleBilinear(texture, uv);
                    a += alb;
                    l += alb * (cosine * static_cast<float>(falloff));
                    ++covered;
                }
            const std::size_t i = static_cast<std::size_t>(y) * view.width + x;
            L.albedo[i] = a * inv;
            L.lit[i] = l * inv;
            L.coverage[i] = static_cast<float>(covered) * inv;
        }
    });
    return L;
}

core::ImageF compose(const RenderLayers& layers, const Backdrop& bd, const LightSetup& light) {
    core::ImageF img(layers.width, layers.height, 3);
    const float w = static_cast<float>(layers.width), h = static_cast<float>(layers.height);
    const float diag2 = 0.25f * (w * w + h * h);
    for (int y = 0; y < layers.height; ++y)
        for (int x = 0; x < layers.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * layers.width + x;
            // Backdrop albedo: vertical gradient, soft blotches at a few scales.
            const float fy = static_cast<float>(y) / h;
            const double sc = 1.0 / std::max(w, h);
            const float blot =
                static_cast<float>(fbm(bd.seed, x * sc * 6.0, y * sc * 6.0, 4) - 0.5);
            const Rgb wall =
                bd.colour * ((1.0f - bd.gradient * fy) * (1.0f + 2.0f * bd.blotches * blot));
            const float dx = static_cast<float>(x) - 0.5f * w,
                        dy = static_cast<float>(y) - 0.5f * h;
            const float spot = bd.flashShare * std::exp(-(dx * dx + dy * dy) / (1.2f * diag2));
            const Rgb back = wall.cwiseProduct(light.ambient + light.flash * spot);
            const Rgb subject = layers.albedo[i].cwiseProduct(light.ambient) +
                                layers.lit[i].cwiseProduct(light.flash);
            const Rgb v = 255.0f * (subject + (1.0f - layers.coverage[i]) * back);
            for (int k = 0; k < 3; ++k) img.at(x, y, k) = v[k];
        }
    return img;
}

core::Image8 expose(const core::ImageF& image, const SensorNoise& noise, std::uint64_t seed) {
    core::Image8 out(image.width, image.height, image.channels);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            for (int k = 0; k < image.channels; ++k) {
                const float v = image.at(x, y, k);
                const std::int64_t key = (static_cast<std::int64_t>(y) * image.width + x) * 4 + k;
                // Box–Muller from two hashed uniforms: order-independent and portable.
                double u1 = hashUnit(seed, key, 1);
                const double u2 = hashUnit(seed, key, 2);
                if (u1 < 1e-300) u1 = 1e-300;
                const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
                const float sigma = std::sqrt(noise.readSigma * noise.readSigma +
                                              noise.shotGain * std::max(0.0f, v));
                const float noisy = v + sigma * static_cast<float>(g);
                out.at(x, y, k) =
                    static_cast<std::uint8_t>(std::clamp(std::lround(noisy), 0L, 255L));
            }
    return out;
}

}  // namespace headbooth::pipeline::synth
