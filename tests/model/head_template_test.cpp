#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <unordered_map>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/model/head_template.h"

using headbooth::Errc;

using namespace headbooth::pipeline;
using model::HeadTemplate;

namespace {

const HeadTemplate& tmpl() {
    return model::builtinTemplate();
}

core::Vec3f pos(std::int32_t v) {
    return tmpl().mesh.positions[v];
}
core::Vec3f lm(std::string_view name) {
    return pos(tmpl().landmarkVertex(name));
}

// iBUG-68 left/right mirror partner of each index.
int mirrorIndex(int i) {
    if (i <= 16) return 16 - i;
    if (i <= 26) return 43 - i;
    if (i <= 30) return i;
    if (i <= 35) return 66 - i;
    static const int eye[12] = {45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40};
    if (i <= 47) return eye[i - 36];
    static const int outer[12] = {54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55};
    if (i <= 59) return outer[i - 48];
    static const int inner[8] = {64, 63, 62, 61, 60, 67, 66, 65};
    return inner[i - 60];
}

std::filesystem::path tempDir(const std::string& name) {
    auto d = std::filesystem::temp_directory_path() /
             ("headbooth_model_test_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

}  // namespace

TEST(HeadTemplate, IsValidWithEnoughTriangles) {
    const auto& m = tmpl().mesh;
    EXPECT_GE(m.triangleCount(), 30000u);
    EXPECT_EQ(m.normals.size(), m.vertexCount());
    EXPECT_EQ(m.uvs.size(), m.vertexCount());
    const auto r = model::validateTemplate(tmpl());
    EXPECT_TRUE(r.ok()) << r.error().code << ": " << r.error().message;
    EXPECT_EQ(&model::builtinTemplate(), &model::builtinTemplate());  // cached
}

TEST(HeadTemplate, UvsAreBiuniqueAt2048) {
    const core::UvBuffer uv = core::rasterizeUv(tmpl().mesh, 2048, 2048);
    EXPECT_EQ(uv.overlaps, 0u);
    std::size_t covered = 0;
    for (auto t : uv.triangle) covered += t != core::kNoTriangle;
    // The grid fills the atlas except the thin slivers of the crown pole fan.
    EXPECT_GT(double(covered) / (2048.0 * 2048.0), 0.97);
}

TEST(HeadTemplate, UvsAreCylindricalAndMirrorSymmetric) {
    const auto& m = tmpl().mesh;
    for (std::size_t i = 0; i < m.vertexCount(); ++i) {
        const core::Vec3f& p = m.positions[i];
        const core::Vec2f& uv = m.uvs[i];
        if (uv.y() >= 1.0f) continue;  // crown pole duplicates: u is the fan position
        if (std::hypot(p.x(), p.z()) < 1e-3) continue;
        double expected = 0.5 + std::atan2(double(p.x()), double(p.z())) / (2 * std::numbers::pi);
        if (p.x() == 0 && p.z() < 0) {  // the back seam is u = 0 and u = 1
            EXPECT_TRUE(uv.x() == 0.0f || uv.x() == 1.0f) << i;
            continue;
        }
        ASSERT_NEAR(uv.x(), expected, 2e-5) << "vertex " << i;
    }
    // Mirror: (−X, Y, Z) exists with u' = 1 − u and the same v.
    std::map<std::tuple<float, float, float, float>, std::size_t> index;
    for (std::size_t i = 0; i < m.vertexCount(); ++i)
        index[{m.positions[i].x(), m.positions[i].y(), m.positions[i].z(), m.uvs[i].y()}] = i;
    std::size_t checked = 0;
    for (std::size_t i = 0; i < m.vertexCount(); ++i) {
        const core::Vec3f& p = m.positions[i];
        auto it = index.find({-p.x() + 0.0f, p.y(), p.z(), m.uvs[i].y()});
        if (p.x() == 0) it = index.find({0.0f, p.y(), p.z(), m.uvs[i].y()});
        ASSERT_NE(it, index.end()) << "no mirror vertex for " << i;
        if (p.x() != 0 && m.uvs[i].y() < 1.0f) {
            EXPECT_NEAR(m.uvs[it->second].x(), 1.0f - m.uvs[i].x(), 1e-6) << i;
            ++checked;
        }
    }
    EXPECT_GT(checked, m.vertexCount() / 2);
}

TEST(HeadTemplate, ClosedExceptAFlatNeckCut) {
    const auto& m = tmpl().mesh;
    const auto w = m.weldedIds();
    std::map<std::pair<std::int32_t, std::int32_t>, int> uses;
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
            std::int32_t a = w[t[k]], b = w[t[(k + 1) % 3]];
            if (a > b) std::swap(a, b);
            ++uses[{a, b}];
        }
    const float cutY = core::bounds(m).min.y();
    std::set<std::int32_t> boundaryVerts;
    std::size_t boundaryEdges = 0;
    for (const auto& [e, n] : uses) {
        ASSERT_LE(n, 2) << "edge " << e.first << "-" << e.second << " used " << n << " times";
        if (n == 1) {
            ++boundaryEdges;
            EXPECT_EQ(m.positions[e.first].y(), cutY);
            EXPECT_EQ(m.positions[e.second].y(), cutY);
            boundaryVerts.insert(e.first);
            boundaryVerts.insert(e.second);
        }
    }
    // One loop: as many boundary edges as boundary vertices, each vertex on two of them.
    EXPECT_GT(boundaryEdges, 100u);
    EXPECT_EQ(boundaryEdges, boundaryVerts.size());
}

TEST(HeadTemplate, NormalsPointOutwards) {
    const auto& m = tmpl().mesh;
    // Signed volume about a point of the neck-cut plane (the open cut then adds nothing): a
    // head with neck is a few litres, and positive only for outward (CCW) winding.
    const float cutY = core::bounds(m).min.y();
    const core::Vec3f o(0, cutY, 0);
    double vol = 0;
    for (const auto& t : m.triangles)
        vol +=
            double(
                (m.positions[t[0]] - o).dot((m.positions[t[1]] - o).cross(m.positions[t[2]] - o))) /
            6;
    EXPECT_GT(vol, 3.0e6);
    EXPECT_LT(vol, 9.0e6);
    // Vertex normals agree with their triangles' orientation.
    std::size_t agree = 0;
    for (const auto& t : m.triangles) {
        const core::Vec3f n =
            (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
        agree += n.dot(m.normals[t[0]] + m.normals[t[1]] + m.normals[t[2]]) > 0;
    }
    EXPECT_GT(double(agree) / m.triangleCount(), 0.99);
    // Rendering with back faces culled sees (almost) the same silhouette as without culling.
    const std::vector<Eigen::Matrix3d> rotations = {
        core::View::frontRotation(), core::View::profileRotation(core::ProfileSide::Left)};
    for (const Eigen::Matrix3d& R : rotations) {
        const core::View v = core::View::orthographic("v", 400, 400, R, 1.3, {0, -35, 0}, 200, 200);
        const auto culled = core::rasterizeView(m, v);
        const auto all = core::rasterizeView(m, v, {.cullBackFaces = false});
        std::size_t a = 0, b = 0;
        for (std::size_t i = 0; i < culled.triangle.size(); ++i) {
            a += culled.triangle[i] != core::kNoTriangle;
            b += all.triangle[i] != core::kNoTriangle;
        }
        EXPECT_GT(double(a) / double(b), 0.995);
    }
}

TEST(HeadTemplate, AdultProportions) {
    const auto& m = tmpl().mesh;
    const auto* earL = tmpl().weights("left_ear");
    const auto* earR = tmpl().weights("right_ear");
    ASSERT_TRUE(earL && earR);
    float breadth = 0;
    for (std::size_t i = 0; i < m.vertexCount(); ++i)
        if ((*earL)[i] == 0 && (*earR)[i] == 0 && m.positions[i].y() > -20)
            breadth = std::max(breadth, 2 * std::abs(m.positions[i].x()));
    EXPECT_NEAR(lm("vertex").y() - lm("menton").y(), 230, 8);
    EXPECT_NEAR(breadth, 150, 8);
    EXPECT_NEAR(lm("glabella").z() - lm("opisthocranion").z(), 190, 10);
    core::Vec3f right = core::Vec3f::Zero(), left = core::Vec3f::Zero();
    for (int i = 36; i < 42; ++i) right += pos(tmpl().front[i].vertex) / 6;
    for (int i = 42; i < 48; ++i) left += pos(tmpl().front[i].vertex) / 6;
    EXPECT_NEAR(left.x() - right.x(), 63, 3);
    EXPECT_NEAR(pos(tmpl().front[54].vertex).x() - pos(tmpl().front[48].vertex).x(), 50, 3);
    EXPECT_NEAR(lm("pronasale").z() - lm("subnasale").z(), 20, 6);
}

TEST(HeadTemplate, LandmarksArePresentAndAnatomicallyOrdered) {
    const HeadTemplate& t = tmpl();
    for (int i = 0; i < model::kFrontLandmarkCount; ++i) {
        ASSERT_GE(t.front[i].vertex, 0) << i;
        EXPECT_EQ(t.front[i].contour, i <= 16) << i;
        EXPECT_FALSE(model::frontLandmarkMeaning(i).empty());
        // Mirror pairs are mirror vertices; midline points lie on x = 0.
        const core::Vec3f a = pos(t.front[i].vertex), b = pos(t.front[mirrorIndex(i)].vertex);
        EXPECT_NEAR(a.x(), -b.x(), 1e-3) << i;
        EXPECT_NEAR(a.y(), b.y(), 1e-3) << i;
        EXPECT_NEAR(a.z(), b.z(), 1e-3) << i;
    }
    for (const auto& name : model::profileLandmarkNames())
        EXPECT_GE(t.landmarkVertex(name), 0) << name;
    // Subject's right is −X: 0, 17, 36, 48 on the image-left side of a front view.
    for (int i : {0, 17, 36, 39, 48}) EXPECT_LT(pos(t.front[i].vertex).x(), 0) << i;
    EXPECT_GT(lm("tragus_left").x(), 60);
    EXPECT_LT(lm("tragus_right").x(), -60);
    // Profile order along the face, top to bottom.
    const char* order[] = {
        "vertex",           "glabella", "nasion",           "pronasale", "subnasale",
        "labrale_superius", "stomion",  "labrale_inferius", "pogonion",  "menton"};
    for (int i = 0; i + 1 < 10; ++i) EXPECT_GT(lm(order[i]).y(), lm(order[i + 1]).y()) << order[i];
    const auto b = core::bounds(t.mesh);
    EXPECT_FLOAT_EQ(lm("pronasale").z(), b.max.z());
    EXPECT_FLOAT_EQ(lm("vertex").y(), b.max.y());
    EXPECT_FLOAT_EQ(lm("opisthocranion").z(), b.min.z());
    EXPECT_LT(lm("nasion").z(), lm("glabella").z());
    EXPECT_LT(lm("stomion").z(), lm("labrale_superius").z());
    EXPECT_LT(lm("stomion").z(), lm("labrale_inferius").z());
    // Eye corners and lids around the pupil, brows above the eyes, nose between.
    const float eyeY = pos(t.front[36].vertex).y();
    EXPECT_GT(pos(t.front[37].vertex).y(), eyeY);
    EXPECT_LT(pos(t.front[41].vertex).y(), eyeY);
    EXPECT_GT(pos(t.front[19].vertex).y(), pos(t.front[37].vertex).y() + 10);
    EXPECT_EQ(t.front[30].vertex, t.landmarkVertex("pronasale"));
    // iBUG 27 (top of the nose bridge) lies near the eye-corner level, not on the brow.
    EXPECT_LT(std::abs(pos(t.front[27].vertex).y() - pos(t.front[39].vertex).y()), 5.0f);
    // The subnasale is the nose-lip junction on the side-view outline: no surface point at its
    // height lies more than 1.5 mm in front of it (the alae must not hide it in profile).
    {
        const core::Vec3f sn = lm("subnasale");
        float outlineZ = -1e9f;
        for (const core::Vec3f& q : t.mesh.positions)
            if (std::abs(q.y() - sn.y()) < 0.4f) outlineZ = std::max(outlineZ, q.z());
        EXPECT_LT(outlineZ - sn.z(), 1.5f);
        EXPECT_LT(sn.y(), lm("pronasale").y() - 5);
        EXPECT_GT(sn.y(), lm("labrale_superius").y() + 2);
    }
    EXPECT_EQ(t.landmarkVertex("68"), -1);
    EXPECT_EQ(t.landmarkVertex("nonsense"), -1);
}

TEST(HeadTemplate, InnerFrontLandmarksAreVisibleFromTheFront) {
    const core::View v = core::View::orthographic("front", 800, 1000, core::View::frontRotation(),
                                                  3.0, {0, -35, 0}, 400, 500);
    const auto buf = core::rasterizeView(tmpl().mesh, v);
    for (int i = 17; i < model::kFrontLandmarkCount; ++i) {
        const Eigen::Vector3d p = pos(tmpl().front[i].vertex).cast<double>();
        const Eigen::Vector2d px = v.project(p);
        const int x = int(std::lround(px.x())), y = int(std::lround(px.y()));
        EXPECT_LT(v.depth(p) - buf.depthAt(x, y), 1.5) << "landmark " << i << " is hidden";
    }
}

TEST(HeadTemplate, ContoursAndFeatureTree) {
    const HeadTemplate& t = tmpl();
    for (const char* name : {"front_silhouette", "profile_silhouette", "profile_line", "jaw",
                             "left_eye", "right_eye", "outer_lips", "inner_lips"}) {
        const model::Contour* c = t.contour(name);
        ASSERT_NE(c, nullptr) << name;
        EXPECT_GT(c->vertices.size(), 10u) << name;
    }
    // The profile line is the mid-sagittal curve and passes the profile landmarks.
    const model::Contour* pl = t.contour("profile_line");
    for (std::int32_t v : pl->vertices) EXPECT_EQ(pos(v).x(), 0.0f);
    const auto welded = t.mesh.weldedIds();
    std::set<std::int32_t> onLine;
    for (std::int32_t v : pl->vertices) onLine.insert(welded[v]);
    for (const char* name :
         {"glabella", "nasion", "pronasale", "subnasale", "stomion", "pogonion", "menton"})
        EXPECT_TRUE(onLine.count(welded[t.landmarkVertex(name)])) << name;
    // Front silhouette reaches the widest point of the head (the ears).
    float maxX = 0;
    for (std::int32_t v : t.contour("front_silhouette")->vertices)
        maxX = std::max(maxX, pos(v).x());
    EXPECT_FLOAT_EQ(maxX, core::bounds(t.mesh).max.x());

    ASSERT_FALSE(t.features.empty());
    EXPECT_EQ(t.features[0].name, "head");
    std::set<std::string> seen;
    for (const model::Feature& f : t.features) {
        if (!f.parent.empty()) {
            EXPECT_TRUE(seen.count(f.parent)) << f.name;
        }
        seen.insert(f.name);
        const std::vector<float>* w = t.weights(f.name);
        ASSERT_NE(w, nullptr) << f.name;
        float maxW = 0;
        for (float x : *w) {
            ASSERT_GE(x, 0.0f);
            ASSERT_LE(x, 1.0f);
            maxW = std::max(maxW, x);
        }
        EXPECT_EQ(maxW, 1.0f) << f.name << " has no full-weight vertex";
        for (const auto& l : f.landmarks) EXPECT_GE(t.landmarkVertex(l), 0) << f.name << " " << l;
    }
    for (const char* name : {"left_eye", "right_eye", "left_brow", "right_brow", "nose", "mouth",
                             "chin", "jaw", "left_ear", "right_ear", "forehead", "left_cheek",
                             "right_cheek", "nose.tip", "mouth.upper_lip", "left_eye.outer_corner"})
        EXPECT_NE(t.feature(name), nullptr) << name;
    // Weights fall off smoothly: the nose tip vertex is full weight, the occiput zero.
    EXPECT_EQ((*t.weights("nose"))[t.landmarkVertex("pronasale")], 1.0f);
    EXPECT_EQ((*t.weights("nose"))[t.landmarkVertex("opisthocranion")], 0.0f);
    EXPECT_EQ((*t.weights("left_eye"))[t.front[45].vertex], 1.0f);
    EXPECT_EQ((*t.weights("left_eye"))[t.front[36].vertex], 0.0f);
}

TEST(HeadTemplate, AnnotationsRoundTripThroughJson) {
    const HeadTemplate& t = tmpl();
    core::Mesh mesh = t.mesh;
    mesh.vertexAttributes.clear();
    auto r = model::templateFromJson(mesh, model::annotationsToJson(t));
    ASSERT_TRUE(r.ok()) << r.error().message;
    for (int i = 0; i < model::kFrontLandmarkCount; ++i)
        EXPECT_EQ(r->front[i].vertex, t.front[i].vertex);
    EXPECT_EQ(r->profile, t.profile);
    ASSERT_EQ(r->features.size(), t.features.size());
    for (const auto& f : t.features) {
        const auto* a = t.weights(f.name);
        const auto* b = r->weights(f.name);
        ASSERT_TRUE(a && b);
        for (std::size_t v = 0; v < a->size(); ++v) ASSERT_NEAR((*a)[v], (*b)[v], 1e-4);
    }
    ASSERT_EQ(r->contours.size(), t.contours.size());
    EXPECT_EQ(r->contours[0].vertices, t.contours[0].vertices);
}

TEST(HeadTemplate, ExportAndLoadFiles) {
    const auto dir = tempDir("io");
    ASSERT_TRUE(model::exportTemplate(tmpl(), dir.string()).ok());
    auto r = model::loadTemplate((dir / "template.glb").string(), (dir / "template.json").string());
    ASSERT_TRUE(r.ok()) << r.error().code << ": " << r.error().message;
    EXPECT_EQ(r->mesh.vertexCount(), tmpl().mesh.vertexCount());
    EXPECT_EQ(r->mesh.triangleCount(), tmpl().mesh.triangleCount());
    EXPECT_EQ(r->landmarkVertex("pronasale"), tmpl().landmarkVertex("pronasale"));
    EXPECT_NEAR((r->mesh.positions[100] - tmpl().mesh.positions[100]).norm(), 0, 1e-3);

    // pipeline.template: empty = built-in, a directory, or the .glb next to its .json.
    auto builtin = model::selectTemplate("");
    ASSERT_TRUE(builtin.ok());
    EXPECT_EQ(builtin->get(), &model::builtinTemplate());
    auto byDir = model::selectTemplate(dir.string());
    ASSERT_TRUE(byDir.ok()) << byDir.error().message;
    EXPECT_EQ((*byDir)->mesh.vertexCount(), tmpl().mesh.vertexCount());
    auto byFile = model::selectTemplate((dir / "template.glb").string());
    ASSERT_TRUE(byFile.ok()) << byFile.error().message;
    std::ofstream(dir / "head.obj") << "v 0 0 0\n";
    auto obj = model::selectTemplate((dir / "head.obj").string());
    ASSERT_FALSE(obj.ok());
    EXPECT_EQ(obj.error().code, Errc::Unsupported);
    EXPECT_NE(obj.error().message.find("pipeline.template"), std::string::npos);
    // A path that does not exist (a mistyped directory) is named as missing.
    auto absent = model::selectTemplate((dir / "no-such-dir").string());
    ASSERT_FALSE(absent.ok());
    EXPECT_EQ(absent.error().code, Errc::NotFound);
    EXPECT_NE(absent.error().message.find("no-such-dir"), std::string::npos);

    auto missing =
        model::loadTemplate((dir / "nope.glb").string(), (dir / "template.json").string());
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, Errc::NotFound);
    { std::ofstream(dir / "bad.json") << "{ not json"; }
    auto bad = model::loadTemplate((dir / "template.glb").string(), (dir / "bad.json").string());
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, Errc::BadAnnotations);
    EXPECT_NE(bad.error().message.find("bad.json"), std::string::npos);
    std::filesystem::remove_all(dir);
}

