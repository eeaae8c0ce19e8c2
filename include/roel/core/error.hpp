#pragma once
/// roel::Error — the one exception type roel throws for bad input and failed I/O.
///
/// Messages say what was wrong and where: the file, the key, the value found and what was
/// expected, so a user can fix the input without reading the code.
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace roel {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}

  /// "<where>: key '<key>' = <value>: expected <expected>" — the shape of every input error.
  /// `where` is a file path or a component name ("safetensors", "TerrainEncoding").
  template <class Value>
  static Error invalid(std::string_view where, std::string_view key, const Value& value, std::string_view expected) {
    std::ostringstream out;
    out << where << ": key '" << key << "' = " << value << ": expected " << expected;
    return Error(out.str());
  }
};

/// Throws `Error(message)` when `condition` is false. For checks on user input, never for
/// internal invariants (those are asserts).
inline void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace roel
