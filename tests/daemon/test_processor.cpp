#include "test_processor.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "headbooth/booth/session_store.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/export/gltf.h"

namespace headbooth::booth::test {

namespace core = pipeline::core;

namespace {

int envInt(const char* name, int fallback) {
    const char* v = std::getenv(name);
    return v ? std::atoi(v) : fallback;
}

Result<void> writeReport(const fs::path& dir, const SessionInfo& s, const nlohmann::json& error,
                         const nlohmann::json& metrics) {
    nlohmann::json report = {
        {"format", "headbooth-report/1"},
        {"session_id", s.id},
        {"pipeline_version", kTestPipelineVersion},
        {"config_hash",
         s.capture.value("booth", nlohmann::json::object()).value("config_hash", "")},
        {"outputs", error.is_null() ? nlohmann::json{"head.glb"} : nlohmann::json::array()},
        {"metrics", metrics},
        {"error", error}};
    return writeFileDurably(dir / "report.json", report.dump(2) + "\n");
}

/// UV sphere of radius 90 mm (head frame, +Y up), u around, v from the bottom (mesh.h).
core::Mesh sphere(int nu, int nv) {
    core::Mesh m;
    for (int j = 0; j <= nv; ++j) {
        const float v = static_cast<float>(j) / nv;
        const float theta = static_cast<float>(M_PI) * (1.0f - v);
        for (int i = 0; i <= nu; ++i) {
            const float u = static_cast<float>(i) / nu;
            const float phi = 2.0f * static_cast<float>(M_PI) * (u - 0.5f);
            m.positions.emplace_back(90.0f * std::sin(theta) * std::sin(phi),
                                     90.0f * std::cos(theta) + 20.0f,
                                     90.0f * std::sin(theta) * std::cos(phi));
            m.uvs.emplace_back(u, v);
        }
    }
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const int a = j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
            if (j != nv - 1) m.triangles.emplace_back(a, b, d);
            if (j != 0) m.triangles.emplace_back(a, d, c);
        }
    m.recomputeNormals();
    return m;
}

}  // namespace

Result<void> TestSessionProcessor::process(const SessionInfo& session, const fs::path& out,
                                           const CancelToken& cancel) {
    ++count_;
    cancel.report("detect", 0.1);
    auto front = core::readImage((session.path / "front.png").string());
    if (!front) {
        (void)writeReport(out, session,
                          {{"code", Errc::BadInput}, {"message", front.error().message}}, {});
        return front.error();
    }
    auto profile = core::readImage((session.path / "profile.png").string());
    if (!profile) {
        (void)writeReport(out, session,
                          {{"code", Errc::BadInput}, {"message", profile.error().message}}, {});
        return profile.error();
    }
    const int ms = envInt("HEADBOOTH_TEST_PROCESS_MS", 0);
    for (int t = 0; t < ms; t += 20) {
        if (cancel.cancelled()) return makeError(Errc::Cancelled, "processing cancelled");
        cancel.report("fit", 0.1 + 0.7 * t / ms);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    // HEADBOOTH_TEST_FAIL_CODES=AmbiguousFace,NoHead: run k fails with the k-th code (a refusal
    // as the pipeline would report it); later runs go on as configured.
    if (const char* codes = std::getenv("HEADBOOTH_TEST_FAIL_CODES")) {
        std::stringstream list(codes);
        std::string name;
        for (int k = 1; std::getline(list, name, ','); ++k) {
            if (k != count_) continue;
            const auto code = errcFromName(name);
            const Error e =
                makeError(code.value_or(Errc::Internal), "test processor: injected " + name);
            (void)writeReport(out, session, {{"code", e.code}, {"message", e.message}}, {});
            return e;
        }
    }
    const int failEvery = envInt("HEADBOOTH_TEST_FAIL_EVERY", 0);
    if (failEvery > 0 && count_ % failEvery == 0) {
        const Error e = makeError(Errc::FitFailed, "test processor: injected fit failure");
        (void)writeReport(out, session, {{"code", e.code}, {"message", e.message}}, {});
        return e;
    }
    cancel.report("texture", 0.85);
    // Texture: the front photo sampled down to 128² (nearest), enough to see who it was.
    core::Image8 tex(128, 128, 3);
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x)
            for (int c = 0; c < 3; ++c)
                tex.at(x, y, c) = front->at(x * front->width / 128, y * front->height / 128, c);
    core::HeadModel head;
    head.name = session.id;
    head.mesh = sphere(24, 12);
    head.texture = std::move(tex);
    cancel.report("export", 0.95);
    if (auto r = pipeline::exporter::writeGlb((out / "head.glb").string(), head); !r) {
        (void)writeReport(out, session, {{"code", r.error().code}, {"message", r.error().message}},
                          {});
        return r.error();
    }
    double mean = 0;
    for (auto v : front->data) mean += v;
    mean /= static_cast<double>(front->data.size());
    return writeReport(out, session, nullptr,
                       {{"front_width", front->width},
                        {"front_height", front->height},
                        {"profile_width", profile->width},
                        {"front_mean", mean}});
}

}  // namespace headbooth::booth::test
