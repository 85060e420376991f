// The visitor sees the whole head: on the result screen at 800×480, 1280×720 and 1920×1080, and
// in `headbooth render`'s frames, the turning head (hair, neck, eyes: the whole model) stays on
// screen at every angle, with a margin on all four sides, below the title and above the session
// id, and fills a sensible share of the height. Measured from the pixels of the dumped frames.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "framing.h"
#include "headbooth/config/display.h"
#include "headbooth/pipeline/synth/painter.h"
#include "headbooth/pipeline/synth/person.h"
#include "headbooth/pipeline/synth/template_source.h"
#include "render_fixture.h"
#include "test_scene.h"

using namespace headbooth;
using namespace headbooth::display;
using headbooth::pipeline::core::HeadModel;
using headbooth::pipeline::core::Image8;

namespace {

struct Box {
    int x0 = INT_MAX, y0 = INT_MAX, x1 = -1, y1 = -1;
    std::size_t pixels = 0;
    bool empty() const { return pixels == 0; }
    void add(int x, int y) {
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
        ++pixels;
    }
    int height() const { return empty() ? 0 : y1 - y0 + 1; }
    int width() const { return empty() ? 0 : x1 - x0 + 1; }
};

bool differs(const Image8& a, const Image8& b, int x, int y, int threshold) {
    for (int k = 0; k < 3; ++k)
        if (std::abs(int(a.at(x, y, k)) - int(b.at(x, y, k))) > threshold) return true;
    return false;
}

/// The pixels of `img` that differ from `reference` by more than a few levels.
Box changed(const Image8& img, const Image8& reference) {
    Box b;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            if (differs(img, reference, x, y, 3)) b.add(x, y);
    return b;
}

/// How many pixels of row i (column i when `column`) `img` has changed from `reference`.
int runAt(const Image8& img, const Image8& reference, int i, bool column) {
    int n = 0;
    const int len = column ? img.height : img.width;
    for (int j = 0; j < len; ++j)
        n += column ? differs(img, reference, i, j, 3) : differs(img, reference, j, i, 3);
    return n;
}

/// A head cut off by the edge of its viewport ends in a straight line: its outermost row (or
/// column) is nearly as long as the head is wide (tall). A whole head is round at the crown,
/// the neck's rim is an ellipse seen from above and the sides are curved, so its outermost rows
/// and columns are short. Returns what is cut ("top", ...) or empty.
std::string cutEdge(const Image8& img, const Image8& reference, const Box& head) {
    constexpr double kMaxShare = 0.4;
    if (runAt(img, reference, head.y0, false) > kMaxShare * head.width()) return "top";
    if (runAt(img, reference, head.y1, false) > kMaxShare * head.width()) return "bottom";
    if (runAt(img, reference, head.x0, true) > kMaxShare * head.height()) return "left";
    if (runAt(img, reference, head.x1, true) > kMaxShare * head.height()) return "right";
    return {};
}

void dump(const Image8& img, const std::string& name) {
    if (const char* dir = std::getenv("HEADBOOTH_DUMP_DIR"))
        (void)pipeline::core::writeImage(std::string(dir) + "/" + name + ".png", img);
}

constexpr double kAngles[] = {0, 45, 90, 180, 270};
struct Size {
    int w, h;
};
constexpr Size kSizes[] = {{800, 480}, {1280, 720}, {1920, 1080}};

/// The renderer as the booth sets it up from its default configuration (config/display.h).
RendererOptions boothOptions() {
    const config::DisplayConfig c;
    RendererOptions o;
    o.turntable.degreesPerSecond = c.turntable.speed;
    o.turntable.tiltDegrees = c.turntable.tilt;
    o.turntable.distanceMm = c.turntable.distance;
    o.texts.resultTitle = c.texts.result;
    return o;
}

/// The synthetic visitor of the demo pair (seed 1): the template deformed into the person,
/// with the person's painted albedo.
HeadModel syntheticPerson() {
    auto source = pipeline::synth::builtinTemplateSource();
    EXPECT_TRUE(source.ok());
    if (!source) return {};
    const auto person = pipeline::synth::samplePerson(1);
    HeadModel h;
    h.name = "person-1";
    h.mesh = pipeline::synth::deformTemplate(*source, person);
    pipeline::synth::PainterOptions po;
    po.size = 512;
    h.texture = pipeline::synth::paintTexture(*source, person, po);
    return h;
}

class Framing : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        models_ = new std::vector<HeadModel>{test::templateHead(512), syntheticPerson()};
    }
    static void TearDownTestSuite() {
        delete models_;
        models_ = nullptr;
    }
    static std::vector<HeadModel>* models_;
};
std::vector<HeadModel>* Framing::models_ = nullptr;

}  // namespace

