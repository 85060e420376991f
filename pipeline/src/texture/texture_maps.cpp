#include "headbooth/pipeline/texture/texture_maps.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "headbooth/pipeline/texture/filters.h"

namespace headbooth::pipeline::texture {

void parallelRows(int count, int threads, const std::function<void(int, int)>& body) {
    if (count <= 0) return;
    int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
    n = std::clamp(n, 1, count);
    if (n == 1) {
        body(0, count);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(n - 1);
    const int chunk = (count + n - 1) / n;
    for (int t = 1; t < n; ++t) {
        const int b = t * chunk, e = std::min(count, b + chunk);
        if (b < e) pool.emplace_back(body, b, e);
    }
    body(0, std::min(count, chunk));
    for (auto& th : pool) th.join();
}

Image8 toImage8(const ImageF& image) {
    Image8 out(image.width, image.height, image.channels);
    for (std::size_t i = 0; i < image.data.size(); ++i)
        out.data[i] =
            static_cast<std::uint8_t>(std::clamp(std::lround(image.data[i] * 255.f), 0L, 255L));
    return out;
}

ImageF toImageF(const Image8& image) {
    ImageF out(image.width, image.height, image.channels);
    for (std::size_t i = 0; i < image.data.size(); ++i) out.data[i] = image.data[i] / 255.f;
    return out;
}

void visualFilter(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                  ImageF& filtered, Plane& valid, int threads) {
    const int W = colour.width, H = colour.height, C = colour.channels;
    filtered = ImageF(W, H, C);
    valid = Plane(W, H, 0.f);
    parallelRows(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < W; ++x) {
                if (mask.at(x, y) <= 0) continue;
                float acc[4] = {0, 0, 0, 0};
                float wsum = 0;
                for (int j = -1; j <= 1; ++j) {
                    const int yy = y + j;
                    if (yy < 0 || yy >= H) continue;
                    for (int i = -1; i <= 1; ++i) {
                        const int xx = x + i;
                        if (xx < 0 || xx >= W || mask.at(xx, yy) <= 0) continue;
                        const float k = v[(j + 1) * 3 + (i + 1)];
                        wsum += k;
                        const float* p = &colour.at(xx, yy, 0);
                        for (int c = 0; c < C && c < 4; ++c) acc[c] += k * p[c];
                    }
                }
                if (wsum <= 0) continue;
                for (int c = 0; c < C && c < 4; ++c) filtered.at(x, y, c) = acc[c] / wsum;
                valid.at(x, y) = 1.f;
            }
    });
}

}  // namespace headbooth::pipeline::texture