TEST(HeadTemplate, BrokenTemplatesAreRefusedWithTheReason) {
    const HeadTemplate& good = tmpl();
    {
        HeadTemplate t = good;
        t.mesh.uvs.clear();
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::NoUvs);
    }
    {
        HeadTemplate t = good;
        for (std::size_t i = 0; i < 2000; ++i)
            t.mesh.uvs[i] = core::Vec2f(0.5f, 0.05f);  // fold a band
        for (std::size_t i = 2000; i < 2200; ++i)
            t.mesh.uvs[i].x() = 1.0f - t.mesh.uvs[i].x() * 0.5f;
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::OverlappingUvs) << r.error().message;
    }
    {
        HeadTemplate t = good;
        t.mesh.uvs[5].y() = 1.5f;
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::UvOutOfRange);
        EXPECT_NE(r.error().message.find("vertex 5"), std::string::npos);
    }
    {
        HeadTemplate t = good;
        t.front[37].vertex = -1;
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::MissingLandmark);
        EXPECT_NE(r.error().message.find("37"), std::string::npos);
    }
    {
        HeadTemplate t = good;
        std::erase_if(t.profile, [](const auto& p) { return p.first == "pogonion"; });
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::MissingLandmark);
        EXPECT_NE(r.error().message.find("pogonion"), std::string::npos);
    }
    {
        HeadTemplate t = good;
        t.mesh.triangles.push_back(t.mesh.triangles[1234]);  // a third triangle on its edges
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::NonManifold) << r.error().message;
    }
    {
        HeadTemplate t = good;
        t.mesh.positions[77].x() = std::numeric_limits<float>::quiet_NaN();
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::NonFinite);
        EXPECT_NE(r.error().message.find("77"), std::string::npos);
    }
    {
        HeadTemplate t = good;
        t.mesh.vertexAttributes["weight.nose"][10] = 1.5f;
        auto r = model::validateTemplate(t);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::BadWeights);
        EXPECT_NE(r.error().message.find("nose"), std::string::npos);
    }
    {
        // Missing landmark in template.json.
        core::Mesh mesh = good.mesh;
        auto j = model::annotationsToJson(good);
        j["landmarks"]["profile"].erase("menton");
        auto r = model::templateFromJson(mesh, j);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::MissingLandmark);
        EXPECT_NE(r.error().message.find("menton"), std::string::npos);
        j = model::annotationsToJson(good);
        j["landmarks"]["front"].erase(40);
        r = model::templateFromJson(mesh, j);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::MissingLandmark);
        EXPECT_NE(r.error().message.find("40"), std::string::npos);
        j = model::annotationsToJson(good);
        j["format"] = "something-else";
        EXPECT_EQ(model::templateFromJson(mesh, j).error().code, Errc::BadAnnotations);
    }
}
