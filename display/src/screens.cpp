#include "headbooth/display/screens.h"

namespace headbooth::display {

ErrorText errorTextFor(const ScreenTexts& texts, Errc code) {
    if (const auto t = visitorText(code)) return {std::string(t->what), std::string(t->todo)};
    return texts.genericError;
}

}  // namespace headbooth::display
