// Background plate storage (background_plate.h).
#include "headbooth/pipeline/detect/background_plate.h"

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace headbooth::pipeline::detect {

namespace fs = std::filesystem;

bool isPlateCamera(const std::string& camera) {
    return camera == "front" || camera == "profile";
}

std::string platePath(const std::string& dir, const std::string& camera) {
    return (fs::path(dir) / (camera + ".png")).string();
}

Result<void> storePlate(const std::string& dir, const std::string& camera,
                        const core::Image8& image) {
    if (!isPlateCamera(camera))
        return makeError(Errc::BadInput, "background plate: unknown camera '" + camera +
                                             "' (use front or profile)");
    if (image.width <= 0 || image.height <= 0 || image.data.empty())
        return makeError(Errc::BadInput, camera + " camera: the background plate image is empty");
    if (dir.empty())
        return makeError(Errc::NotWritable,
                         "background plate: no directory configured (pipeline.detect."
                         "background_dir and storage.state_dir are empty)");
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
        return makeError(Errc::NotWritable,
                         "background plate directory " + dir +
                             " cannot be created: " + (ec ? ec.message() : "not a directory") +
                             " (check storage.state_dir and its permissions)");
    // writeImage's own temp + rename would fail late and with a less helpful message on a
    // read-only directory; test writability first.
    if (::access(dir.c_str(), W_OK) != 0)
        return makeError(Errc::NotWritable, "background plate directory " + dir +
                                                " is not writable by this user (check "
                                                "storage.state_dir and its permissions)");
    const std::string path = platePath(dir, camera);
    if (auto w = core::writeImage(path, image); !w)
        return makeError(Errc::NotWritable, "background plate " + path + ": " + w.error().message);
    return {};
}

Result<std::optional<core::Image8>> loadPlate(const std::string& dir, const std::string& camera) {
    if (dir.empty() || !isPlateCamera(camera)) return std::optional<core::Image8>{};
    const std::string path = platePath(dir, camera);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return std::optional<core::Image8>{};
    auto img = core::readImage(path);
    if (!img) {
        std::string msg = img.error().message;
        if (msg.find(path) == std::string::npos) msg = path + ": " + msg;
        return makeError(img.error().code, camera + " camera: background plate " + msg +
                                               "; capture a new one with `headbooth calibrate "
                                               "background --camera " +
                                               camera + "`");
    }
    return std::optional<core::Image8>(std::move(*img));
}

Result<std::optional<core::Image8>> loadPlateFor(const std::string& dir, const std::string& camera,
                                                 const core::Image8& photo) {
    auto plate = loadPlate(dir, camera);
    if (!plate) return makeError(Errc::PlateUnusable, plate.error().message + "; not used");
    if (*plate && ((*plate)->width != photo.width || (*plate)->height != photo.height))
        return makeError(Errc::PlateUnusable,
                         camera + " camera: the background plate " + platePath(dir, camera) +
                             " is " + std::to_string((*plate)->width) + "x" +
                             std::to_string((*plate)->height) + " but the photo is " +
                             std::to_string(photo.width) + "x" + std::to_string(photo.height) +
                             "; not used (capture a new one with `headbooth calibrate "
                             "background --camera " +
                             camera + "`)");
    return plate;
}

}  // namespace headbooth::pipeline::detect
