#pragma once
/// TomlConfig — CLI11's config-file support with a real TOML parser (toml++) underneath.
///
/// `roel train --config run.toml --poet.iterations 4`: every key of the file is one of the
/// command's long options (a table opens a dotted prefix: `[poet] iterations = 4` is
/// `--poet.iterations 4`), and flags on the command line override the file — CLI11's rules.
/// CLI11 2.1 (Debian 12) reads config files for the top-level app only, so a subcommand's file
/// is applied after parsing by `apply_toml_config`, with the same priority rule.
/// What this adds to CLI11's own reader: strict TOML (toml++ reports line and column of a
/// syntax error), type checks against each option before any value is used, and unknown keys
/// refused with the closest known one suggested. Every error is a `roel::Error` naming the file,
/// the key, the value and what was expected.
///
/// Needs CLI11 and toml++ (Debian: libcli11-dev, libtomlplusplus-dev): the command's alone, not
/// the library's, which depends on neither.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>
#include <CLI/CLI.hpp>

#include "roel/core/error.hpp"
#include "roel/core/suggest.hpp"

namespace roel::cli {

/// What an option takes, in words, from its CLI11 type name ("INT", "UINT", "FLOAT", "TEXT"): the
/// "expected" of a config file's bad value and of a command line's.
inline std::string expected(const CLI::Option& op) {
  const std::string type = op.get_type_name();
  // A flag takes no value on the command line (CLI11's own test for one in a config file).
  if (op.get_expected_min() == 0 || type.empty()) return "true or false";
  if (type.rfind("UINT", 0) == 0) return "a non-negative integer";
  if (type.rfind("INT", 0) == 0) return "an integer";
  if (type.rfind("FLOAT", 0) == 0) return "a number";
  if (type.rfind("BOOLEAN", 0) == 0) return "true or false";
  return "a string";
}

/// expected(op), for an option that takes a list of values.
inline std::string expected_each(const CLI::Option& op) { return "a list, each " + expected(op); }

class TomlConfig : public CLI::ConfigTOML {
 public:
  /// `app` is the (sub)command whose options the file sets; it must outlive the formatter.
  /// `source` names the file in messages (by default the app's config option's value).
  explicit TomlConfig(const CLI::App* app, std::string source = {}) : app_(app), source_(std::move(source)) {}

  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
    const std::string source = source_name();
    toml::table table;
    try {
      table = toml::parse(input, source);
    } catch (const toml::parse_error& e) {
      const auto& at = e.source().begin;
      throw Error(source + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                  ": malformed TOML: " + std::string(e.description()));
    }
    std::vector<CLI::ConfigItem> items;
    flatten(table, "", source, items);
    return items;
  }

  /// The option names a config file may set (long names, without "--").
  std::vector<std::string> known_keys() const {
    std::vector<std::string> keys;
    for (const CLI::Option* op : app_->get_options())
      if (op->get_configurable())
        for (const auto& name : op->get_lnames()) keys.push_back(name);
    return keys;
  }

 private:
  std::string source_name() const {
    if (!source_.empty()) return source_;
    const CLI::Option* config = app_->get_config_ptr();
    if (config == nullptr || config->results().empty()) return "config";
    return config->results().back();
  }

  static std::string where(const std::string& source, const toml::node& node) {
    const auto& at = node.source().begin;
    return at.line > 0 ? source + ":" + std::to_string(at.line) : source;
  }

  static std::string shown(const toml::node& node) {
    std::ostringstream out;
    if (node.is_table()) return "a table";
    if (node.is_array())
      out << *node.as_array();
    else
      node.visit([&](const auto& v) { out << v; });
    return out.str();
  }

