#include "headbooth/pipeline/synth/render.h"

#include <algorithm>
#include <cmath>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/synth/random.h"
#include "headbooth/parallel.h"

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

    parallelForEach(view.height, options.threads, [&](int y) {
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
    }, 1);
    return L;
}

// Shading of a hanging curtain's vertical folds at pixel (x, y): 1 on the crests, 1 − folds in
// the troughs; the fold phase wanders with low-frequency noise along x (irregular spacing) and
// slowly along y (folds are not perfectly vertical).
namespace {

float curtainShade(const Backdrop& bd, int x, int y, int width) {
    if (bd.folds <= 0.0f) return 1.0f;
    const double period = std::max(4.0, static_cast<double>(bd.foldPeriod) * width);
    const double u =
        x / period +
        1.5 * (fbm(bd.seed ^ 0xF01Du, x / (2.0 * period), y / (8.0 * period), 2) - 0.5);
    const double c = 0.5 + 0.5 * std::cos(2.0 * M_PI * u);
    return static_cast<float>(1.0 - bd.folds * c * c);
}

}  // namespace

core::ImageF backdropAlbedo(int width, int height, const Backdrop& bd) {
    core::ImageF img(width, height, 3);
    const float h = static_cast<float>(height);
    const double sc = 6.0 / std::max(width, height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            // Vertical gradient and soft blotches at a few scales: a painted studio wall.
            const float fy = static_cast<float>(y) / h;
            const float blot = static_cast<float>(fbm(bd.seed, x * sc, y * sc, 3) - 0.5);
            const Rgb wall =
                bd.colour * ((1.0f - bd.gradient * fy) * (1.0f + 2.0f * bd.blotches * blot) *
                             curtainShade(bd, x, y, width));
            for (int k = 0; k < 3; ++k) img.at(x, y, k) = wall[k];
        }
    return img;
}

core::ImageF compose(const RenderLayers& layers, const core::ImageF& wall, const Backdrop& bd,
                     const LightSetup& light) {
    core::ImageF img(layers.width, layers.height, 3);
    const float w = static_cast<float>(layers.width), h = static_cast<float>(layers.height);
    const float diag2 = 0.25f * (w * w + h * h);
    for (int y = 0; y < layers.height; ++y)
        for (int x = 0; x < layers.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * layers.width + x;
            const float dx = static_cast<float>(x) - bd.spotX * w,
                        dy = static_cast<float>(y) - bd.spotY * h;
            const float spot =
                bd.flashShare * std::exp(-(dx * dx + dy * dy) / (bd.spotWidth * diag2));
            const Rgb albedoWall(wall.at(x, y, 0), wall.at(x, y, 1), wall.at(x, y, 2));
            const Rgb back = albedoWall.cwiseProduct(light.ambient + light.flash * spot);
            const Rgb subject = layers.albedo[i].cwiseProduct(light.ambient) +
                                layers.lit[i].cwiseProduct(light.flash);
            const Rgb v = 255.0f * (subject + (1.0f - layers.coverage[i]) * back);
            for (int k = 0; k < 3; ++k) img.at(x, y, k) = v[k];
        }
    return img;
}

core::ImageF compose(const RenderLayers& layers, const Backdrop& bd, const LightSetup& light) {
    return compose(layers, backdropAlbedo(layers.width, layers.height, bd), bd, light);
}

core::Image8 expose(const core::ImageF& image, const SensorNoise& noise, std::uint64_t seed) {
    core::Image8 out(image.width, image.height, image.channels);
    const float read2 = noise.readSigma * noise.readSigma;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            for (int k = 0; k < image.channels; ++k) {
                const float v = image.at(x, y, k);
                const std::uint64_t key =
                    (static_cast<std::uint64_t>(y) * static_cast<std::uint64_t>(image.width) +
                     static_cast<std::uint64_t>(x)) *
                        4u +
                    static_cast<std::uint64_t>(k);
                // Irwin–Hall: the sum of four 16-bit uniforms of one hash, scaled to unit
                // variance, is Gaussian to within 1 % over ±2.5σ — cheap and portable.
                const std::uint64_t h = hash64(seed ^ hash64(key));
                const double sum = static_cast<double>((h & 0xFFFF) + ((h >> 16) & 0xFFFF) +
                                                       ((h >> 32) & 0xFFFF) + (h >> 48)) /
                                   65536.0;
                const double g = (sum - 2.0) * 1.7320508075688772;
                const float sigma = std::sqrt(read2 + noise.shotGain * std::max(0.0f, v));
                const float noisy = v + sigma * static_cast<float>(g);
                out.at(x, y, k) =
                    static_cast<std::uint8_t>(std::clamp(std::lround(noisy), 0L, 255L));
            }
    return out;
}

}  // namespace headbooth::pipeline::synth
