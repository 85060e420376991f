#pragma once
// Shared fixture: one headless surface + renderer per test suite (context creation costs ~50 ms).

#include <cstdlib>
#include <memory>

#include <gtest/gtest.h>

#include "headbooth/display/renderer.h"
#include "headbooth/display/surface.h"

namespace headbooth::test {

struct Gl {
    std::unique_ptr<display::Surface> surface;
    std::unique_ptr<display::Renderer> renderer;
};

inline Gl makeGl(int w, int h, const display::RendererOptions& options = {}) {
    display::SurfaceOptions so;
    so.width = w;
    so.height = h;
    auto s = display::createSurface("headless", so);
    EXPECT_TRUE(s.ok()) << s.error().code << ": " << s.error().message;
    if (!s) return {};
    auto r = display::Renderer::create(options);
    EXPECT_TRUE(r.ok()) << r.error().code << ": " << r.error().message;
    if (!r) return {};
    return {std::move(*s), std::move(*r)};
}

inline display::RenderTarget targetOf(const display::Surface& s) {
    return {s.framebuffer(), s.width(), s.height()};
}

}  // namespace headbooth::test
