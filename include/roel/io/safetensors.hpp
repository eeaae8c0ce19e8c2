#pragma once
/// The safetensors format (huggingface/safetensors), so roel's weights open in Python:
///   8 bytes  little-endian u64 N, the header length
///   N bytes  JSON: {"__metadata__": {str: str}, name: {"dtype", "shape", "data_offsets"}, ...}
///            padded with spaces to a multiple of 8 (what the reference writer does)
///   rest     tensor bytes; data_offsets are [begin, end) relative to the end of the header.
/// roel writes F32 tensors only, row-major (C order) as NumPy/PyTorch expect; the reader
/// validates every field and refuses anything else with an `Error` naming the file.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "roel/core/error.hpp"
#include "roel/core/json.hpp"
#include "roel/io/atomic_file.hpp"

namespace roel::io {

/// A named float32 tensor in row-major order.
struct Tensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;

  std::int64_t element_count() const {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    return n;
  }
};

/// The contents of a safetensors file: tensors in file order, plus string metadata.
struct TensorFile {
  std::vector<Tensor> tensors;
  std::map<std::string, std::string> metadata;

  const Tensor* find(std::string_view name) const {
    for (const auto& t : tensors)
      if (t.name == name) return &t;
    return nullptr;
  }
};

namespace detail {
/// The rules of writing and of reading, in one place each, so that whatever loads saves back.
/// A tensor's name: "__metadata__" is the header's metadata entry, "" would load but not save
/// back, and the header is JSON, whose strings are UTF-8.
inline bool is_tensor_name(std::string_view name) { return !name.empty() && name != "__metadata__" && is_utf8(name); }
/// Multiplies the element count `count` by the next dimension `dim`: false when the dimension
/// exceeds int64 (Tensor::shape's type) or the tensor's byte size would exceed uint64.
inline bool extend_count(std::uint64_t& count, std::uint64_t dim) {
  if (dim > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) return false;
  if (dim != 0 && count > std::numeric_limits<std::uint64_t>::max() / 4 / dim) return false;
  count *= dim;
  return true;
}
inline void append_u64_le(std::string& out, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}
inline std::uint64_t read_u64_le(const unsigned char* p) {
  std::uint64_t value = 0;
  for (int i = 0; i < 8; ++i) value |= std::uint64_t(p[i]) << (8 * i);
  return value;
}
inline void append_f32_le(std::string& out, const float* data, std::size_t n) {
  if (n == 0) return;  // an empty tensor may have no storage at all (memcpy from null is UB)
  const std::size_t start = out.size();
  out.resize(start + 4 * n);
  std::memcpy(out.data() + start, data, 4 * n);
  if constexpr (std::endian::native == std::endian::big) {
    for (std::size_t i = 0; i < n; ++i) std::reverse(out.begin() + start + 4 * i, out.begin() + start + 4 * i + 4);
  }
}
}  // namespace detail

