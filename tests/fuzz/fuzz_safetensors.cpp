// libFuzzer target: the safetensors reader. Any byte string either parses or is refused with
// roel::Error; what parses serializes and parses back to the same tensors, bit for bit.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include <roel/io/safetensors.hpp>

namespace {
bool same(const roel::io::TensorFile& a, const roel::io::TensorFile& b) {
  if (a.metadata != b.metadata || a.tensors.size() != b.tensors.size()) return false;
  for (std::size_t i = 0; i < a.tensors.size(); ++i) {
    const auto &x = a.tensors[i], &y = b.tensors[i];
    if (x.name != y.name || x.shape != y.shape || x.data.size() != y.data.size()) return false;
    if (!x.data.empty() && std::memcmp(x.data.data(), y.data.data(), 4 * x.data.size()) != 0) return false;
  }
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  roel::io::TensorFile file;
  try {
    file = roel::io::parse_safetensors(bytes, "fuzz.safetensors");
  } catch (const roel::Error&) {
    return 0;  // refused with a message: the promise
  }
  const auto again = roel::io::parse_safetensors(roel::io::serialize_safetensors(file), "round trip");
  if (!same(file, again)) {
    std::fprintf(stderr, "safetensors: parse(serialize(parse(x))) differs from parse(x)\n");
    std::abort();
  }
  return 0;
}
