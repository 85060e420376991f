#pragma once
// Declarative field tables for the config structs (private to headbooth::config).
//
// Each subsystem's `describe(Schema<S>&)` (config/src/<subsystem>.cpp) lists its keys once:
//
//   s.field("flash_pulse", &RigConfig::flashPulse, "Flash trigger pulse width.")
//       .range(100us, 1s);
//
// From these rows come parsing, type and range checks, unknown-key detection with suggestions,
// `config dump`, the example file and docs/config.md. Defaults are the struct's member
// initialisers (read from a default-constructed Config), so they are written only once.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "headbooth/config/config.h"

namespace headbooth::config::detail {

/// One TOML value, decoupled from toml++ so that only the loader includes the parser.
struct Value {
    enum class Kind { String, Integer, Float, Boolean, DateTime, Array, Table };
    Kind kind = Kind::String;
    std::string text;
    std::int64_t integer = 0;
    double real = 0;
    bool boolean = false;
    std::vector<Value> items;
    int line = 0;
};

/// "a string", "an integer 42", ... for "expected X, got Y" messages.
std::string describeValue(const Value& v);
/// A TOML basic string literal with all necessary escapes.
std::string quote(std::string_view s);

template <typename T>
struct Tag {};

// Scalar conversions, one overload per supported type (config/src/schema.cpp). Each returns
// false and sets `error` to a sentence that completes "<key>: ".
bool parseScalar(const Value& v, bool& out, std::string& error);
bool parseScalar(const Value& v, int& out, std::string& error);
bool parseScalar(const Value& v, std::int64_t& out, std::string& error);
bool parseScalar(const Value& v, double& out, std::string& error);
bool parseScalar(const Value& v, std::string& out, std::string& error);
bool parseScalar(const Value& v, Duration& out, std::string& error);
bool parseScalar(const Value& v, ByteSize& out, std::string& error);
bool parseScalar(const Value& v, Rgb8& out, std::string& error);
bool parseScalar(const Value& v, GpioLineRef& out, std::string& error);
std::string toToml(bool v);
std::string toToml(int v);
std::string toToml(std::int64_t v);
std::string toToml(double v);
std::string toToml(const std::string& v);
std::string toToml(Duration v);
std::string toToml(ByteSize v);
std::string toToml(Rgb8 v);
std::string toToml(const GpioLineRef& v);
std::string typeName(Tag<bool>);
std::string typeName(Tag<int>);
std::string typeName(Tag<std::int64_t>);
std::string typeName(Tag<double>);
std::string typeName(Tag<std::string>);
std::string typeName(Tag<Duration>);
std::string typeName(Tag<ByteSize>);
std::string typeName(Tag<Rgb8>);
std::string typeName(Tag<GpioLineRef>);

/// Closest candidate by edit distance (optimal string alignment), if it is close enough to be
/// a plausible typo of `word`.
std::optional<std::string> closest(std::string_view word,
                                   const std::vector<std::string>& candidates);

/// Collects problems of a cross-key check; `key` is relative to the section.
class Checker {
  public:
    void fail(std::string key, std::string message) {
        problems.emplace_back(std::move(key), std::move(message));
    }
    std::vector<std::pair<std::string, std::string>> problems;
};

/// Type-erased description of one key.
struct FieldDesc {
    std::string key;
    std::string doc;
    std::function<bool(void* section, const Value&, std::string& error)> parse;
    std::function<std::string(const void* section)> toToml;
    std::function<std::string()> type;        ///< "duration", "one of: a, b"
    std::function<std::string()> constraint;  ///< "100us – 1s" or ""
};

/// Type-erased description of one [section] and its subsections.
struct SectionDesc {
    std::string key;
    std::string doc;
    std::function<void*(void* parent)> access;  ///< the section inside its parent
    std::vector<FieldDesc> fields;
    std::vector<SectionDesc> children;
    std::vector<std::function<void(const void* section, Checker&)>> validators;
    /// Keys this section no longer has, each with the reason; setting one is an error that
    /// says so (rather than "unknown key").
    std::vector<std::pair<std::string, std::string>> removed;

