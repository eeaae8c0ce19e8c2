// libFuzzer target: the `roel` command's TOML config reader (cli::TomlConfig) on the real
// option set of `roel train` and `roel dads`. Any text is either applied or refused with
// roel::Error (malformed TOML, unknown keys, wrong types, values the settings' validate()
// refuses); no other exception or crash gets through.
#include <cstdint>
#include <sstream>
#include <string>

#include "toml_config.hpp"

#include "dads_baseline.hpp"
#include "train.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (int which = 0; which < 2; ++which) {
    CLI::App root{"fuzz"};
    roel::cli::TrainCommand train;
    roel::cli::DadsCommand dads;
    train.add(root);
    dads.add(root);
    CLI::App& app = which == 0 ? *train.app() : *dads.app();
    const char* argv[] = {"fuzz", which == 0 ? "train" : "dads"};
    root.parse(2, argv);
    try {
      std::istringstream input(text);
      const roel::cli::TomlConfig reader(&app, "fuzz.toml");
      roel::cli::apply_config_items(app, reader.from_config(input), "fuzz.toml");
      train.settings_check();
      dads.settings_check();
    } catch (const roel::Error&) {
    }
  }
  return 0;
}
