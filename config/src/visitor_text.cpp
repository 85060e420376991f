#include "headbooth/visitor_text.h"

#include <algorithm>

namespace headbooth {

namespace {

struct Entry {
    Errc code;
    VisitorText text;
    WarningUse warning = WarningUse::Ignore;  ///< for the detection warnings
};

// Short sentences a visitor can act on. WrongProfileSide is a set-up fault, so its text is for
// the staff the visitor calls.
constexpr Entry kVisitor[] = {
    {Errc::NoFace,
     {"We couldn't see your face.", "Please look at the front camera and press again."}},
    {Errc::AmbiguousFace,
     {"We saw more than one face.", "Please stand alone in the booth and press again."}},
    {Errc::FaceCut,
     {"Your face was cut off at the edge of the picture.",
      "Please stand in the middle, look at the front camera and press again."}},
    {Errc::NoHead,
     {"The side camera couldn't see your head.",
      "Please stand on the marks, look straight ahead and press again."}},
    {Errc::WrongProfileSide,
     {"The side camera sees the other side of the head than it is set up for.",
      "Please ask staff to check pipeline.profile_side in the booth configuration."}},
    // Detection warnings the visitor can act on. Closed eyes and a turned face would be built
    // into the head (a blank stare, a lopsided fit): the booth asks for a retake. Another face
    // in the picture does not change the head of the person in front: a note suffices.
    {Errc::EyesClosed,
     {"Your eyes were closed in the photo.", "Please keep your eyes open and press again."},
     WarningUse::Retake},
    {Errc::FaceTurned,
     {"Your face was turned away from the front camera.",
      "Please look straight into the front camera and press again."},
     WarningUse::Retake},
    {Errc::SeveralFaces,
     {"Someone else was in the picture too.", "We made the head of the person in front."},
     WarningUse::Note},
    {Errc::UniformImage,
     {"A camera took a blank picture.",
      "Please press again. If it happens again, ask staff for help."}},
    {Errc::MissingMidline,
     {"We couldn't see your profile clearly.",
      "Please stand on the marks, look straight ahead and press again."}},
    {Errc::RegistrationFailed,
     {"We couldn't line up your two photos.", "Please stand still on the marks and press again."}},
    {Errc::FitFailed,
     {"We couldn't build your head from these photos.", "Please press the button to try again."}},
    {Errc::Cancelled,
     {"Building your head took too long.", "Please press the button to try again."}},
    {Errc::NoFlash,
     {"The flash didn't fire.", "Please press again. If it happens again, ask staff for help."}},
    {Errc::Timeout,
     {"A camera didn't answer in time.",
      "Please press again. If it happens again, ask staff for help."}},
    {Errc::BadFrame,
     {"A camera sent a broken picture.",
      "Please press again. If it happens again, ask staff for help."}},
    {Errc::Disconnected,
     {"A camera was disconnected.", "Please wait a moment or ask staff for help."}},
    {Errc::DiskFull, {"This booth is out of order (storage full).", "Please ask staff for help."}},
    {Errc::Unavailable,
     {"This booth is not available right now.",
      "A camera is being restarted. Please wait a moment."}},
    {Errc::OutOfOrder, {"This booth is out of order.", "Please ask staff for help."}},
    {Errc::NoPipeline,
     {"Your photos are saved.",
      "This booth cannot build heads right now; staff will process them."}},
};

// Codes a visitor cannot act on: configuration, files, the head template, the control socket,
// the display, and detection warnings about how the head was found rather than about the
// visitor. The error screen shows the generic text and the code in its detail line.
constexpr Errc kOperatorOnly[] = {
    Errc::ImageTooSmall,
    Errc::PlateMismatch,
    Errc::SameImage,
    Errc::ModelMissing,
    Errc::DlibFallback,
    Errc::ClassicApprox,
    Errc::SkinSilhouette,
    Errc::NoTragus,
    Errc::LowConfidence,
    Errc::PlateUnusable,
    Errc::PreviewFailed,
    Errc::TextureFilled,
    Errc::RigMismatch,
    Errc::WeakDetection,
    Errc::DegenerateFit,
    Errc::BoardNotFound,
    Errc::CalibrationFailed,
    Errc::BadRig,
    Errc::NoOverlap,
    Errc::InvalidMesh,
    Errc::NotFound,
    Errc::CorruptImage,
    Errc::TooLarge,
    Errc::Unreadable,
    Errc::EmptyImage,
    Errc::Unsupported,
    Errc::NotWritable,
    Errc::WriteFailed,
    Errc::EncodeFailed,
    Errc::CorruptGlb,
    Errc::OutputNotDirectory,
    Errc::OutputNotEmpty,
    Errc::BadIndex,
    Errc::NonFinite,
    Errc::BadAttribute,
    Errc::DegenerateTriangle,
    Errc::EmptyMesh,
    Errc::NoUvs,
    Errc::OverlappingUvs,
    Errc::UvOutOfRange,
    Errc::MissingLandmark,
    Errc::NonManifold,
    Errc::BadWeights,
    Errc::BadAnnotations,
    Errc::BadContour,
    Errc::BadFeature,
    Errc::BadTemplate,
    Errc::EmptyTexture,
    Errc::BadTexture,
    Errc::BadNormal,
    Errc::BadView,
    Errc::BadInput,
    Errc::BadOption,
    Errc::BadConfig,
    Errc::BadSize,
    Errc::BadQuality,
    Errc::BadFixture,
    Errc::BadShard,
    Errc::Failed,
    Errc::BadCapture,
    Errc::BrokenCapture,
    Errc::BadOutput,
    Errc::BadPath,
    Errc::BadResponse,
    Errc::BadRequest,
    Errc::UnknownCommand,
    Errc::Forbidden,
    Errc::TooLong,
    Errc::NoDaemon,
    Errc::SocketFailed,
    Errc::Locked,
    Errc::NotSim,
    Errc::Stopping,
    Errc::PipelineUnavailable,
    Errc::Internal,
    Errc::NoReport,
    Errc::Stopped,
    Errc::NoCamera,
    Errc::NoDevice,
    Errc::Busy,
    Errc::IoError,
    Errc::NoDisplay,
    Errc::NoMode,
    Errc::DrmError,
    Errc::EglError,
    Errc::GlError,
    Errc::ShaderError,
    Errc::FontError,
    Errc::NoContext,
    Errc::NotBuilt,
    Errc::UnknownSurface,
    Errc::BadModel,
};

const Entry* find(Errc code) {
    for (const Entry& e : kVisitor)
        if (e.code == code) return &e;
    return nullptr;
}

}  // namespace

std::optional<VisitorText> visitorText(Errc code) {
    if (const Entry* e = find(code)) return e->text;
    return std::nullopt;
}

VisitorText genericVisitorText() {
    return {"Something went wrong.", "Please press the button to try again."};
}

std::string visitorSentence(Errc code) {
    const VisitorText t = visitorText(code).value_or(genericVisitorText());
    return std::string(t.what) + " " + std::string(t.todo);
}

std::span<const Errc> operatorOnlyErrcs() {
    return kOperatorOnly;
}

WarningUse warningUse(Errc code) {
    const Entry* e = find(code);
    return e ? e->warning : WarningUse::Ignore;
}

bool isOperatorOnly(Errc code) {
    return std::find(std::begin(kOperatorOnly), std::end(kOperatorOnly), code) !=
           std::end(kOperatorOnly);
}

}  // namespace headbooth