    const FieldDesc* field(std::string_view k) const {
        for (const FieldDesc& f : fields)
            if (f.key == k) return &f;
        return nullptr;
    }
    const SectionDesc* child(std::string_view k) const {
        for (const SectionDesc& c : children)
            if (c.key == k) return &c;
        return nullptr;
    }
    const std::string* removedReason(std::string_view k) const {
        for (const auto& [key, reason] : removed)
            if (key == k) return &reason;
        return nullptr;
    }
};

template <typename T>
struct Inner {
    using type = T;
};
template <typename T>
struct Inner<std::optional<T>> {
    using type = T;
};
template <typename T>
struct Inner<std::vector<T>> {
    using type = T;
};
template <typename T>
inline constexpr bool kIsOptional = false;
template <typename T>
inline constexpr bool kIsOptional<std::optional<T>> = true;
template <typename T>
inline constexpr bool kIsVector = false;
template <typename T>
inline constexpr bool kIsVector<std::vector<T>> = true;

/// Constraints on one key's (inner) value type U.
template <typename U>
struct Spec {
    std::optional<U> lo, hi;
    std::vector<U> allowed;                        ///< explicit value list (numbers)
    std::vector<std::pair<U, std::string>> names;  ///< enum names
    std::function<std::string(const U&)> check;    ///< returns "" or the problem
    std::string unit;                              ///< shown in docs ("px", "mm", "°/s")
    std::string autoWord = "auto";                 ///< the string meaning nullopt
};

inline std::string plain(std::string s) {
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
    return s;
}

template <typename U>
std::string innerToToml(const Spec<U>& spec, const U& v) {
    if constexpr (std::is_enum_v<U>) {
        for (const auto& [value, name] : spec.names)
            if (value == v) return quote(name);
        return quote("?");
    } else {
        return toToml(v);
    }
}

template <typename U>
std::string joinNames(const Spec<U>& spec) {
    std::string out;
    if constexpr (std::is_enum_v<U>) {
        for (const auto& entry : spec.names) out += (out.empty() ? "" : ", ") + entry.second;
    } else {
        for (const U& v : spec.allowed) out += (out.empty() ? "" : ", ") + plain(toToml(v));
    }
    return out;
}

template <typename U>
bool parseInner(const Spec<U>& spec, const Value& v, U& out, std::string& error) {
    if constexpr (std::is_enum_v<U>) {
        std::vector<std::string> candidates;
        for (const auto& entry : spec.names) candidates.push_back(entry.second);
        if (v.kind != Value::Kind::String) {
            error = "expected one of " + joinNames(spec) + ", got " + describeValue(v);
            return false;
        }
        for (const auto& [value, name] : spec.names)
            if (name == v.text) {
                out = value;
                return true;
            }
        error = quote(v.text) + " is not one of " + joinNames(spec);
        if (auto near = closest(v.text, candidates)) error += " (did you mean \"" + *near + "\"?)";
        return false;
    } else {
        U tmp{};
        if (!parseScalar(v, tmp, error)) return false;
        if constexpr (requires(U a) { a < a; }) {
            if ((spec.lo && tmp < *spec.lo) || (spec.hi && *spec.hi < tmp)) {
                error =
                    plain(toToml(tmp)) + " is out of range (" +
                    (spec.lo && spec.hi ? plain(toToml(*spec.lo)) + " to " + plain(toToml(*spec.hi))
                     : spec.lo          ? "at least " + plain(toToml(*spec.lo))
                                        : "at most " + plain(toToml(*spec.hi))) +
                    (spec.unit.empty() ? "" : " " + spec.unit) + ")";
                return false;
            }
        }
        if (!spec.allowed.empty() &&
            std::find(spec.allowed.begin(), spec.allowed.end(), tmp) == spec.allowed.end()) {
            error = plain(toToml(tmp)) + " is not one of " + joinNames(spec);
            return false;
        }
        if (spec.check) {
            std::string problem = spec.check(tmp);
            if (!problem.empty()) {
                error = std::move(problem);
                return false;
            }
        }
        out = std::move(tmp);
        return true;
    }
}

template <typename U>
std::string innerType(const Spec<U>& spec) {
    if constexpr (std::is_enum_v<U>) {
        return "one of " + joinNames(spec);
    } else {
        std::string t = typeName(Tag<U>{});
        if (!spec.allowed.empty()) t += ", one of " + joinNames(spec);
        return t;
    }
}

template <typename U>
std::string innerConstraint(const Spec<U>& spec) {
    if constexpr (!std::is_enum_v<U> && requires(U a) { a < a; }) {
        const std::string unit = spec.unit.empty() ? "" : " " + spec.unit;
        if (spec.lo && spec.hi)
            return plain(toToml(*spec.lo)) + " to " + plain(toToml(*spec.hi)) + unit;
        if (spec.lo) return "at least " + plain(toToml(*spec.lo)) + unit;
        if (spec.hi) return "at most " + plain(toToml(*spec.hi)) + unit;
    }
    return spec.unit;
}

/// Chainable options of one field row.
template <typename T>
class FieldBuilder {
  public:
    using U = typename Inner<T>::type;
    explicit FieldBuilder(std::shared_ptr<Spec<U>> spec) : spec_(std::move(spec)) {}
    FieldBuilder& range(U lo, U hi) {
        spec_->lo = std::move(lo);
        spec_->hi = std::move(hi);
        return *this;
    }
    FieldBuilder& min(U lo) {
        spec_->lo = std::move(lo);
        return *this;
    }
    FieldBuilder& oneOf(std::vector<U> values) {
        spec_->allowed = std::move(values);
        return *this;
    }
    template <typename E, std::size_t N>
    FieldBuilder& names(const EnumTable<E, N>& table) {
        for (const auto& entry : table)
            spec_->names.emplace_back(entry.value, std::string(entry.name));
        return *this;
    }
    /// Like names(), without the entries listed in `except`.
    template <typename E, std::size_t N>
    FieldBuilder& names(const EnumTable<E, N>& table, std::initializer_list<E> except) {
        for (const auto& entry : table)
            if (std::find(except.begin(), except.end(), entry.value) == except.end())
                spec_->names.emplace_back(entry.value, std::string(entry.name));
        return *this;
    }
    FieldBuilder& check(std::function<std::string(const U&)> fn) {
        spec_->check = std::move(fn);
        return *this;
    }
    FieldBuilder& unit(std::string u) {
        spec_->unit = std::move(u);
        return *this;
    }
    FieldBuilder& autoWord(std::string w) {
        spec_->autoWord = std::move(w);
        return *this;
    }

