#include "headbooth/display/contact_sheet.h"

#include <algorithm>

namespace headbooth::display {

using pipeline::core::Image8;

namespace {
/// Box-filters an RGB image down by an integer factor.
Image8 shrink(const Image8& img, int factor) {
    if (factor <= 1) return img;
    Image8 out(img.width / factor, img.height / factor, 3);
    const int n = factor * factor;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int k = 0; k < 3; ++k) {
                int sum = 0;
                for (int dy = 0; dy < factor; ++dy)
                    for (int dx = 0; dx < factor; ++dx)
                        sum += img.at(x * factor + dx, y * factor + dy, k);
                out.at(x, y, k) = static_cast<std::uint8_t>(sum / n);
            }
    return out;
}
}  // namespace

Result<Image8> renderContactSheet(Renderer& renderer, Surface& surface,
                                  const ContactSheetOptions& o) {
    const int views = std::max(1, o.views), cols = std::clamp(o.columns, 1, views);
    const int rows = (views + cols - 1) / cols, factor = std::max(1, o.shrink);
    const int w = surface.width(), h = surface.height();
    const int tw = w / factor, th = h / factor;
    if (tw < 1 || th < 1)
        return makeError(Errc::BadOption, "contact sheet: a " + std::to_string(w) + "x" +
                                              std::to_string(h) + " frame shrunk " +
                                              std::to_string(factor) + "x leaves no pixels");
    const RenderTarget target{surface.framebuffer(), w, h};
    Image8 sheet(tw * cols, th * rows, 3);
    for (int v = 0; v < views; ++v) {
        if (auto r = renderer.renderHead(target, 360.0 * v / views); !r) return r.error();
        auto frame = surface.readFrame();
        if (!frame) return frame.error();
        if (auto r = surface.present(); !r) return r.error();
        const Image8 tile = shrink(*frame, factor);
        const int ox = (v % cols) * tw, oy = (v / cols) * th;
        for (int y = 0; y < th; ++y)
            std::copy_n(tile.row(y), std::size_t(tw) * 3, sheet.row(oy + y) + std::size_t(ox) * 3);
    }
    return sheet;
}

Result<Image8> renderContactSheet(const pipeline::core::HeadModel& model, int width, int height,
                                  const RendererOptions& rendererOptions,
                                  const ContactSheetOptions& o) {
    SurfaceOptions so;
    so.width = width;
    so.height = height;
    auto surface = createSurface("headless", so);
    if (!surface) return surface.error();
    auto renderer = Renderer::create(rendererOptions);
    if (!renderer) return renderer.error();
    if (auto r = (*renderer)->setModel(model); !r) return r.error();
    return renderContactSheet(**renderer, **surface, o);
}

}  // namespace headbooth::display
