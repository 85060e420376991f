#pragma once
// Name tables for config enums: each enum has one constexpr table in its header, used by the
// loader (parsing, error messages, docs) and by code that prints the value (`toString`).

#include <array>
#include <cstddef>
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

}  // namespace headbooth::config