  private:
    std::shared_ptr<Spec<U>> spec_;
};

template <typename S>
class Schema;

// The field tables, one per section struct (config/src/<subsystem>.cpp).
void describe(Schema<Config>& s);
void describe(Schema<CamerasConfig>& s);
void describe(Schema<CameraConfig>& s);
void describe(Schema<CameraControls>& s);
void describe(Schema<CameraFixture>& s);
void describe(Schema<GpioConfig>& s);
void describe(Schema<GpioButtonConfig>& s);
void describe(Schema<GpioFlashConfig>& s);
void describe(Schema<GpioLedConfig>& s);
void describe(Schema<RigConfig>& s);
void describe(Schema<PipelineConfig>& s);
void describe(Schema<PipelineDetectConfig>& s);
void describe(Schema<PipelineFitConfig>& s);
void describe(Schema<PipelineTextureConfig>& s);
void describe(Schema<PipelineExportConfig>& s);
void describe(Schema<DisplayConfig>& s);
void describe(Schema<TurntableConfig>& s);
void describe(Schema<ScreenTexts>& s);
void describe(Schema<StorageConfig>& s);
void describe(Schema<RetentionConfig>& s);
void describe(Schema<BatchConfig>& s);
void describe(Schema<BoothConfig>& s);
void describe(Schema<LoggingConfig>& s);
void describe(Schema<LogCategoryLevels>& s);

template <typename S>
class Schema {
  public:
    explicit Schema(SectionDesc& desc) : desc_(desc) {}

