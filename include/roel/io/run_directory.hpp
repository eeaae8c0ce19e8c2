#pragma once
/// A run is a directory:
///   config.json                      the configuration the run was started with
///   metrics.jsonl                    one JSON line per iteration (appended, fsynced)
///   checkpoints/iteration_NNNNNN/    state.json + agents.safetensors + manifest.json after iteration N
///   checkpoints/latest               the name of the newest complete checkpoint
/// A checkpoint directory is built under a temporary name and renamed into place once every
/// file in it is written and fsynced; `latest` is then replaced atomically. A crash at any
/// moment leaves the previous checkpoint as `latest`, never a half-written one.
///
/// manifest.json records what a checkpoint must match to be loaded: the SHA-256 and size of each
/// file (truncation, bit flips), the library version (major.minor: the checkpoint format), and
/// the run's configuration (a checkpoint copied from another run). A checkpoint that fails any
/// of these is refused with an Error naming the file and what differs, before anything is
/// changed on disk.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/io/atomic_file.hpp"
#include "roel/io/safetensors.hpp"
#include "roel/io/sha256.hpp"
#include "roel/version.hpp"

namespace roel::io {

class RunDirectory {
 public:
  explicit RunDirectory(std::filesystem::path root) : root_(std::move(root)) {}

  const std::filesystem::path& root() const noexcept { return root_; }
  std::filesystem::path config_path() const { return root_ / "config.json"; }
  std::filesystem::path metrics_path() const { return root_ / "metrics.jsonl"; }
  std::filesystem::path checkpoints() const { return root_ / "checkpoints"; }

  /// Creates the directory for a new run; refuses to reuse one that already holds a run, so
  /// nothing on disk is overwritten by mistake (resume it instead).
  void create(const nlohmann::json& config) {
    const std::string text = dump_json(config, config_path().string(), 2) + "\n";  // refused before anything exists
    std::error_code ec;
    std::filesystem::create_directories(checkpoints(), ec);
    if (ec) throw Error(root_.string() + ": cannot create the run directory: " + ec.message());
    if (std::filesystem::exists(config_path()) || std::filesystem::exists(checkpoints() / "latest"))
      throw Error(root_.string() + ": already holds a run (config.json exists); resume it or choose another directory");
    io::write_file_atomically(config_path(), text);
  }

  nlohmann::json read_config() const {
    const std::string text = io::read_file(config_path());
    try {
      return parse_json(text, config_path().string());
    } catch (const nlohmann::json::exception& e) {
      throw Error(config_path().string() + ": not valid JSON: " + e.what());
    }
  }

