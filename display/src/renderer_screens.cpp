#include "renderer_impl.h"

#include <algorithm>
#include <cmath>

namespace headbooth::display {

Result<void> Renderer::renderScreen(const RenderTarget& target, const Screen& screen,
                                    double seconds) {
    Impl& m = *impl_;
    const int w = target.width, h = target.height;
    const float s = float(h) / 720.0f;  // layouts are designed for 1280×720 and scale with height
    const ScreenTexts& t = m.options.texts;
    const Eigen::Vector4f white(1, 1, 1, 1), soft(0.78f, 0.8f, 0.84f, 1),
        accent(1.0f, 0.72f, 0.3f, 1);
    const float maxW = 0.86f * w;
    auto px = [&](float size) { return std::max(8, int(std::lround(size * s))); };

    // The result screen's rows (from the top): the title, the note under it when there is one,
    // the session id and the footer. The head turns in the band between the lowest line above
    // it and the id, framed whole inside it (framing.h), so no text ever sits on the head.
    const int titlePx = px(50), notePx = px(24);
    struct {
        float titleTop = 0, noteTop = 0, idTop = 0, headTop = 0, headBottom = 0;
    } rows;
    if (screen.kind == ScreenKind::Result) {
        rows.titleTop = 24 * s;
        rows.idTop = h - 120 * s;
        const float titleBottom =
            rows.titleTop +
            float(m.bold->wrap(t.resultTitle, titlePx, maxW).size()) * m.bold->lineHeight(titlePx);
        rows.noteTop = titleBottom + 6 * s;
        const float above =
            screen.note.empty()
                ? titleBottom
                : rows.noteTop + float(m.font->wrap(screen.note, notePx, maxW).size()) *
                                     m.font->lineHeight(notePx);
        rows.headTop = above + 10 * s;
        rows.headBottom = rows.idTop - 10 * s;
    }
    if (screen.kind == ScreenKind::Result && m.hasModel) {
        const int top = int(std::ceil(rows.headTop)), bottom = int(rows.headBottom);
        const Band band{h - bottom, std::max(1, bottom - top)};  // GL rows from the bottom
        if (auto r = m.drawHead(target, angleAt(seconds), band); !r) return r;
    } else if (auto r = m.beginFrame(target, false); !r) {
        return r;
    }

    auto previewBox = [&](float top, float bottom, float dim) -> bool {
        if (!m.preview) return false;
        const float boxH = bottom - top, aspect = float(m.previewW) / float(m.previewH);
        float ph = boxH, pw = ph * aspect;
        if (pw > maxW) {
            pw = maxW;
            ph = pw / aspect;
        }
        const float x0 = 0.5f * (w - pw), y0 = top + 0.5f * (boxH - ph);
        m.image(w, h, m.preview.get(), x0, y0, x0 + pw, y0 + ph, m.options.mirrorPreview, dim);
        return true;
    };

    switch (screen.kind) {
        case ScreenKind::Idle: {
            m.textBlock(w, h, *m.bold, t.idleTitle, px(54), 30 * s, maxW, white);
            if (!previewBox(110 * s, h - 120 * s, 1.0f))
                m.textBlock(w, h, *m.font, t.noPreview, px(32), 0.45f * h, maxW, soft);
            m.textBlock(w, h, *m.font, t.idleInstructions, px(36), h - 95 * s, maxW, white);
            break;
        }
        case ScreenKind::Countdown: {
            previewBox(0, float(h), 0.45f);
            const std::string n = std::to_string(std::max(0, screen.countdown));
            m.text(w, h, *m.bold, n, px(320), 0.5f * w, 0.5f * h + 115 * s, white);
            m.textBlock(w, h, *m.font, t.countdownHint, px(36), h - 95 * s, maxW, white);
            break;
        }
        case ScreenKind::Capturing: {
            glClearColor(1, 1, 1, 1);
            glClear(GL_COLOR_BUFFER_BIT);
            break;
        }
        case ScreenKind::Processing: {
            m.textBlock(w, h, *m.bold, t.processingTitle, px(50), 0.3f * h, maxW, white);
            auto it = t.stages.find(screen.stage);
            const std::string label = it != t.stages.end() ? it->second : screen.stage;
            m.textBlock(w, h, *m.font, label, px(34), 0.45f * h, maxW, soft);
            const float bw = 0.6f * w, bh = 26 * s, x0 = 0.5f * (w - bw), y0 = 0.6f * h;
            const float f = float(std::clamp(screen.progress, 0.0, 1.0));
            m.rect(w, h, x0 - 3 * s, y0 - 3 * s, x0 + bw + 3 * s, y0 + bh + 3 * s,
                   Eigen::Vector4f(0.3f, 0.32f, 0.36f, 1));
            m.rect(w, h, x0, y0, x0 + bw, y0 + bh, Eigen::Vector4f(0.12f, 0.13f, 0.15f, 1));
            if (f > 0) m.rect(w, h, x0, y0, x0 + f * bw, y0 + bh, accent);
            break;
        }
        case ScreenKind::Result: {
            m.textBlock(w, h, *m.bold, t.resultTitle, titlePx, rows.titleTop, maxW, white);
            if (!screen.note.empty())
                m.textBlock(w, h, *m.font, screen.note, notePx, rows.noteTop, maxW, soft);
            if (!screen.sessionId.empty())
                m.textBlock(w, h, *m.bold, t.resultIdLabel + " " + screen.sessionId, px(40),
                            rows.idTop, maxW, accent);
            m.textBlock(w, h, *m.font, t.resultFooter, px(28), h - 60 * s, maxW, soft);
            break;
        }
        case ScreenKind::Error: {
            const ErrorText e = errorTextFor(t, screen.errorCode);
            float y = m.textBlock(w, h, *m.bold, e.what, px(52), 0.28f * h, maxW, accent);
            m.textBlock(w, h, *m.font, e.todo, px(38), y + 30 * s, maxW, white);
            std::string d = errcName(screen.errorCode);
            if (!screen.errorDetail.empty()) d += ": " + screen.errorDetail;
            m.textBlock(w, h, *m.font, d, px(18), h - 50 * s, maxW,
                        Eigen::Vector4f(0.5f, 0.52f, 0.56f, 1));
            break;
        }
    }
    return m.endFrame(target);
}

}  // namespace headbooth::display
