#pragma once
// Figures through gnuplot: each figure is a data CSV and a gnuplot script written beside it,
// then drawn to PNG with gnuplot's cairo terminal when gnuplot is installed. Why gnuplot: it
// is a Debian package of three decades' standing that draws publication plots from plain files
// without a Python stack, and the script stays next to the data, so anyone can restyle a
// figure without rerunning the evaluation.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <roel/io/atomic_file.hpp>

namespace roel::cli {

inline std::string shell_quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

inline bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

/// Writes `script` to `path` (.gp) and runs gnuplot on it in the script's directory. Returns
/// whether a PNG was drawn; otherwise says how to draw it later.
inline bool draw_with_gnuplot(const std::filesystem::path& path, const std::string& script) {
  io::write_file_atomically(path, script);
  if (!gnuplot_available()) {
    std::printf("  gnuplot not found: wrote %s (install gnuplot-nox, then: gnuplot %s)\n", path.c_str(), path.c_str());
    return false;
  }
  const std::string command = "cd " + shell_quoted(path.parent_path().string()) + " && gnuplot " +
                              shell_quoted(path.filename().string()) + " 2>&1";
  if (std::system(command.c_str()) != 0) {
    std::printf("  gnuplot failed on %s\n", path.c_str());
    return false;
  }
  return true;
}

/// A gnuplot string literal.
inline std::string gp_quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}

}  // namespace roel::cli
