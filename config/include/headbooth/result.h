#pragma once
// Typed, expected errors for code paths where failure is normal (hardware, bad input, detection).
// Config and start-up code may throw instead; math code checks preconditions and returns these.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

#include "headbooth/errc.h"

namespace headbooth {

/// An error a person can act on: a typed `code` (Errc::NoFace, Errc::Timeout, ...; its stable
/// name via errcName) and a sentence for the operator. What a booth visitor reads for a code is
/// in visitor_text.h.
struct Error {
    Errc code = Errc::Internal;
    std::string message;
};

/// Either a value or an Error. Small stand-in for C++23 std::expected.
template <typename T>
class Result {
public:
    Result(T value) : data_(std::move(value)) {}          // NOLINT(google-explicit-constructor)
    Result(Error error) : data_(std::move(error)) {}      // NOLINT(google-explicit-constructor)

    bool ok() const { return std::holds_alternative<T>(data_); }
    explicit operator bool() const { return ok(); }

    T& value() & { assert(ok()); return std::get<T>(data_); }
    const T& value() const& { assert(ok()); return std::get<T>(data_); }
    T&& value() && { assert(ok()); return std::get<T>(std::move(data_)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    const Error& error() const { assert(!ok()); return std::get<Error>(data_); }

private:
    std::variant<T, Error> data_;
};

/// Result of an operation with no value.
template <>
class Result<void> {
public:
    Result() = default;
    Result(Error error) : error_(std::move(error)), failed_(true) {}  // NOLINT

    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }
    const Error& error() const { assert(failed_); return error_; }

private:
    Error error_;
    bool failed_ = false;
};

inline Error makeError(Errc code, std::string message) {
    return Error{code, std::move(message)};
}

}  // namespace headbooth
