#pragma once
// Booth screens (issue 8 §3): what the visitor sees in each booth state, and the texts on them.
// Texts are plain UTF-8 strings so an operator can translate them (config maps onto ScreenTexts).

#include <map>
#include <string>

namespace headbooth::display {

enum class ScreenKind { Idle, Countdown, Capturing, Processing, Result, Error };

const char* toString(ScreenKind kind);

/// The screen to show and its live data.
struct Screen {
    ScreenKind kind = ScreenKind::Idle;
    int countdown = 3;        ///< Countdown: the number shown (3, 2, 1)
    std::string stage;        ///< Processing: pipeline stage ("detect", "fit", "texture", ...)
    double progress = 0.0;    ///< Processing: overall fraction done, 0..1
    std::string sessionId;    ///< Result: the session's short id shown to the visitor
    std::string errorCode;    ///< Error: Error::code, selects ScreenTexts::errors
    std::string errorDetail;  ///< Error: operator detail, shown small at the bottom
};

/// A visitor-facing error: what happened, what to do.
struct ErrorText {
    std::string what;
    std::string todo;
};

/// Every string on the booth screens. Defaults are English.
struct ScreenTexts {
    std::string idleTitle = "Make your own 3D head";
    std::string idleInstructions = "Look at the front camera and press the button.";
    std::string noPreview = "Camera starting…";
    std::string countdownHint = "Look at the front camera and hold still";
    std::string processingTitle = "Building your 3D head…";
    std::string resultTitle = "Here you are!";
    std::string resultIdLabel = "Your code:";
    std::string resultFooter = "Press the button for a new photo.";
    ErrorText genericError{"Something went wrong.", "Please press the button to try again."};
    /// Per Error::code; codes not listed use genericError.
    std::map<std::string, ErrorText> errors = {
        {"NoFace",
         {"We couldn't see your face.", "Please look at the front camera and press again."}},
        {"TwoFaces",
         {"We saw more than one face.", "Please stand alone in the booth and press again."}},
        {"FaceCut",
         {"Your face was cut off at the edge of the picture.",
          "Please stand in the middle, look at the front camera and press again."}},
        {"NoProfile",
         {"We couldn't see you from the side.", "Please stand on the marks and press again."}},
        {"NoFlash",
         {"The flash didn't fire.", "Please press again. If it happens again, call staff."}},
        {"Timeout",
         {"A camera didn't answer in time.",
          "Please press again. If it happens again, call staff."}},
    };
    /// Processing: visitor-facing label per pipeline stage; unknown stages show their name.
    std::map<std::string, std::string> stages = {
        {"detect", "Finding your face"}, {"register", "Lining up the photos"},
        {"fit", "Shaping your head"},    {"texture", "Painting your skin"},
        {"export", "Saving your head"},  {"render", "Almost there"},
    };
};

}  // namespace headbooth::display