// The result screen, with and without a note under the title and with a title that wraps onto
// two lines: the head's pixels (those that
// differ from the same screen drawn without a model, so the texts are identical in both) lie
// below the lowest glyph row of the title (and note) and above the highest of the session id,
// at least 2 % of the frame's height (4 % of its width) inside every edge, at every angle; the
// head is not cut off by its viewport, and it is at least 45 % of the frame's height tall.
TEST_F(Framing, ResultScreenShowsTheWholeHeadBelowTheTitle) {
    for (const Size sz : kSizes) {
        test::Gl gl = test::makeGl(sz.w, sz.h, boothOptions());
        ASSERT_TRUE(gl.renderer);
        const RenderTarget target = test::targetOf(*gl.surface);
        const int my = int(std::ceil(0.02 * sz.h)), mx = int(std::ceil(0.04 * sz.w));
        const std::string res = std::to_string(sz.w) + "x" + std::to_string(sz.h);
        // The booth's title; with a note; a title long enough to wrap onto two lines.
        const struct {
            const char* name;
            std::string title, note;
        } variants[] = {
            {"", boothOptions().texts.resultTitle, ""},
            {"_note", boothOptions().texts.resultTitle,
             "Next time, please look straight at the camera."},
            {"_long", "Das bist du! Dein eigener Kopf in 3D, gleich zum Mitnehmen", ""}};
        for (const auto& variant : variants) {
            ScreenTexts screenTexts;
            screenTexts.resultTitle = variant.title;
            gl.renderer->setTexts(screenTexts);
            Screen s;
            s.kind = ScreenKind::Result;
            s.sessionId = "K7Q2";
            s.note = variant.note;
            auto frame = [&](double seconds) {
                EXPECT_TRUE(gl.renderer->renderScreen(target, s, seconds).ok());
                auto img = gl.surface->readFrame();
                EXPECT_TRUE(img.ok());
                return img.ok() ? std::move(*img) : Image8();
            };
            gl.renderer->clearModel();
            const Image8 texts = frame(0);
            // Text pixels: anything clearly brighter than the dark background.
            Box title, id;
            for (int y = 0; y < sz.h; ++y)
                for (int x = 0; x < sz.w; ++x)
                    if (texts.at(x, y, 0) > 60 || texts.at(x, y, 1) > 60)
                        (y < sz.h / 2 ? title : id).add(x, y);
            ASSERT_FALSE(title.empty());
            ASSERT_FALSE(id.empty());
            for (const HeadModel& model : *models_) {
                ASSERT_TRUE(gl.renderer->setModel(model).ok());
                for (double angle : kAngles) {
                    const Image8 img = frame(angle / boothOptions().turntable.degreesPerSecond);
                    const std::string name =
                        model.name + "_" + res + "_" + std::to_string(int(angle)) + variant.name;
                    dump(img, "framing_result_" + name);
                    const Box head = changed(img, texts);
                    const std::string what = "result " + name;
                    ASSERT_GT(head.pixels, std::size_t(sz.w) * sz.h / 50) << what;
                    EXPECT_EQ(cutEdge(img, texts, head), "") << what << ": the head is cut off";
                    EXPECT_GE(head.y0, title.y1 + my) << what << ": the head reaches the title";
                    EXPECT_LE(head.y1, id.y0 - my) << what << ": the head reaches the session id";
                    EXPECT_GE(head.x0, mx) << what << ": left edge";
                    EXPECT_LE(head.x1, sz.w - 1 - mx) << what << ": right edge";
                    EXPECT_GE(head.height(), int(0.45 * sz.h)) << what << ": the head is too small";
                }
            }
        }
    }
}

// `headbooth render` and the contact sheets draw the head alone through the same framing: the
// whole head inside every edge of the frame with a margin, not cut off, and at least 70 % of
// the frame's height tall or of its width wide (a portrait frame is bound by its width).
TEST_F(Framing, TurntableFramesShowTheWholeHead) {
    for (const Size sz : {Size{640, 480}, Size{1280, 720}, Size{480, 640}}) {
        RendererOptions o;
        test::Gl gl = test::makeGl(sz.w, sz.h, o);
        ASSERT_TRUE(gl.renderer);
        const Image8 background = [&] {
            Image8 b(sz.w, sz.h, 3);
            for (int y = 0; y < sz.h; ++y)
                for (int x = 0; x < sz.w; ++x)
                    for (int k = 0; k < 3; ++k)
                        b.at(x, y, k) = std::uint8_t(std::lround(o.background[k] * 255));
            return b;
        }();
        const int my = int(std::ceil(0.02 * sz.h)), mx = int(std::ceil(0.02 * sz.w));
        const std::string res = std::to_string(sz.w) + "x" + std::to_string(sz.h);
        for (const HeadModel& model : *models_) {
            ASSERT_TRUE(gl.renderer->setModel(model).ok());
            for (double angle : kAngles) {
                ASSERT_TRUE(gl.renderer->renderHead(test::targetOf(*gl.surface), angle).ok());
                auto img = gl.surface->readFrame();
                ASSERT_TRUE(img.ok());
                dump(*img,
                     "framing_head_" + model.name + "_" + res + "_" + std::to_string(int(angle)));
                const Box head = changed(*img, background);
                const std::string what =
                    model.name + " at " + res + ", " + std::to_string(int(angle)) + "°";
                ASSERT_FALSE(head.empty()) << what;
                EXPECT_EQ(cutEdge(*img, background, head), "") << what << ": the head is cut off";
                EXPECT_GE(head.y0, my) << what << ": top";
                EXPECT_LE(head.y1, sz.h - 1 - my) << what << ": bottom";
                EXPECT_GE(head.x0, mx) << what << ": left";
                EXPECT_LE(head.x1, sz.w - 1 - mx) << what << ": right";
                EXPECT_GE(std::max(head.height() / double(sz.h), head.width() / double(sz.w)), 0.7)
                    << what << ": the head is too small";
            }
        }
    }
}

