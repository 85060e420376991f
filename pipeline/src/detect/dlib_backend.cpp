// The only translation unit that includes dlib.
#include "dlib_backend.h"

#include <filesystem>
#include <map>
#include <memory>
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

// One predictor per model path, loaded on first use and kept for the process (a booth uses
// one; tests switch paths). shape_predictor::operator() is const and safe to share; the map is
// only touched under the mutex and its entries never move.
const Predictor& sharedPredictor(const std::string& path) {
    static std::mutex m;
    static std::map<std::string, std::unique_ptr<Predictor>> loaded;
    std::lock_guard lock(m);
    auto& slot = loaded[path];
    if (slot) return *slot;
    slot = std::make_unique<Predictor>();
    Predictor& p = *slot;
    std::error_code ec;
    if (path.empty()) {
        p.error = "no dlib landmark model configured (pipeline.detect.shape_predictor is empty)";
    } else if (!std::filesystem::is_regular_file(path, ec)) {
        p.error = "dlib landmark model " + path +
                  " is missing (pipeline.detect.shape_predictor; the default comes with the "
                  "Debian package libdlib-data)";
    } else {
        try {
            dlib::deserialize(path) >> p.model;
            if (p.model.num_parts() != 68)
                p.error = "dlib landmark model " + path + " has " +
                          std::to_string(p.model.num_parts()) +
                          " points, not the 68 iBUG points (pipeline.detect.shape_predictor)";
        } catch (const std::exception& e) {
            p.error = "dlib landmark model " + path +
                      " cannot be read (pipeline.detect.shape_predictor): " + e.what();
        }
    }
    return p;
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

Result<std::array<cv::Point2f, 68>> landmarks68(const cv::Mat& grey, const cv::Rect& box,
                                                const std::string& modelPath) {
    CV_Assert(grey.type() == CV_8UC1);
    const Predictor& p = sharedPredictor(modelPath);
    if (!p.error.empty()) return makeError(Errc::ModelMissing, p.error);
    dlib::cv_image<unsigned char> img(grey);
    const dlib::rectangle rect(box.x, box.y, box.x + box.width - 1, box.y + box.height - 1);
    const dlib::full_object_detection shape = p.model(img, rect);
    if (shape.num_parts() != 68)
        return makeError(Errc::ModelMissing,
                         "dlib landmark model " + modelPath + " does not give 68 points");
    std::array<cv::Point2f, 68> pts;
    for (unsigned i = 0; i < 68; ++i)
        pts[i] = cv::Point2f(static_cast<float>(shape.part(i).x()),
                             static_cast<float>(shape.part(i).y()));
    return pts;
}

Result<void> preload(const std::string& modelPath) {
    const Predictor& p = sharedPredictor(modelPath);
    if (!p.error.empty()) return makeError(Errc::ModelMissing, p.error);
    (void)sharedDetector();
    return {};
}

}  // namespace headbooth::pipeline::detect::dlibwrap
