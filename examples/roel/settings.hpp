#pragma once
// The `roel` command's settings: one aggregate per area, bound to CLI11 options (and so to
// TOML keys through TomlConfig), stored in a run's config.json, and read back from it by
// the commands that load a trained run (eval, render, select). Ranges are checked by the
// library's own validate() functions, so there is one place per rule.
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <roel/core/error.hpp>
#include <roel/core/rng.hpp>
#include <roel/core/settings.hpp>
#include <roel/dads/settings.hpp>
#include <roel/envs/bipedal_walker.hpp>
#include <roel/poet/config.hpp>

namespace roel::cli {

/// The `--<prefix>.<key>` options of a settings table (core/settings.hpp gives its JSON), so
/// TOML keys `[<prefix>] <key> = …` too.
template <class T>
struct IsOptionalSetting : std::false_type {};
template <class T>
struct IsOptionalSetting<std::optional<T>> : std::true_type {};

/// An enum option `name` by its names, checked by the setting's codec (a CLI11 error, so that a
/// TOML file's is named too); `set` receives the value.
template <class E, class Set>
CLI::Option* add_enum_option(CLI::App& app, const std::string& name, Set set, const char* help) {
  return app.add_option_function<std::string>(
      name,
      [set, name](const std::string& v) {
        try {
          set(SettingCodec<E>::parse(v, "option", name.substr(2)));
        } catch (const Error& e) {
          throw CLI::ValidationError(e.what());
        }
      },
      help);
}

template <SettingsTable S>
void add_setting_options(CLI::App& app, S& settings, const std::string& prefix) {
  S::for_each_setting([&](const char* key, auto member, const char* help) {
    using T = decltype(setting_type_of(member));
    const std::string name = "--" + prefix + "." + key;
    if constexpr (IsOptionalSetting<T>::value) {
      // Unset until given: the library fills it in (its help says how).
      using V = typename T::value_type;
      auto set = [&settings, member](const V& v) { settings.*member = v; };
      if constexpr (std::is_enum_v<V>) {
        add_enum_option<V>(app, name, set, help)
            ->default_str((settings.*member) ? SettingCodec<V>::name(*(settings.*member)) : "unset");
      } else {
        app.add_option_function<V>(name, set, help)
            ->default_str((settings.*member) ? std::to_string(*(settings.*member)) : "unset");
      }
    } else if constexpr (std::is_enum_v<T>) {
      add_enum_option<T>(
          app, name, [&settings, member](T v) { settings.*member = v; }, help)
          ->default_str(SettingCodec<T>::name(settings.*member));
    } else {
      app.add_option(name, settings.*member, help)->capture_default_str();
    }
  });
}

/// The DADS learner's settings (ROEL's inner loop and the DADS baselines): the library's table
/// (dads/settings.hpp), as options `--dads.<key>`.
using dads::DadsSettings;
inline void add_dads_options(CLI::App& app, DadsSettings& s) { add_setting_options(app, s, "dads"); }

/// How ROEL's terrains mutate (roel::envs::TerrainMutation) as options `--terrain.<field>`.
inline void add_terrain_options(CLI::App& app, envs::TerrainMutation& m) { add_setting_options(app, m, "terrain"); }

/// POET's settings as options `--poet.<field>` (the fields of roel::poet::PoetConfig).
inline void add_poet_options(CLI::App& app, poet::PoetConfig& c) {
  poet::PoetConfig::for_each_setting([&](const char* key, auto member, const char* help) {
    if (std::string_view(key) == "seed") return;  // --seed, at the top level of each subcommand
    app.add_option(std::string("--poet.") + key, c.*member, help)->capture_default_str();
  });
}

}  // namespace roel::cli
