#pragma once
/// A `sha256sum`-format list of digests (SHA256SUMS: "<64 hex>  <path>" per line, paths
/// relative to the list's directory), read and checked: how shipped files (models/) are
/// verified before anything loads them.
#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "roel/core/error.hpp"
#include "roel/io/atomic_file.hpp"
#include "roel/io/sha256.hpp"

namespace roel::io {

struct Sha256Entry {
  std::string digest;  ///< 64 lowercase hex digits
  std::string path;    ///< relative to the list's directory
};

/// The entries of `sums`; a malformed line is an Error naming the file and the line.
inline std::vector<Sha256Entry> read_sha256sums(const std::filesystem::path& sums) {
  std::istringstream text(read_file(sums));
  std::vector<Sha256Entry> entries;
  int number = 0;
  for (std::string line; std::getline(text, line);) {
    ++number;
    if (line.empty()) continue;
    const bool hex = line.size() > 66 && line.find_first_not_of("0123456789abcdef") == 64;
    if (!hex || line.compare(64, 2, "  ") != 0)
      throw Error::invalid(sums.string(), "line " + std::to_string(number), line,
                           "'<64 lowercase hex digits>  <path>', as sha256sum writes it");
    entries.push_back({line.substr(0, 64), line.substr(66)});
  }
  return entries;
}

/// Checks every entry of `sums` whose path lies under `under` (a folder name relative to the
/// list; empty: every entry). Returns how many were checked; a missing or changed file is an
/// Error naming it, both digests and how to restore it. A list with no entry at all is damaged
/// (an Error); so is one that covers `under` but leaves out a file of `must_list` (names in
/// `under`) that is there: a truncated list would otherwise let the file load unchecked.
inline int verify_sha256sums(const std::filesystem::path& sums, const std::string& under = "",
                             const std::vector<std::string>& must_list = {}) {
  const std::filesystem::path base = sums.parent_path();
  const auto entries = read_sha256sums(sums);
  if (entries.empty()) throw Error::invalid(sums.string(), "entries", 0, "at least one '<digest>  <path>' line");
  int checked = 0;
  std::vector<std::string> listed;
  for (const auto& entry : entries) {
    if (!under.empty() && entry.path.rfind(under + "/", 0) != 0) continue;
    const std::filesystem::path file = base / entry.path;
    std::error_code ec;  // a name too long or a symlink loop: reported as the file's, not thrown
    if (!std::filesystem::is_regular_file(file, ec))
      throw Error(file.string() + ": listed in " + sums.string() + " but missing" +
                  (ec ? " (" + ec.message() + ")" : std::string()));
    listed.push_back(entry.path);
    const std::string actual = sha256_hex(read_file(file));
    if (actual != entry.digest)
      throw Error::invalid(file.string(), "sha256", actual,
                           "the digest " + sums.string() + " lists, " + entry.digest +
                               " (the file was changed or damaged; `git checkout -- " + file.string() +
                               "` restores a shipped one)");
    ++checked;
  }
  if (!under.empty() && checked > 0)
    for (const auto& name : must_list) {
      const std::string path = under + "/" + name;
      std::error_code ec;
      if (std::filesystem::exists(base / path, ec) && std::find(listed.begin(), listed.end(), path) == listed.end())
        throw Error::invalid(sums.string(), "entries", "(none for " + path + ")",
                             "a digest for " + path + ", as for the other files of " + under + "/ it lists");
    }
  return checked;
}

}  // namespace roel::io
