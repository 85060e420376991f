// The JPEG integrity check behind probeImage (image_io.cpp): libjpeg decodes damaged entropy-
// coded data with a warning and grey or smeared blocks where the data is wrong, and OpenCV only
// prints that warning. A photo decoded that way is not the visitor's photo, so it is refused as
// CorruptImage here instead of failing later as "no face".
#include "jpeg_check.h"

#include <csetjmp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <jpeglib.h>

namespace headbooth::pipeline::core::detail {

namespace {

struct ErrorManager {
    jpeg_error_mgr pub;  // first member: libjpeg hands back a pointer to it
    std::jmp_buf jump;
    int warnings = 0;
    std::string first;  // the decoder's first warning or the fatal error
};

void onError(j_common_ptr cinfo) {
    auto* err = reinterpret_cast<ErrorManager*>(cinfo->err);
    char text[JMSG_LENGTH_MAX];
    (*cinfo->err->format_message)(cinfo, text);
    err->first = text;
    std::longjmp(err->jump, 1);
}

// msg_level −1 is a warning (corrupt data); 0 and above are trace messages, ignored.
void onMessage(j_common_ptr cinfo, int level) {
    if (level >= 0) return;
    auto* err = reinterpret_cast<ErrorManager*>(cinfo->err);
    if (err->warnings++ == 0) {
        char text[JMSG_LENGTH_MAX];
        (*cinfo->err->format_message)(cinfo, text);
        err->first = text;
    }
}

}  // namespace

Result<void> checkJpegData(const std::string& path) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                         &std::fclose);
    if (!file) return makeError(Errc::Unreadable, path + ": cannot read");
    jpeg_decompress_struct cinfo{};
    ErrorManager err;
    cinfo.err = jpeg_std_error(&err.pub);
    err.pub.error_exit = &onError;
    err.pub.emit_message = &onMessage;
    // Nothing with a destructor is created between here and the last libjpeg call: a longjmp
    // back to this point skips no C++ cleanup.
    if (setjmp(err.jump) != 0) {
        jpeg_destroy_decompress(&cinfo);
        return makeError(Errc::CorruptImage, path + ": cannot decode the JPEG: " + err.first);
    }
    jpeg_create_decompress(&cinfo);
    jpeg_stdio_src(&cinfo, file.get());
    jpeg_read_header(&cinfo, TRUE);
    // Every entropy-coded bit is still decoded at 1/8 scale (only the inverse DCT is smaller),
    // so damage anywhere in the data is found at a fraction of a full decode's cost.
    cinfo.scale_num = 1;
    cinfo.scale_denom = 8;
    cinfo.dct_method = JDCT_IFAST;
    cinfo.do_fancy_upsampling = FALSE;
    jpeg_start_decompress(&cinfo);
    std::vector<JSAMPLE> row(static_cast<std::size_t>(cinfo.output_width) *
                             static_cast<std::size_t>(cinfo.output_components));
    JSAMPROW rows[1] = {row.data()};
    while (cinfo.output_scanline < cinfo.output_height) jpeg_read_scanlines(&cinfo, rows, 1);
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    if (err.warnings > 0)
        return makeError(
            Errc::CorruptImage,
            path + ": the JPEG data is damaged (the decoder reports \"" + err.first + "\"" +
                (err.warnings > 1 ? " and " + std::to_string(err.warnings - 1) + " more problem(s)"
                                  : std::string()) +
                "); take or copy the photo again");
    return {};
}

}  // namespace headbooth::pipeline::core::detail
