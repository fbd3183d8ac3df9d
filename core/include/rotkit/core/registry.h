// Name lookup for the registries of rotkit's modules (average's mean methods,
// estimate's solvers, data's formats, graph's methods): each module keeps one
// table of entries with a `name` field, and the command line, the Python
// bindings, the benchmarks and the typed tests iterate over that table
// instead of keeping lists of their own. One lookup rule for all of them: an
// exact, case-sensitive match, and an error that names every accepted name.
#pragma once

#include <iterator>
#include <string>
#include <string_view>

#include "rotkit/core/error.h"

namespace rotkit {

/// "a, b, c" from the `name` of every entry in `table` (any range of entries).
template <class Table>
std::string registry_names(const Table& table, const char* separator = ", ") {
  std::string out;
  for (const auto& entry : table) {
    if (!out.empty()) out += separator;
    out += entry.name;
  }
  return out;
}

/// The entry of `table` called `name`, or nullptr.
template <class Table>
auto find_in_registry(const Table& table, std::string_view name) -> decltype(&*std::begin(table)) {
  for (const auto& entry : table) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

/// The entry of `table` called `name`; throws InvalidInput
/// "unknown <what> 'NAME' (expected a, b or c)" otherwise.
template <class Table>
const auto& lookup_in_registry(const Table& table, std::string_view name, const char* what) {
  if (const auto* entry = find_in_registry(table, name)) return *entry;
  throw InvalidInput(std::string("unknown ") + what + " " + quote_for_message(name) + " (expected " +
                     registry_names(table) + ")");
}

}  // namespace rotkit
