#pragma once
/// Settings tables: each setting declared once. A settings aggregate S declares
///   `template <class F> static void for_each_setting(F&& f)` calling f(key, &S::member, help)
///   `void validate(const std::string& where) const`
/// and optionally `static constexpr const char* settings_name` (what error messages call its
/// settings, e.g. "POET"). Its JSON (here) and the roel command's options and TOML keys
/// (examples/roel/settings.hpp) all come from that table, so a new setting is one line.
/// Reading is strict: an unknown key is refused with the closest known one, a value of the
/// wrong type (or an integer that does not fit) names key, value and the type expected.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/suggest.hpp"

namespace roel {

namespace detail {
struct IgnoreSetting {
  template <class Member>
  void operator()(const char*, Member, const char*) const {}
};
template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
}  // namespace detail

/// A type that declares its settings as a table (see the file comment).
template <class S>
concept SettingsTable = requires(const S& s, const std::string& where) {
  S::for_each_setting(detail::IgnoreSetting{});
  s.validate(where);
};

/// The settings as a JSON object, one key per table row, in declaration order of the table.
template <SettingsTable S>
nlohmann::json settings_to_json(const S& settings) {
  nlohmann::json j = nlohmann::json::object();
  S::for_each_setting([&](const char* key, auto member, const char*) { j[key] = settings.*member; });
  return j;
}

/// Checks that `v` can be read as a T without loss; throws roel::Error naming `key` otherwise.
template <class T>
void check_setting_value(const std::string& where, const std::string& key, const nlohmann::json& v) {
  if constexpr (std::is_same_v<T, std::string>) {
    if (!v.is_string()) throw Error::invalid(where, key, v.dump(), "a string");
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) throw Error::invalid(where, key, v.dump(), "true or false");
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!v.is_number()) throw Error::invalid(where, key, v.dump(), "a number");
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) throw Error::invalid(where, key, v.dump(), "an integer");
    if constexpr (std::is_unsigned_v<T>) {
      if (!v.is_number_unsigned()) throw Error::invalid(where, key, v.dump(), "a non-negative integer");
    } else {
      // get<int> would wrap 4294967297 to 1: refuse what does not fit.
      const bool fits = v.is_number_unsigned()
                            ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                            : v.get<std::int64_t>() >= std::numeric_limits<T>::min() &&
                                  v.get<std::int64_t>() <= std::numeric_limits<T>::max();
      if (!fits)
        throw Error::invalid(where, key, v.dump(), "an integer of at most " + std::to_string(std::numeric_limits<T>::max()));
    }
  } else if constexpr (detail::IsVector<T>::value) {
    if (!v.is_array()) throw Error::invalid(where, key, v.dump(), "a list, e.g. [512, 512]");
    for (const auto& x : v) check_setting_value<typename T::value_type>(where, key, x);
  } else {
    static_assert(!sizeof(T), "a setting of this type has no JSON reading yet: add it to check_setting_value");
  }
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
    if (!j.contains(key)) return;
    using T = std::remove_reference_t<decltype(s.*member)>;
    check_setting_value<T>(where, path + key, j.at(key));
    s.*member = j.at(key).template get<T>();
  });
  s.validate(where);
  return s;
}

}  // namespace roel