/// The bytes of a safetensors file holding `file` (tensors in the given order).
inline std::string serialize_safetensors(const TensorFile& file) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!file.metadata.empty()) {
    nlohmann::ordered_json meta = nlohmann::ordered_json::object();
    for (const auto& [k, v] : file.metadata) {
      if (!is_utf8(k) || !is_utf8(v))
        throw Error::invalid("safetensors", "__metadata__", "(a key or value that is not UTF-8)", "UTF-8 text");
      meta[k] = v;
    }
    header["__metadata__"] = meta;
  }
  std::uint64_t offset = 0;
  for (const auto& t : file.tensors) {
    if (!detail::is_tensor_name(t.name))
      throw Error::invalid("safetensors", "tensor name", '"' + (is_utf8(t.name) ? t.name : "(not UTF-8)") + '"',
                           "a non-empty UTF-8 name other than __metadata__");
    std::uint64_t count = 1;
    for (const auto d : t.shape)
      if (d < 0 || !detail::extend_count(count, static_cast<std::uint64_t>(d)))
        throw Error::invalid("safetensors", t.name + " shape", d,
                             "non-negative dimensions whose tensor's byte size fits in 64 bits");
    if (t.data.size() != count)
      throw Error::invalid("safetensors", t.name, t.data.size(), "as many values as the shape holds");
    if (header.contains(t.name)) throw Error::invalid("safetensors", "tensor name", t.name, "unique names");
    const std::uint64_t bytes = 4 * static_cast<std::uint64_t>(t.data.size());
    header[t.name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string json = header.dump();
  while (json.size() % 8 != 0) json.push_back(' ');
  std::string out;
  out.reserve(8 + json.size() + offset);
  detail::append_u64_le(out, json.size());
  out += json;
  for (const auto& t : file.tensors) detail::append_f32_le(out, t.data.data(), t.data.size());
  return out;
}

/// Parses safetensors bytes; `where` names the source in error messages.
inline TensorFile parse_safetensors(std::string_view bytes, const std::string& where) {
  auto fail = [&](const std::string& what) -> Error {
    return Error(where + ": not a valid safetensors file: " + what);
  };
  if (bytes.size() < 8) throw fail("shorter than the 8-byte header length (truncated?)");
  const auto* base = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::uint64_t header_size = detail::read_u64_le(base);
  if (header_size > bytes.size() - 8 || header_size > (100u << 20))
    throw fail("header length " + std::to_string(header_size) + " exceeds the file size " +
               std::to_string(bytes.size()) + " (truncated?)");
  nlohmann::json header;
  try {
    header = parse_json(bytes.substr(8, header_size), where);
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("header is not JSON: ") + e.what());
  }
  if (!header.is_object()) throw fail("header is not a JSON object");
  const std::uint64_t data_size = bytes.size() - 8 - header_size;
  const unsigned char* data = base + 8 + header_size;

  TensorFile file;
  struct Range {
    std::uint64_t begin, end;
    std::size_t index;
  };
  std::vector<Range> ranges;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const auto& entry = it.value();
    if (name == "__metadata__") {
      if (!entry.is_object()) throw fail("__metadata__ is not an object");
      for (auto m = entry.begin(); m != entry.end(); ++m) {
        if (!m.value().is_string()) throw fail("__metadata__ value for '" + m.key() + "' is not a string");
        file.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    if (!detail::is_tensor_name(name))
      throw fail("tensor name \"\": expected a non-empty name");  // JSON keys are UTF-8
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") || !entry.contains("data_offsets"))
      throw fail("tensor '" + name + "' lacks dtype, shape or data_offsets");
    if (entry["dtype"] != "F32") {
      std::string dtype = entry["dtype"].dump();  // escaped: one line
      if (dtype.size() > 40) dtype = "(" + std::to_string(dtype.size()) + " bytes of JSON)";
      throw fail("tensor '" + name + "' has dtype " + dtype + ", roel reads only F32");
    }
    const auto& shape = entry["shape"];
    const auto& offsets = entry["data_offsets"];
    if (!shape.is_array()) throw fail("tensor '" + name + "' shape is not an array");
    if (!offsets.is_array() || offsets.size() != 2 || !offsets[0].is_number_unsigned() ||
        !offsets[1].is_number_unsigned())
      throw fail("tensor '" + name + "' data_offsets is not [begin, end]");
    Tensor t;
    t.name = name;
    std::uint64_t count = 1;
    for (const auto& d : shape) {
      if (!d.is_number_unsigned()) throw fail("tensor '" + name + "' has a non-integer dimension");
      const std::uint64_t dim = d.get<std::uint64_t>();
      if (!detail::extend_count(count, dim))
        throw fail("tensor '" + name + "' shape overflows: dimension " + std::to_string(dim) +
                   ", expected at most 2^63 - 1 and a byte size that fits in 64 bits");
      t.shape.push_back(static_cast<std::int64_t>(dim));
    }
    const std::uint64_t begin = offsets[0].get<std::uint64_t>();
    const std::uint64_t end = offsets[1].get<std::uint64_t>();
    if (begin > end || end > data_size)
      throw fail("tensor '" + name + "' data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
                 "] lie outside the " + std::to_string(data_size) + " data bytes (truncated?)");
    if (end - begin != 4 * count)
      throw fail("tensor '" + name + "' holds " + std::to_string(end - begin) + " bytes, its shape needs " +
                 std::to_string(4 * count));
    t.data.resize(count);
    if (count > 0) std::memcpy(t.data.data(), data + begin, 4 * count);
    if constexpr (std::endian::native == std::endian::big) {
      auto* raw = reinterpret_cast<unsigned char*>(t.data.data());
      for (std::uint64_t i = 0; i < count; ++i) std::reverse(raw + 4 * i, raw + 4 * i + 4);
    }
    ranges.push_back({begin, end, file.tensors.size()});
    file.tensors.push_back(std::move(t));
  }
  // The spec requires the data to be fully covered by non-overlapping tensors.
  // Ties on begin are empty tensors next to a non-empty one: the empty ones come first.
  std::stable_sort(ranges.begin(), ranges.end(), [](const Range& a, const Range& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  std::uint64_t cursor = 0;
  for (const auto& r : ranges) {
    if (r.begin != cursor) throw fail("tensor data overlaps or leaves a gap at byte " + std::to_string(cursor));
    cursor = r.end;
  }
  if (cursor != data_size) throw fail(std::to_string(data_size - cursor) + " trailing bytes after the last tensor");
  // Tensors in file order, not JSON-key order.
  std::vector<Tensor> ordered;
  ordered.reserve(ranges.size());
  for (const auto& r : ranges) ordered.push_back(std::move(file.tensors[r.index]));
  file.tensors = std::move(ordered);
  return file;
}

inline void save_safetensors(const std::filesystem::path& path, const TensorFile& file) {
  write_file_atomically(path, serialize_safetensors(file));
}

inline TensorFile load_safetensors(const std::filesystem::path& path) {
  return parse_safetensors(read_file(path), path.string());
}

}  // namespace roel::io
