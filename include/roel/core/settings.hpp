#pragma once
/// Settings tables: each setting declared once (the concepts — SettingsTable, NamedEnum with its
/// SettingChoices — are in concepts.hpp). A settings aggregate S declares
///   `template <class F> static void for_each_setting(F&& f)` calling f(key, &S::member, help)
///   `void validate(const std::string& where) const`
/// and optionally `static constexpr const char* settings_name` (what error messages call its
/// settings, e.g. "POET") and `static constexpr bool settings_complete = true` (every key must
/// be present: an encoding, which names one environment, rather than a config over defaults). Its JSON (here) and the
/// roel command's options and TOML keys (examples/roel/settings.hpp) all come from that table, so a new setting is one
/// line. Reading is strict: an unknown key is refused with the closest known one, a value of the wrong type (or an
/// integer that does not fit) names key, value and the type expected.
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/concepts.hpp"
#include "roel/core/error.hpp"
#include "roel/core/suggest.hpp"

namespace roel {

/// How a setting of type T is written to JSON and read back: `to_json(value)` and
/// `from_json(v, where, key)`, which refuses a value of the wrong kind with an Error naming
/// where, key, value and what was expected. Built in: bool, integers (refused when they do not
/// fit), floating point, std::string, std::vector<T>, std::optional<T> (null: unset, the
/// library fills it in) and enums with SettingChoices. An area gives its own types one by
/// specializing SettingCodec (envs/terrain_encoding.hpp: a terrain range).
template <class T>
struct SettingCodec {
  static_assert(!sizeof(T), "a setting of this type has no JSON form: specialize roel::SettingCodec for it");
};

template <>
struct SettingCodec<bool> {
  static nlohmann::json to_json(bool v) { return v; }
  static bool from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_boolean()) throw Error::invalid(where, key, v.dump(), "true or false");
    return v.get<bool>();
  }
};

template <>
struct SettingCodec<std::string> {
  static nlohmann::json to_json(const std::string& v) { return v; }
  static std::string from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_string()) throw Error::invalid(where, key, v.dump(), "a string");
    return v.get<std::string>();
  }
};

template <std::floating_point T>
struct SettingCodec<T> {
  static nlohmann::json to_json(T v) { return v; }
  static T from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_number()) throw Error::invalid(where, key, v.dump(), "a number");
    // Read wide, then narrowed: a double beyond T's range (1e300 for a float) converts with
    // undefined behaviour.
    const double wide = v.get<double>();
    if (!(std::abs(wide) <= static_cast<double>(std::numeric_limits<T>::max()))) {
      char limit[32];
      std::snprintf(limit, sizeof limit, "%.2g", static_cast<double>(std::numeric_limits<T>::max()));
      throw Error::invalid(where, key, v.dump(), std::string("a number of magnitude at most ") + limit);
    }
    return static_cast<T>(wide);
  }
};

template <SettingInteger T>
struct SettingCodec<T> {
  static nlohmann::json to_json(T v) { return v; }
  static T from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_number_integer()) throw Error::invalid(where, key, v.dump(), "an integer");
    if constexpr (std::is_unsigned_v<T>) {
      if (!v.is_number_unsigned()) throw Error::invalid(where, key, v.dump(), "a non-negative integer");
    }
    // get<int> would wrap 4294967297 to 1: refuse what does not fit.
    const bool fits = v.is_number_unsigned()
                          ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                          : v.get<std::int64_t>() >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                                v.get<std::int64_t>() <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
    if (!fits)
      throw Error::invalid(where, key, v.dump(),
                           "an integer of at most " + std::to_string(std::numeric_limits<T>::max()));
    return v.get<T>();
  }
};

template <class T>
struct SettingCodec<std::vector<T>> {
  static nlohmann::json to_json(const std::vector<T>& v) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& x : v) j.push_back(SettingCodec<T>::to_json(x));
    return j;
  }
  static std::vector<T> from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_array()) throw Error::invalid(where, key, v.dump(), "a list, e.g. [512, 512]");
    std::vector<T> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      // A list of tables names the element (walls[0].to); a list of numbers the list.
      const std::string element = SettingsTable<T> ? key + "[" + std::to_string(i) + "]" : key;
      out.push_back(SettingCodec<T>::from_json(v[i], where, element));
    }
    return out;
  }
};

