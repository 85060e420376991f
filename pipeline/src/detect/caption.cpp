// Both overlays of a pair with a caption band above each photo: the outcome in words (the
// refusal, else the warnings, else "detected"), so that a person sees why a photo failed
// without reading any JSON.
#include <algorithm>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect {

namespace {

// Band colours in BGR.
const cv::Scalar kFailed(40, 40, 170), kWarned(0, 110, 170), kPassed(40, 120, 40),
    kInk(255, 255, 255);
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

/// The Hershey fonts draw ASCII only: the few non-ASCII characters of the messages become their
/// ASCII spelling, anything else a '?'.
std::string ascii(const std::string& text) {
    static const std::pair<const char*, const char*> kMap[] = {
        {"\u00d7", "x"},   {"\u00b0", " deg"}, {"\u2265", ">="}, {"\u2264", "<="}, {"\u2013", "-"},
        {"\u2014", "-"},   {"\u2019", "'"},    {"\u2018", "'"},  {"\u201c", "\""}, {"\u201d", "\""},
        {"\u2026", "..."}, {"\u00b1", "+/-"},  {"\u2192", "->"}, {"\u00b2", "^2"}};
    std::string out;
    for (std::size_t i = 0; i < text.size();) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (c < 0x80) {
            out += c == '\t' || c == '\n' ? ' ' : char(c);
            ++i;
            continue;
        }
        bool mapped = false;
        for (const auto& [from, to] : kMap) {
            const std::size_t n = std::char_traits<char>::length(from);
            if (text.compare(i, n, from) == 0) {
                out += to;
                i += n;
                mapped = true;
                break;
            }
        }
        if (mapped) continue;
        out += '?';
        // Skip the continuation bytes of this UTF-8 sequence.
        for (++i; i < text.size() && (static_cast<unsigned char>(text[i]) & 0xc0) == 0x80;) ++i;
    }
    return out;
}

/// `text` broken into lines no wider than `width` pixels at `scale` (a single word longer than
/// the width gets a line of its own).
std::vector<std::string> wrap(const std::string& text, double scale, int thick, int width) {
    std::vector<std::string> lines;
    std::string line;
    std::size_t pos = 0;
    while (pos < text.size()) {
        const std::size_t next = text.find(' ', pos);
        const std::string word =
            text.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
        pos = next == std::string::npos ? text.size() : next + 1;
        if (word.empty()) continue;
        const std::string candidate = line.empty() ? word : line + " " + word;
        int baseline = 0;
        if (!line.empty() &&
            cv::getTextSize(candidate, kFont, scale, thick, &baseline).width > width) {
            lines.push_back(line);
            line = word;
        } else {
            line = candidate;
        }
    }
    if (!line.empty()) lines.push_back(line);
    return lines;
}

struct Caption {
    std::string title;
    std::vector<std::string> paragraphs;
    cv::Scalar colour;
};

/// `overlay` (BGR, may be empty) below a band holding the caption, wrapped to its width.
cv::Mat withCaption(const cv::Mat& overlay, const Caption& c) {
    const int width = overlay.empty() ? 800 : overlay.cols;
    const double s = std::max(1.0, width / 800.0);
    const double titleScale = 0.7 * s, textScale = 0.5 * s;
    const int titleThick = std::max(2, cvRound(2 * s)), textThick = std::max(1, cvRound(s));
    const int margin = cvRound(8 * s), lineGap = cvRound(6 * s);
    struct Line {
        std::string text;
        double scale;
        int thick;
    };
    std::vector<Line> lines;
    for (const auto& l : wrap(ascii(c.title), titleScale, titleThick, width - 2 * margin))
        lines.push_back({l, titleScale, titleThick});
    for (const auto& p : c.paragraphs)
        for (const auto& l : wrap(ascii(p), textScale, textThick, width - 2 * margin))
            lines.push_back({l, textScale, textThick});
    int height = margin;
    std::vector<int> baselines;
    for (const auto& l : lines) {
        int baseline = 0;
        height += cv::getTextSize(l.text, kFont, l.scale, l.thick, &baseline).height + lineGap;
        baselines.push_back(height - lineGap);
    }
    height += margin;
    cv::Mat out(height + overlay.rows, width, CV_8UC3, c.colour);
    for (std::size_t i = 0; i < lines.size(); ++i)
        cv::putText(out, lines[i].text, cv::Point(margin, baselines[i]), kFont, lines[i].scale,
                    kInk, lines[i].thick, cv::LINE_AA);
    if (!overlay.empty()) overlay.copyTo(out(cv::Rect(0, height, overlay.cols, overlay.rows)));
    return out;
}

}  // namespace

Overlays drawOverlays(const Image8& front, const Image8& profile, const DetectionResult& result,
                      const Error* error, const std::vector<Warning>& warnings) {
    Caption c;
    if (error) {
        c.title = "FAILED: " + errcName(error->code);
        c.paragraphs.push_back(error->message);
        c.colour = kFailed;
    } else if (!warnings.empty()) {
        c.title = "DETECTED, " + std::to_string(warnings.size()) +
                  (warnings.size() == 1 ? " warning" : " warnings");
        c.colour = kWarned;
    } else {
        c.title = "DETECTED";
        c.colour = kPassed;
    }
    for (const auto& w : warnings)
        c.paragraphs.push_back("warning " + errcName(w.code) + ": " + w.message);
    auto draw = [&](const Image8& photo, const Image8& overlay) {
        cv::Mat bgr;
        if (photo.width > 0 && photo.height > 0) bgr = core::toMat(overlay);
        if (!bgr.empty() && bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
        return core::fromMat8(withCaption(bgr, c));
    };
    Overlays o;
    const bool haveFront = front.width > 0 && front.height > 0;
    const bool haveProfile = profile.width > 0 && profile.height > 0;
    o.front = draw(
        front, haveFront ? drawFrontOverlay(front, result.front, result.frontSilhouette) : front);
    o.profile = draw(
        profile, haveProfile ? drawProfileOverlay(profile, result.profile, result.profileSilhouette)
                             : profile);
    return o;
}

}  // namespace headbooth::pipeline::detect
