#pragma once
// Booth screens: what the visitor sees in each booth state, and the texts on them.
// Texts are plain UTF-8 strings so an operator can translate them (config maps onto ScreenTexts).

#include <map>
#include <string>

#include "headbooth/errc.h"
#include "headbooth/visitor_text.h"

namespace headbooth::display {

enum class ScreenKind { Idle, Countdown, Capturing, Processing, Result, Error };

const char* toString(ScreenKind kind);

/// The screen to show and its live data.
struct Screen {
    ScreenKind kind = ScreenKind::Idle;
    int countdown = 3;      ///< Countdown: the number shown (3, 2, 1)
    std::string stage;      ///< Processing: pipeline stage ("detect", "fit", "texture", ...)
    double progress = 0.0;  ///< Processing: overall fraction done, 0..1
    std::string sessionId;  ///< Result: the session's short id shown to the visitor
    std::string note;       ///< Result: a warning's visitor text (visitor_text.h), or empty
    Errc errorCode = Errc::Internal;  ///< Error: what happened; its text is visitorText()
    std::string errorDetail;          ///< Error: operator detail, shown small at the bottom
};

/// A visitor-facing error: what happened, what to do.
struct ErrorText {
    std::string what;
    std::string todo;
};

struct ScreenTexts;
/// The two lines of the error screen for `code`: its visitor text (visitor_text.h), or
/// `texts.genericError` for an operator-only code.
ErrorText errorTextFor(const ScreenTexts& texts, Errc code);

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
    /// For codes without a visitor text of their own (visitor_text.h: operator-only codes).
    ErrorText genericError{std::string(genericVisitorText().what),
                           std::string(genericVisitorText().todo)};
    /// Processing: visitor-facing label per pipeline stage; unknown stages show their name.
    std::map<std::string, std::string> stages = {
        {"detect", "Finding your face"}, {"register", "Lining up the photos"},
        {"fit", "Shaping your head"},    {"texture", "Painting your skin"},
        {"export", "Saving your head"},  {"render", "Almost there"},
    };
};

}  // namespace headbooth::display