// The framing's envelope (framing.h) holds the whole model at every turn angle and is tight:
// the model's vertices, turned in 2° steps, all project inside the envelope's projection, and
// together they span nearly all of it (so the margins on screen are the ones `fill` asks for,
// not slack of the bound).
TEST_F(Framing, EnvelopeHoldsTheTurningModelTightly) {
    for (const HeadModel& model : *models_) {
        const auto env =
            detail::turningEnvelope({&model.mesh}, pipeline::core::bounds(model.mesh).centre());
        ASSERT_FALSE(env.empty());
        for (const double tilt : {0.0, 10.0, 30.0}) {
            TurntableOptions o;
            o.tiltDegrees = tilt;
            const detail::Framing f = detail::frameEnvelope(env, o, 1280, 500);
            Box e;
            for (const auto& c : env.corners) {
                const auto q = detail::turntableView(env, f, tilt, 0).project(c + env.centre);
                e.add(int(std::floor(q.x())), int(std::floor(q.y())));
            }
            EXPECT_NEAR(e.height(), o.fill * 500, 2) << model.name << ", tilt " << tilt;
            EXPECT_NEAR(0.5 * (e.y0 + e.y1), 250, 2) << model.name << ", tilt " << tilt;
            EXPECT_NEAR(0.5 * (e.x0 + e.x1), 640, 2) << model.name << ", tilt " << tilt;
            Box verts;
            for (int a = 0; a < 360; a += 2) {
                const auto v = detail::turntableView(env, f, tilt, a);
                for (const auto& p : model.mesh.positions) {
                    const auto q = v.project(p.cast<double>());
                    verts.add(int(std::floor(q.x())), int(std::floor(q.y())));
                }
            }
            const std::string what = model.name + ", tilt " + std::to_string(int(tilt));
            EXPECT_GE(verts.x0, e.x0) << what;
            EXPECT_LE(verts.x1, e.x1) << what;
            EXPECT_GE(verts.y0, e.y0) << what;
            EXPECT_LE(verts.y1, e.y1) << what;
            EXPECT_GT(verts.height(), 0.97 * e.height()) << what;
            EXPECT_GT(verts.width(), 0.97 * e.width()) << what;
        }
    }
}

// TurntableOptions::distanceMm (config display.turntable.distance) is the closest the camera
// comes: nearer than the whole head needs is ignored, farther is kept (the head then spans
// less than `fill`, still centred); a portrait viewport is bound by its width.
TEST_F(Framing, DistanceIsTheClosestTheCameraComes) {
    const HeadModel& model = models_->front();
    const auto env =
        detail::turningEnvelope({&model.mesh}, pipeline::core::bounds(model.mesh).centre());
    TurntableOptions o;
    const detail::Framing fit = detail::frameEnvelope(env, o, 1280, 720);
    ASSERT_GT(fit.distance, 600.0);
    o.distanceMm = 300;
    EXPECT_DOUBLE_EQ(detail::frameEnvelope(env, o, 1280, 720).distance, fit.distance);
    o.distanceMm = 2.0 * fit.distance;
    const detail::Framing far = detail::frameEnvelope(env, o, 1280, 720);
    EXPECT_DOUBLE_EQ(far.distance, o.distanceMm);
    auto spanOf = [&](const detail::Framing& f) {
        Box b;
        for (const auto& c : env.corners) {
            const auto q = detail::turntableView(env, f, o.tiltDegrees, 0).project(c + env.centre);
            b.add(int(std::floor(q.x())), int(std::floor(q.y())));
        }
        return b;
    };
    const Box farBox = spanOf(far);
    EXPECT_LT(farBox.height(), 0.55 * 0.9 * 720);
    EXPECT_NEAR(0.5 * (farBox.y0 + farBox.y1), 360, 2);
    o.distanceMm = 0;
    const Box portrait = spanOf(detail::frameEnvelope(env, o, 300, 720));
    EXPECT_NEAR(portrait.width(), 0.9 * 300, 2);
    EXPECT_LT(portrait.height(), 0.9 * 720);
}
