// The error codes (errc.h) and the one visitor-text table (visitor_text.h).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "headbooth/result.h"
#include "headbooth/visitor_text.h"

namespace headbooth {
namespace {

// Adding a code to HEADBOOTH_ERROR_CODES without deciding who reads it fails here.
TEST(VisitorText, EveryCodeHasItsOwnTextOrIsOperatorOnly) {
    ASSERT_GT(allErrcs().size(), 90u);
    for (Errc c : allErrcs()) {
        SCOPED_TRACE(errcName(c));
        const bool visitor = visitorText(c).has_value();
        EXPECT_NE(visitor, isOperatorOnly(c)) << (visitor ? "both in the visitor table and "
                                                            "listed as operator-only"
                                                          : "neither a visitor text nor "
                                                            "listed as operator-only");
    }
    std::set<Errc> seen;
    for (Errc c : operatorOnlyErrcs())
        EXPECT_TRUE(seen.insert(c).second) << errcName(c) << " listed twice";
}

TEST(VisitorText, TextsAreShortSentencesTheVisitorCanActOn) {
    const VisitorText generic = genericVisitorText();
    for (Errc c : allErrcs()) {
        const auto t = visitorText(c);
        if (!t) {
            EXPECT_EQ(visitorSentence(c),
                      std::string(generic.what) + " " + std::string(generic.todo));
            continue;
        }
        SCOPED_TRACE(errcName(c));
        EXPECT_FALSE(t->what.empty());
        EXPECT_FALSE(t->todo.empty());
        EXPECT_LE(t->what.size(), 80u);
        EXPECT_LE(t->todo.size(), 90u);
        EXPECT_EQ(t->what.back(), '.');
        EXPECT_EQ(t->todo.back(), '.');
        EXPECT_NE(t->what, generic.what);
        // Codes, config keys and jargon are for the operator's detail line, not for the text.
        EXPECT_EQ(t->what.find(std::string_view(errcName(c))), std::string_view::npos);
    }
}

TEST(VisitorText, DetectionRefusalsEachHaveTheirOwnText) {
    const Errc refusals[] = {Errc::NoFace,        Errc::AmbiguousFace,    Errc::FaceCut,
                             Errc::NoHead,        Errc::WrongProfileSide, Errc::UniformImage,
                             Errc::MissingMidline};
    std::set<std::string_view> whats;
    for (Errc c : refusals) {
        ASSERT_TRUE(visitorText(c)) << errcName(c);
        EXPECT_TRUE(whats.insert(visitorText(c)->what).second) << errcName(c);
    }
    EXPECT_NE(visitorSentence(Errc::AmbiguousFace).find("more than one face"), std::string::npos);
    EXPECT_NE(visitorSentence(Errc::NoHead).find("side camera"), std::string::npos);
}

TEST(VisitorText, WrongProfileSideNamesTheConfigKeyForStaff) {
    const std::string s = visitorSentence(Errc::WrongProfileSide);
    EXPECT_NE(s.find("pipeline.profile_side"), std::string::npos) << s;
    EXPECT_NE(s.find("staff"), std::string::npos) << s;
}

TEST(Errc, NamesAreStableAndRoundTrip) {
    std::set<std::string> names;
    for (Errc c : allErrcs()) {
        const std::string& n = errcName(c);
        EXPECT_TRUE(names.insert(n).second) << n;
        EXPECT_EQ(errcFromName(n), c);
        std::ostringstream os;
        os << c;
        EXPECT_EQ(os.str(), n);
        const nlohmann::json j = c;
        EXPECT_EQ(j, n);
        EXPECT_EQ(j.get<Errc>(), c);
    }
    EXPECT_EQ(errcName(Errc::NoFace), "NoFace");
    EXPECT_EQ(errcName(Errc::NotWritable), "NotWritable");
    EXPECT_EQ(errcFromName("NoSuchCode"), std::nullopt);
    EXPECT_THROW(nlohmann::json("NoSuchCode").get<Errc>(), nlohmann::json::type_error);
}

TEST(Errc, MergedSynonymsAreGone) {
    // docs/report.md lists what each former name became.
    for (const char* old : {"Unwritable", "MissingUvs", "NoModel", "UnsupportedFormat",
                            "BadShading", "BadAntialias", "NoMesh", "NoDrmDevice",
                            "InvalidArgument", "ProcessorUnavailable", "TwoFaces", "NoProfile"})
        EXPECT_EQ(errcFromName(old), std::nullopt) << old;
}

TEST(Errc, ErrorsCarryTheTypedCode) {
    const Error e = makeError(Errc::DiskFull, "/var/lib/headbooth: no space left");
    EXPECT_EQ(e.code, Errc::DiskFull);
    const nlohmann::json j = {{"code", e.code}, {"message", e.message}};
    EXPECT_EQ(j.dump(), R"({"code":"DiskFull","message":"/var/lib/headbooth: no space left"})");
}

}  // namespace
}  // namespace headbooth