    /// One key: its TOML name, the member it sets, and a one-sentence doc.
    template <typename T>
    FieldBuilder<T> field(std::string key, T S::*member, std::string doc) {
        using U = typename Inner<T>::type;
        auto spec = std::make_shared<Spec<U>>();
        FieldDesc f;
        f.key = std::move(key);
        f.doc = std::move(doc);
        f.parse = [spec, member](void* obj, const Value& v, std::string& error) {
            T& target = static_cast<S*>(obj)->*member;
            if constexpr (kIsOptional<T>) {
                if (v.kind == Value::Kind::String && v.text == spec->autoWord) {
                    target.reset();
                    return true;
                }
                U inner{};
                if (!parseInner(*spec, v, inner, error)) {
                    if (error.find("out of range") == std::string::npos)
                        error += " (or \"" + spec->autoWord + "\")";
                    return false;
                }
                target = std::move(inner);
                return true;
            } else if constexpr (kIsVector<T>) {
                if (v.kind != Value::Kind::Array) {
                    error =
                        "expected an array of " + innerType(*spec) + ", got " + describeValue(v);
                    return false;
                }
                T items;
                for (std::size_t i = 0; i < v.items.size(); ++i) {
                    U inner{};
                    if (!parseInner(*spec, v.items[i], inner, error)) {
                        error = "item " + std::to_string(i + 1) + ": " + error;
                        return false;
                    }
                    if (std::find(items.begin(), items.end(), inner) != items.end()) {
                        error = "item " + std::to_string(i + 1) + ": " + innerToToml(*spec, inner) +
                                " is listed twice";
                        return false;
                    }
                    items.push_back(std::move(inner));
                }
                target = std::move(items);
                return true;
            } else {
                return parseInner(*spec, v, target, error);
            }
        };
        f.toToml = [spec, member](const void* obj) {
            const T& value = static_cast<const S*>(obj)->*member;
            if constexpr (kIsOptional<T>) {
                return value ? innerToToml(*spec, *value) : quote(spec->autoWord);
            } else if constexpr (kIsVector<T>) {
                std::string out = "[";
                for (std::size_t i = 0; i < value.size(); ++i)
                    out += (i ? ", " : "") + innerToToml(*spec, value[i]);
                return out + "]";
            } else {
                return innerToToml(*spec, value);
            }
        };
        f.type = [spec] {
            if constexpr (kIsOptional<T>)
                return "\"" + spec->autoWord + "\" or " + innerType(*spec);
            else if constexpr (kIsVector<T>)
                return "array of " + innerType(*spec);
            else
                return innerType(*spec);
        };
        f.constraint = [spec] { return innerConstraint(*spec); };
        desc_.fields.push_back(std::move(f));
        return FieldBuilder<T>(std::move(spec));
    }

    /// A [subsection] held in member `member`, described by describe(Schema<C>&).
    template <typename C>
    void section(std::string key, C S::*member, std::string doc) {
        SectionDesc child;
        child.key = std::move(key);
        child.doc = std::move(doc);
        child.access = [member](void* parent) -> void* {
            return &(static_cast<S*>(parent)->*member);
        };
        Schema<C> sub(child);
        describe(sub);
        desc_.children.push_back(std::move(child));
    }

    /// A key that was removed: setting it is an error naming it as removed, with `reason`
    /// (what to do instead). Listed under the section in docs/config.md.
    void removed(std::string key, std::string reason) {
        desc_.removed.emplace_back(std::move(key), std::move(reason));
    }

    /// A check across keys of this section, run on the merged result of all files.
    void validate(std::function<void(const S&, Checker&)> fn) {
        desc_.validators.push_back([fn = std::move(fn)](const void* obj, Checker& c) {
            fn(*static_cast<const S*>(obj), c);
        });
    }

  private:
    SectionDesc& desc_;
};

/// The root schema (all sections), built once.
const SectionDesc& rootSchema();

}  // namespace headbooth::config::detail
