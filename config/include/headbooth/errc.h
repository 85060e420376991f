#pragma once
// The error and warning codes of every layer, in one enum (docs/architecture.md, "Errors").
// Each code has a stable name, printed in report.json, batch-*.json, the control socket's replies,
// the CLI and the logs. Adding a code: add it to HEADBOOTH_ERROR_CODES below, then decide in
// config/src/visitor_text.cpp whether a booth visitor sees its own sentence for it or it is
// operator-only (a test fails until that is decided).

#include <iosfwd>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

// clang-format off
#define HEADBOOTH_ERROR_CODES(X)                                                                   \
    /* visitor in front of the cameras (detection, input photographs) */                           \
    X(NoFace) X(AmbiguousFace) X(FaceCut) X(NoHead) X(WrongProfileSide) X(UniformImage)            \
    X(ImageTooSmall) X(PlateMismatch) X(SameImage) X(ModelMissing)                                 \
    /* warnings (report.json "warnings"; never a failure) */                                       \
    X(SeveralFaces) X(FaceTurned) X(EyesClosed) X(DlibFallback) X(ClassicApprox)                   \
    X(SkinSilhouette) X(NoTragus) X(LowConfidence) X(PlateUnusable) X(PreviewFailed)               \
    X(TextureFilled)                                                                               \
    /* registration, rig calibration and the fit */                                                \
    X(MissingMidline) X(RegistrationFailed) X(RigMismatch) X(WeakDetection) X(FitFailed)           \
    X(DegenerateFit) X(BoardNotFound) X(CalibrationFailed) X(BadRig)                               \
    /* texture */                                                                                  \
    X(NoOverlap) X(InvalidMesh)                                                                    \
    /* files, images and encoders */                                                               \
    X(NotFound) X(CorruptImage) X(TooLarge) X(Unreadable) X(EmptyImage) X(Unsupported)             \
    X(NotWritable) X(WriteFailed) X(DiskFull) X(EncodeFailed) X(CorruptGlb)                        \
    X(OutputNotDirectory) X(OutputNotEmpty)                                                        \
    /* meshes, the head template and the exported model */                                         \
    X(BadIndex) X(NonFinite) X(BadAttribute) X(DegenerateTriangle) X(EmptyMesh) X(NoUvs)           \
    X(OverlappingUvs) X(UvOutOfRange) X(MissingLandmark) X(NonManifold) X(BadWeights)              \
    X(BadAnnotations) X(BadContour) X(BadFeature) X(BadTemplate) X(EmptyTexture) X(BadTexture)     \
    X(BadNormal) X(BadView)                                                                        \
    /* options, configuration and command input */                                                 \
    X(BadInput) X(BadOption) X(BadConfig) X(BadSize) X(BadQuality) X(BadFixture) X(BadShard)       \
    X(Failed)                                                                                      \
    /* booth: sessions, the daemon, its control socket and batch runs */                           \
    X(BadCapture) X(BrokenCapture) X(BadOutput) X(BadPath) X(BadResponse) X(BadRequest)            \
    X(UnknownCommand)                                                                              \
    X(Forbidden) X(TooLong) X(NoDaemon) X(SocketFailed) X(Locked) X(NotSim) X(Stopping)            \
    X(NoPipeline) X(PipelineUnavailable) X(Internal) X(Cancelled) X(NoReport) X(Unavailable)       \
    X(OutOfOrder) X(Stopped) X(NoCamera)                                                           \
    /* capture hardware (cameras, flash, GPIO) */                                                  \
    X(NoDevice) X(Busy) X(Timeout) X(Disconnected) X(BadFrame) X(NoFlash) X(IoError)               \
    /* display */                                                                                  \
    X(NoDisplay) X(NoMode) X(DrmError) X(EglError) X(GlError) X(ShaderError) X(FontError)          \
    X(NoContext) X(NotBuilt) X(UnknownSurface) X(BadModel)
// clang-format on

namespace headbooth {

enum class Errc {
#define HEADBOOTH_ERRC_ENUMERATOR(name) name,
    HEADBOOTH_ERROR_CODES(HEADBOOTH_ERRC_ENUMERATOR)
#undef HEADBOOTH_ERRC_ENUMERATOR
};

/// The code's stable name ("NoFace"), as printed in JSON, on the CLI and in the logs.
const std::string& errcName(Errc code);
/// The code of a stable name; nullopt for a name that is no code.
std::optional<Errc> errcFromName(std::string_view name);
/// Every code, in declaration order.
std::span<const Errc> allErrcs();

std::ostream& operator<<(std::ostream& os, Errc code);
/// JSON carries a code as its name ("code": "NoFace"), never as a number.
void to_json(nlohmann::json& j, Errc code);
/// Throws nlohmann::json::type_error for a name that is no code.
void from_json(const nlohmann::json& j, Errc& code);

}  // namespace headbooth