  void flatten(const toml::table& table, const std::string& prefix, const std::string& source,
               std::vector<CLI::ConfigItem>& items) const {
    for (const auto& [key, node] : table) {
      const std::string name = prefix + std::string(key.str());
      if (const auto* sub = node.as_table()) {
        flatten(*sub, name + ".", source, items);
        continue;
      }
      const CLI::Option* op = app_->get_option_no_throw("--" + name);
      if (op == nullptr || !op->get_configurable()) {
        const std::string command = app_->get_parent() ? "'" + app_->get_name() + "'" : "this command";
        throw Error::invalid(where(source, node), name, shown(node),
                             "a setting of " + command + did_you_mean(name, known_keys()));
      }
      // A quoted dotted key ("poet.iterations" = 4) and a table's key ([poet] iterations = 5)
      // name one setting: the second would be dropped without a word.
      if (std::any_of(items.begin(), items.end(), [&](const CLI::ConfigItem& i) { return i.name == name; }))
        throw Error::invalid(where(source, node), name, shown(node), "each setting once in the file");
      CLI::ConfigItem item;
      item.name = name;
      const bool list = op->get_items_expected_max() > 1;
      if (const auto* array = node.as_array()) {
        if (!list) throw Error::invalid(where(source, node), name, shown(node), expected(*op) + ", not a list");
        for (const auto& element : *array) item.inputs.push_back(scalar(element, *op, name, source));
      } else {
        if (list) throw Error::invalid(where(source, node), name, shown(node), expected_each(*op));
        item.inputs.push_back(scalar(node, *op, name, source));
      }
      items.push_back(std::move(item));
    }
  }

  static std::string scalar(const toml::node& node, const CLI::Option& op, const std::string& name,
                            const std::string& source) {
    const std::string want = expected(op);
    auto fail = [&]() -> std::string { throw Error::invalid(where(source, node), name, shown(node), want); };
    if (want == "true or false") {
      if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
      return fail();
    }
    if (want == "an integer" || want == "a non-negative integer") {
      const auto* i = node.as_integer();
      if (i == nullptr || (want != "an integer" && i->get() < 0)) return fail();
      return std::to_string(i->get());
    }
    if (want == "a number") {
      if (const auto* i = node.as_integer()) return std::to_string(i->get());
      if (const auto* f = node.as_floating_point()) {
        std::ostringstream out;
        out.precision(17);
        out << f->get();
        return out.str();
      }
      return fail();
    }
    if (const auto* s = node.as_string()) return s->get();
    return fail();
  }

  const CLI::App* app_;
  std::string source_;
};

/// Gives `app` a `--config FILE` option; `apply_toml_config(app)` reads it after parsing.
inline CLI::Option* add_toml_config(CLI::App& app,
                                    const std::string& help = "TOML file of settings (flags override it)") {
  return app.add_option("--config", help)->type_name("FILE")->configurable(false);
}

/// Sets every option of `app` that `items` name and the command line did not set (CLI11's
/// priority: the command line wins). `source` names the file in messages.
inline void apply_config_items(CLI::App& app, const std::vector<CLI::ConfigItem>& items, const std::string& source) {
  for (const CLI::ConfigItem& item : items) {
    CLI::Option* op = app.get_option("--" + item.name);
    if (op->count() > 0) continue;
    op->add_result(item.inputs);
    try {
      op->run_callback();
    } catch (const CLI::Error& e) {
      throw Error::invalid(source, item.name, CLI::detail::join(item.inputs, " "),
                           std::string("a valid value: ") + e.what());
    }
  }
}

/// Reads the file given to `app`'s --config (if any) and sets every option the command line did
/// not set. Throws roel::Error (file, key, value, expected) on a missing or malformed file, an
/// unknown key (with the closest known one) or a value of the wrong type.
inline void apply_toml_config(CLI::App& app) {
  const CLI::Option* config = app.get_option_no_throw("--config");
  if (config == nullptr || config->count() == 0) return;
  const std::string path = config->as<std::string>();
  // A directory opens as a stream on Linux and reads as empty: refuse it by name.
  if (std::filesystem::is_directory(path))
    throw Error::invalid("--config", "config", path, "a readable TOML file, not a directory");
  std::ifstream input(path);
  if (!input.good()) throw Error::invalid("--config", "config", path, "a readable TOML file");
  const TomlConfig reader(&app, path);
  apply_config_items(app, reader.from_config(input), path);
}

}  // namespace roel::cli
