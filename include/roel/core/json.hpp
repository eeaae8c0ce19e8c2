#pragma once
/// JSON to and from files. Reading bytes roel did not just make: nlohmann's parser with the two
/// limits roel's formats need and nlohmann leaves out.
///
/// - Nesting at most `max_json_depth` levels. nlohmann parses any depth, but dumping or copying a
///   value recurses, so a deeply nested value in a damaged or hostile file (a million '[' fit in
///   2 MB) would overflow the stack later, in a message or a copy. No roel format nests deeper
///   than a few levels.
/// - No key twice in one object. nlohmann keeps the last silently; roel writes each key once, so
///   a second one is damage or a hand edit that one of the two values would silently lose.
///
/// Malformed JSON still throws nlohmann's parse_error, which each reader words for its file.
/// Writing: `dump_json` refuses strings that are not UTF-8 with an Error naming the key.
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"

namespace roel {

inline constexpr int max_json_depth = 64;

/// Parses `text`; `where` (a file path or component) names it in the errors for the limits above.
inline nlohmann::json parse_json(std::string_view text, std::string_view where) {
  using Event = nlohmann::json::parse_event_t;
  std::vector<std::unordered_set<std::string>> keys;  // the keys seen so far in each open object
  auto check = [&](int depth, Event event, nlohmann::json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (depth >= max_json_depth)
          throw Error::invalid(where, "nesting", depth + 1, "at most " + std::to_string(max_json_depth) + " levels");
        keys.emplace_back();
        break;
      case Event::key:
        if (!keys.back().insert(parsed.get<std::string>()).second) {
          std::string key = parsed.dump();  // escaped, so the message stays one line
          key = key.substr(1, key.size() - 2);
          if (key.size() > 80) {  // cut at a UTF-8 character boundary
            std::size_t cut = 80;
            while (cut > 0 && (static_cast<unsigned char>(key[cut]) & 0xC0) == 0x80) --cut;
            key = key.substr(0, cut) + "...";
          }
          throw Error::invalid(where, key, "(given twice)", "each key once in an object");
        }
        break;
      case Event::object_end:
      case Event::array_end: keys.pop_back(); break;
      case Event::value: break;
    }
    return true;
  };
  return nlohmann::json::parse(text.begin(), text.end(), check);
}

/// Whether `text` is UTF-8 as RFC 3629 defines it (no overlong forms, no surrogates, at most
/// U+10FFFF): the strings a JSON file can hold. Linux paths and C++ strings are bytes.
inline bool is_utf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t length = 0;
    unsigned char low = 0x80, high = 0xBF;  // the range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) low = 0xA0;   // overlong
      if (c == 0xED) high = 0x9F;  // surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) low = 0x90;   // overlong
      if (c == 0xF4) high = 0x8F;  // above U+10FFFF
    } else {
      return false;
    }
    if (i + length > n || p[i + 1] < low || p[i + 1] > high) return false;
    for (std::size_t k = 2; k < length; ++k)
      if ((p[i + k] & 0xC0) != 0x80) return false;
    i += length;
  }
  return true;
}

namespace detail {
/// The key path ("a.b[2]") of the first string or key in `value` that is not UTF-8, if any.
inline std::optional<std::string> non_utf8_path(const nlohmann::json& value, const std::string& path) {
  if (value.is_string()) {
    if (!is_utf8(value.get_ref<const std::string&>())) return path.empty() ? std::string("(the value)") : path;
  } else if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) {
      const std::string key = is_utf8(it.key()) ? it.key() : "(a key that is not UTF-8)";
      const std::string here = path.empty() ? key : path + "." + key;
      if (!is_utf8(it.key())) return here;
      if (auto found = non_utf8_path(it.value(), here)) return found;
    }
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i)
      if (auto found = non_utf8_path(value[i], path + "[" + std::to_string(i) + "]")) return found;
  }
  return std::nullopt;
}
}  // namespace detail

/// `value` as JSON text (nlohmann's dump with `indent`). A string that is not UTF-8 — a path
/// from the command line, say — is an Error naming `where` and its key, not nlohmann's
/// type_error, before anything is written.
inline std::string dump_json(const nlohmann::json& value, std::string_view where, int indent = -1) {
  if (auto path = detail::non_utf8_path(value, ""))
    throw Error::invalid(where, *path, "(bytes that are not UTF-8)", "UTF-8 text");
  return value.dump(indent);
}

}  // namespace roel
