// The only translation unit that includes dlib.
#include "dlib_backend.h"

#include <filesystem>
#include <mutex>
#include <string>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>
#include <dlib/serialize.h>

namespace headbooth::pipeline::detect::dlibwrap {

namespace {

const dlib::frontal_face_detector& sharedDetector() {
    static const dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
    return detector;
}

struct Predictor {
    dlib::shape_predictor model;
    std::string error;  // empty when loaded
};

// Loaded once per process; shape_predictor::operator() is const and safe to share.
const Predictor& sharedPredictor() {
    static const Predictor predictor = [] {
        Predictor p;
        const std::string path = HEADBOOTH_DLIB_MODEL;
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) {
            p.error = "dlib landmark model " + path +
                      " is missing (install the Debian package libdlib-data)";
            return p;
        }
        try {
            dlib::deserialize(path) >> p.model;
        } catch (const std::exception& e) {
            p.error = "dlib landmark model " + path + " cannot be read: " + e.what();
        }
        return p;
    }();
    return predictor;
}

}  // namespace

std::vector<Face> detectFaces(const cv::Mat& grey, double adjustThreshold) {
    CV_Assert(grey.type() == CV_8UC1);
    thread_local dlib::frontal_face_detector detector = sharedDetector();
    dlib::cv_image<unsigned char> img(grey);
    std::vector<dlib::rect_detection> dets;
    detector(img, dets, adjustThreshold);
    std::vector<Face> out;
    out.reserve(dets.size());
    for (const auto& d : dets) {
        const auto& r = d.rect;
        out.push_back({cv::Rect(static_cast<int>(r.left()), static_cast<int>(r.top()),
                                static_cast<int>(r.width()), static_cast<int>(r.height())),
                       d.detection_confidence, static_cast<int>(d.weight_index)});
    }
    return out;
}

Result<std::array<cv::Point2f, 68>> landmarks68(const cv::Mat& grey, const cv::Rect& box) {
    CV_Assert(grey.type() == CV_8UC1);
    const Predictor& p = sharedPredictor();
    if (!p.error.empty()) return makeError("ModelMissing", p.error);
    dlib::cv_image<unsigned char> img(grey);
    const dlib::rectangle rect(box.x, box.y, box.x + box.width - 1, box.y + box.height - 1);
    const dlib::full_object_detection shape = p.model(img, rect);
    if (shape.num_parts() != 68)
        return makeError("ModelMissing", std::string("dlib landmark model ") +
                                             HEADBOOTH_DLIB_MODEL + " does not give 68 points");
    std::array<cv::Point2f, 68> pts;
    for (unsigned i = 0; i < 68; ++i)
        pts[i] = cv::Point2f(static_cast<float>(shape.part(i).x()),
                             static_cast<float>(shape.part(i).y()));
    return pts;
}

Result<void> preload() {
    const Predictor& p = sharedPredictor();
    if (!p.error.empty()) return makeError("ModelMissing", p.error);
    (void)sharedDetector();
    return {};
}

}  // namespace headbooth::pipeline::detect::dlibwrap
