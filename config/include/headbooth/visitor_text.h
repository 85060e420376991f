#pragma once
// The one table of what a booth visitor reads for an error or warning code: the booth state
// machine, the display's error screen and the daemon all take their texts from here. A code is
// either in the visitor table (its own short sentence) or listed as operator-only (the visitor
// sees the generic text; the operator reads the code and message in the logs, `headbooth status`
// and the small detail line of the error screen). A test checks that every Errc is exactly one.
// Detection warnings with a visitor text also say how the booth treats them (warningUse).

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "headbooth/errc.h"

namespace headbooth {

/// What happened, and what to do about it: two short sentences for the screen.
struct VisitorText {
    std::string_view what;
    std::string_view todo;
};

/// What the booth does when detection reports a code as a warning (the head was built).
enum class WarningUse {
    Ignore,  ///< operator-only: the log and report.json carry it
    Retake,  ///< the error screen asks the visitor for new photos
    Note,    ///< the result screen shows the text as a short note under the head
};

/// The visitor's own text for `code`; nullopt when the code is operator-only.
std::optional<VisitorText> visitorText(Errc code);
/// The text for operator-only codes (and for the screens' fallback).
VisitorText genericVisitorText();
/// `what` and `todo` of visitorText(code), or of the generic text, as one sentence pair.
std::string visitorSentence(Errc code);
/// The codes only an operator sees.
std::span<const Errc> operatorOnlyErrcs();
bool isOperatorOnly(Errc code);
/// How the booth treats `code` as a detection warning (Ignore for operator-only codes).
WarningUse warningUse(Errc code);

}  // namespace headbooth
