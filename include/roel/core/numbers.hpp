#pragma once
/// Numbers read back from text (checkpoint metadata): the whole text must be the number. The
/// std::sto* family takes a prefix ("-1 junk" is -1), skips leading spaces, and throws
/// exceptions that name neither file nor key; from_chars reports all three.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>
#include <system_error>

namespace roel {

/// `text` as a non-negative integer (a count: steps, updates), or nothing if it is not exactly one.
inline std::optional<std::int64_t> parse_count(std::string_view text) {
  std::int64_t value = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value < 0) return std::nullopt;
  return value;
}

/// `text` as a finite double (as "%.17g" wrote it), or nothing if it is not exactly one.
inline std::optional<double> parse_finite(std::string_view text) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

}  // namespace roel