template <class T>
struct SettingCodec<std::optional<T>> {
  static nlohmann::json to_json(const std::optional<T>& v) {
    return v ? SettingCodec<T>::to_json(*v) : nlohmann::json();
  }
  static std::optional<T> from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (v.is_null()) return std::nullopt;
    return SettingCodec<T>::from_json(v, where, key);
  }
};

template <NamedEnum E>
struct SettingCodec<E> {
  /// The names, for messages and help: "a", "b" or "c".
  static std::string names() {
    std::string out;
    const auto& values = SettingChoices<E>::values;
    for (std::size_t i = 0; i < values.size(); ++i)
      out += (i == 0 ? "" : i + 1 == values.size() ? " or " : ", ") + std::string(values[i].second);
    return out;
  }
  static const char* name(E e) {
    for (const auto& [value, name] : SettingChoices<E>::values)
      if (value == e) return name;
    throw Error("SettingCodec: an enum value without a name");
  }
  static nlohmann::json to_json(E e) { return name(e); }
  static E parse(std::string_view text, const std::string& where, const std::string& key) {
    for (const auto& [value, name] : SettingChoices<E>::values)
      if (text == name) return value;
    throw Error::invalid(where, key, std::string(text), names());
  }
  static E from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    if (!v.is_string()) throw Error::invalid(where, key, v.dump(), names());
    return parse(v.get<std::string>(), where, key);
  }
};

/// The type of the setting a member pointer names.
template <class S, class T>
T setting_type_of(T S::*);

/// The settings as a JSON object, one key per table row, in declaration order of the table.
template <SettingsTable S>
nlohmann::json settings_to_json(const S& settings) {
  nlohmann::json j = nlohmann::json::object();
  S::for_each_setting([&](const char* key, auto member, const char*) {
    using T = decltype(setting_type_of(member));
    j[key] = SettingCodec<T>::to_json(settings.*member);
  });
  return j;
}

/// Reads `j` over the defaults of S: keys absent keep their defaults; unknown keys and wrong
/// types are errors naming `prefix.key` (`key` without a prefix); then S::validate(where).
template <SettingsTable S>
S settings_from_json(const nlohmann::json& j, const std::string& where, const std::string& prefix = "") {
  std::string name = prefix;
  if constexpr (requires { S::settings_name; }) name = S::settings_name;
  const std::string path = prefix.empty() ? "" : prefix + ".";
  if (!j.is_object()) throw Error(where + ": expected a JSON object of " + name + " settings, not " + j.dump());
  S s;
  std::vector<std::string> names;
  S::for_each_setting([&](const char* key, auto, const char*) { names.push_back(key); });
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find(names.begin(), names.end(), it.key()) == names.end())
      throw Error::invalid(where, path + it.key(), it.value().dump(),
                           "a known " + name + " setting" + did_you_mean(it.key(), names));
  S::for_each_setting([&](const char* key, auto member, const char*) {
    if (!j.contains(key)) {
      if constexpr (requires { S::settings_complete; })
        if (S::settings_complete)
          throw Error::invalid(where, path + key, "(missing)", "a value: every " + name + " setting is required");
      return;
    }
    using T = decltype(setting_type_of(member));
    s.*member = SettingCodec<T>::from_json(j.at(key), where, path + key);
  });
  s.validate(where);
  return s;
}

/// A setting that is itself a settings table (PointMass' goal and walls, a region's
/// encodings): a JSON object read by the same rules, its keys named under the setting's
/// (`goal.x`, `walls[0].to`). A type with a reader of its own specializes SettingCodec instead.
template <SettingsTable T>
struct SettingCodec<T> {
  static nlohmann::json to_json(const T& v) { return settings_to_json(v); }
  static T from_json(const nlohmann::json& v, const std::string& where, const std::string& key) {
    return settings_from_json<T>(v, where, key);
  }
};

}  // namespace roel