  /// Appends one line on an O_APPEND descriptor (one write unless the kernel takes less, as a
  /// filling disk does: then the rest, until it fails), then fsyncs: a crash or a full disk can
  /// at worst leave an incomplete last line, which `read_metrics` skips and a resume drops.
  void append_metrics(const nlohmann::json& line) const {
    const std::string text = dump_json(line, metrics_path().string()) + "\n";
    const bool created = !std::filesystem::exists(metrics_path());
    const int fd = ::open(metrics_path().c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd < 0) throw Error(metrics_path().string() + ": cannot open: " + std::strerror(errno));
    std::size_t written = 0;
    int failure = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        failure = n < 0 ? errno : EIO;
        break;
      }
      written += static_cast<std::size_t>(n);
    }
    if (failure == 0 && ::fsync(fd) != 0) failure = errno;
    ::close(fd);
    if (failure != 0)
      throw Error(metrics_path().string() + ": write failed: " + std::strerror(failure) + " (" +
                  std::to_string(written) + " of " + std::to_string(text.size()) +
                  " bytes of the line written; a resume drops the incomplete line)");
    if (created) sync_directory(root_);  // the new file's directory entry must survive too
  }

  /// Every complete line of metrics.jsonl. A torn last line (a crash during the append, no
  /// newline) is ignored; so is a complete line that does not parse (a damaged disk block),
  /// without hiding the lines after it.
  std::vector<nlohmann::json> read_metrics() const {
    std::vector<nlohmann::json> lines;
    for (const auto& text : metrics_lines()) {
      try {
        lines.push_back(parse_json(text, metrics_path().string()));
      } catch (const nlohmann::json::exception&) {
      } catch (const Error&) {  // nested too deep or a key twice: damaged like any other line
      }
    }
    return lines;
  }

  /// Drops metrics lines of iterations after `iteration` (a resumed run rewrites them) and a
  /// torn last line; keeps every other line byte for byte, even one it cannot parse.
  void truncate_metrics_after(int iteration) const {
    if (!std::filesystem::exists(metrics_path())) return;
    std::string kept;
    for (const auto& text : metrics_lines()) {
      std::int64_t line_iteration = -1;  // a line without one (damaged) is kept
      try {
        const nlohmann::json line = parse_json(text, metrics_path().string());
        const auto it = line.find("iteration");
        if (it != line.end() && it->is_number_unsigned())  // compared as numbers, never wrapped
          line_iteration = static_cast<std::int64_t>(
              std::min<std::uint64_t>(it->get<std::uint64_t>(), std::numeric_limits<std::int64_t>::max()));
        else if (it != line.end() && it->is_number_integer())
          line_iteration = it->get<std::int64_t>();
      } catch (const nlohmann::json::exception&) {
      } catch (const Error&) {
      }
      if (line_iteration <= iteration) kept.append(text).push_back('\n');
    }
    io::write_file_atomically(metrics_path(), kept);
  }

  static std::string checkpoint_name(int iteration) {
    char name[32];
    std::snprintf(name, sizeof name, "iteration_%06d", iteration);
    return name;
  }

  /// Writes the checkpoint of `iteration` atomically and makes it `latest`; then removes all
  /// but the newest `keep` checkpoints (agents with replay buffers are megabytes each).
  void write_checkpoint(int iteration, const nlohmann::json& state, const io::TensorFile& agents, int keep = 2) const {
    remove_leftovers();
    const std::string name = checkpoint_name(iteration);
    const auto final_dir = checkpoints() / name;
    const auto staging = checkpoints() / ("." + name + ".staging");
    // Serialized first: a value that cannot be written is refused before anything is on disk.
    const std::string agents_bytes = io::serialize_safetensors(agents);
    const std::string state_bytes = dump_json(state, (final_dir / "state.json").string(), 1) + "\n";
    std::error_code ec;
    std::filesystem::create_directories(staging, ec);
    if (ec) throw Error(staging.string() + ": cannot create: " + ec.message());
    nlohmann::json manifest{{"format", "roel.checkpoint"},
                            {"format_version", 1},
                            {"library_version", roel::version},
                            {"iteration", iteration},
                            {"config", read_config()}};
    for (const auto& [file, bytes] : {std::pair<const char*, const std::string*>{"agents.safetensors", &agents_bytes},
                                      std::pair<const char*, const std::string*>{"state.json", &state_bytes}}) {
      io::write_file_atomically(staging / file, *bytes);
      manifest["files"][file] = {{"bytes", bytes->size()}, {"sha256", io::sha256_hex(*bytes)}};
    }
    io::write_file_atomically(staging / "manifest.json",
                              dump_json(manifest, (final_dir / "manifest.json").string(), 1) + "\n");
    // A checkpoint of this iteration already in place (a resumed run redoing it) moves aside
    // first: rename is atomic, removal is not.
    if (std::filesystem::exists(final_dir)) retire(final_dir);
    std::filesystem::rename(staging, final_dir, ec);
    if (ec) throw Error(final_dir.string() + ": cannot move the checkpoint into place: " + ec.message());
    sync_directory(checkpoints());
    io::write_file_atomically(checkpoints() / "latest", name + "\n");
    std::vector<std::filesystem::path> complete;
    for (const auto& entry : std::filesystem::directory_iterator(checkpoints()))
      if (entry.is_directory() && entry.path().filename().string().rfind("iteration_", 0) == 0)
        complete.push_back(entry.path());
    std::sort(complete.begin(), complete.end());
    for (std::size_t i = 0; i + static_cast<std::size_t>(std::max(keep, 1)) < complete.size(); ++i)
      if (complete[i].filename() != name) retire(complete[i]);
  }

  /// The names of the complete checkpoints present, oldest first.
  std::vector<std::string> checkpoint_names() const {
    std::vector<std::string> names;
    if (!std::filesystem::exists(checkpoints())) return names;
    std::error_code ec;
    std::filesystem::directory_iterator entries(checkpoints(), ec);
    if (ec) throw Error(checkpoints().string() + ": cannot list the checkpoints: " + ec.message());
    for (const auto& entry : entries) {
      const std::string n = entry.path().filename().string();
      if (entry.is_directory(ec) && n.rfind("iteration_", 0) == 0) names.push_back(n);
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  struct Checkpoint {
    std::filesystem::path directory;
    nlohmann::json state;
    io::TensorFile agents;
  };

  /// The newest complete checkpoint, or nothing for a run that has none yet. Verified against
  /// its manifest (sizes, SHA-256, library version, the run's config) before it is parsed.
  std::optional<Checkpoint> read_latest_checkpoint() const {
    const auto latest = checkpoints() / "latest";
    if (!std::filesystem::exists(latest)) return std::nullopt;
    std::string name = io::read_file(latest);
    while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
    if (name.rfind("iteration_", 0) != 0 || name.find('/') != std::string::npos)
      throw Error(latest.string() + ": names '" + name + "', expected iteration_NNNNNN");
    return read_checkpoint(name);
  }

  /// The checkpoint `name` (iteration_NNNNNN), verified and parsed.
  Checkpoint read_checkpoint(const std::string& name) const {
    Checkpoint c;
    c.directory = checkpoints() / name;
    const auto files = verified_files(c.directory);
    const auto state_path = c.directory / "state.json";
    try {
      c.state = parse_json(files.state, state_path.string());
    } catch (const nlohmann::json::exception& e) {
      throw Error(state_path.string() + ": not valid JSON: " + e.what());
    }
    c.agents = io::parse_safetensors(files.agents, (c.directory / "agents.safetensors").string());
    return c;
  }

  /// Removes what a crash can leave behind: staging and half-removed checkpoint directories and
  /// temporary files, all named with a leading dot by this class and by write_file_atomically.
  void remove_leftovers() const {
    std::error_code ec;
    for (const auto& dir : {checkpoints(), root_}) {
      if (!std::filesystem::exists(dir)) continue;
      for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        const std::string n = entry.path().filename().string();
        const bool ours = dir == root_ ? n.rfind(".metrics.jsonl.tmp.", 0) == 0 || n.rfind(".config.json.tmp.", 0) == 0
                                       : n.rfind(".iteration_", 0) == 0 || n.rfind(".latest.tmp.", 0) == 0;
        if (ours) std::filesystem::remove_all(entry.path(), ec);
      }
    }
  }

 private:
  struct CheckpointFiles {
    std::string state, agents;
  };

  /// Reads a checkpoint's files and checks them against its manifest; throws naming the file
  /// and the mismatch. Nothing is written.
  CheckpointFiles verified_files(const std::filesystem::path& directory) const {
    const auto manifest_path = directory / "manifest.json";
    const std::string where = manifest_path.string();
    if (!std::filesystem::exists(manifest_path))
      throw Error(where + ": missing: the checkpoint is incomplete or was written by roel < 0.1 (no checksums)");
    nlohmann::json manifest;
    try {
      manifest = parse_json(io::read_file(manifest_path), where);
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + ": not valid JSON (damaged checkpoint): " + e.what());
    }
    if (const auto format = manifest.is_object() ? manifest.find("format") : manifest.end();
        format == manifest.end() || *format != "roel.checkpoint")
      throw Error::invalid(where, "format", format == manifest.end() ? std::string("(missing)") : format->dump(),
                           "\"roel.checkpoint\"");
    if (!manifest.contains("library_version") || !manifest["library_version"].is_string())
      throw Error::invalid(where, "library_version", "(missing)", "a version string");
    const std::string version = manifest["library_version"].get<std::string>();
    if (!same_format_version(version))
      throw Error::invalid(where, "library_version", version,
                           std::string(roel::version) + " or another " + std::to_string(version_major) + "." +
                               std::to_string(version_minor) + ".x (the checkpoint format of this roel)");
    if (!manifest.contains("config")) throw Error::invalid(where, "config", "(missing)", "the run's configuration");
    const nlohmann::json config = read_config();
    if (manifest["config"] != config)
      throw Error(where + ": written by a run with another configuration than " + config_path().string() + " (" +
                  first_difference(manifest["config"], config) + "); refusing to mix them");
    CheckpointFiles out;
    for (auto [file, bytes] : {std::pair<const char*, std::string*>{"state.json", &out.state},
                               std::pair<const char*, std::string*>{"agents.safetensors", &out.agents}}) {
      const auto path = directory / file;
      const auto entry = manifest.contains("files") && manifest["files"].is_object()
                             ? manifest["files"].value(file, nlohmann::json())
                             : nlohmann::json();
      if (!entry.is_object() || !entry.contains("bytes") || !entry["bytes"].is_number_unsigned() ||
          !entry.contains("sha256") || !entry["sha256"].is_string())
        throw Error::invalid(where, std::string("files.") + file, entry.dump(), "{\"bytes\": N, \"sha256\": \"...\"}");
      *bytes = io::read_file(path);
      const auto expected_size = entry["bytes"].get<std::uint64_t>();
      if (bytes->size() != expected_size)
        throw Error(path.string() + ": " + std::to_string(bytes->size()) + " bytes, the manifest records " +
                    std::to_string(expected_size) + " (truncated or damaged checkpoint)");
      const std::string digest = io::sha256_hex(*bytes);
      if (digest != entry["sha256"].get<std::string>())
        throw Error(path.string() + ": SHA-256 " + digest + " differs from the manifest's " +
                    entry["sha256"].get<std::string>() + " (damaged checkpoint)");
    }
    return out;
  }

  /// Checkpoints keep their format within a major.minor version.
  /// "major.minor[...]" of this format. from_chars, not sscanf: a number beyond int is an
  /// error it reports, where sscanf's behaviour is undefined.
  static bool same_format_version(const std::string& version) {
    int major = -1, minor = -1;
    const char* end = version.data() + version.size();
    const auto [dot, major_error] = std::from_chars(version.data(), end, major);
    if (major_error != std::errc() || dot == end || *dot != '.') return false;
    if (std::from_chars(dot + 1, end, minor).ec != std::errc()) return false;
    return major == version_major && minor == version_minor;
  }

  /// "key 'poet.capacity': 6 here, 3 in the checkpoint" for the first differing key.
  static std::string first_difference(const nlohmann::json& checkpoint, const nlohmann::json& here,
                                      const std::string& path = "") {
    if (checkpoint.is_object() && here.is_object()) {
      for (auto it = here.begin(); it != here.end(); ++it) {
        const std::string key = path.empty() ? it.key() : path + "." + it.key();
        if (!checkpoint.contains(it.key())) return "key '" + key + "' is not in the checkpoint's configuration";
        if (checkpoint[it.key()] != it.value()) return first_difference(checkpoint[it.key()], it.value(), key);
      }
      for (auto it = checkpoint.begin(); it != checkpoint.end(); ++it)
        if (!here.contains(it.key()))
          return "key '" + (path.empty() ? it.key() : path + "." + it.key()) +
                 "' is only in the checkpoint's configuration";
    }
    return "key '" + path + "': " + here.dump() + " here, " + checkpoint.dump() + " in the checkpoint";
  }

  /// The lines of metrics.jsonl that end in a newline (the last one may be torn by a crash).
  std::vector<std::string> metrics_lines() const {
    std::vector<std::string> lines;
    if (!std::filesystem::exists(metrics_path())) return lines;
    const std::string text = io::read_file(metrics_path());
    std::size_t start = 0;
    for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1)
      if (end > start) lines.push_back(text.substr(start, end - start));
    return lines;
  }

  /// Moves a checkpoint out of the complete set with one atomic rename, then deletes it: a crash
  /// during the deletion leaves a hidden leftover, never a half-deleted iteration_NNNNNN.
  void retire(const std::filesystem::path& checkpoint) const {
    const auto doomed = checkpoints() / ("." + checkpoint.filename().string() + ".removing");
    std::error_code ec;
    std::filesystem::remove_all(doomed, ec);
    std::filesystem::rename(checkpoint, doomed, ec);
    if (ec) throw Error(checkpoint.string() + ": cannot retire the checkpoint: " + ec.message());
    sync_directory(checkpoints());
    std::filesystem::remove_all(doomed, ec);
  }

  static void sync_directory(const std::filesystem::path& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
  }

  std::filesystem::path root_;
};

}  // namespace roel::io
