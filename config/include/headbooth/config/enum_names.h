#pragma once
// Name tables for config enums: each enum has one constexpr table in its header, used by the
// loader (parsing, error messages, docs) and by code that prints the value (`toString`).

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace headbooth::config {

template <typename E>
struct EnumName {
    E value;
    std::string_view name;
};

template <typename E, std::size_t N>
using EnumTable = std::array<EnumName<E>, N>;

template <typename E, std::size_t N>
constexpr std::string_view nameOf(const EnumTable<E, N>& table, E value) {
    for (const auto& entry : table)
        if (entry.value == value) return entry.name;
    return "?";
}

/// The value named `name` (exact, case-sensitive), if the table has it.
template <typename E, std::size_t N>
constexpr std::optional<E> valueOf(const EnumTable<E, N>& table, std::string_view name) {
    for (const auto& entry : table)
        if (entry.name == name) return entry.value;
    return std::nullopt;
}

/// The names in table order for a message: "a, b or c".
template <typename E, std::size_t N>
std::string nameList(const EnumTable<E, N>& table) {
    std::string out;
    for (std::size_t i = 0; i < N; ++i) {
        if (i > 0) out += i + 1 == N ? " or " : ", ";
        out += table[i].name;
    }
    return out;
}

}  // namespace headbooth::config
