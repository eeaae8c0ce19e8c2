#pragma once
/// SerialExecutor: runs jobs one after another on the calling thread — the reference every
/// other executor must reproduce bit for bit.
#include <cstddef>
#include <type_traits>
#include <vector>

namespace roel::exec {

class SerialExecutor {
 public:
  template <class F>
  auto map(std::size_t count, F&& job) -> std::vector<std::invoke_result_t<F&, std::size_t>> {
    std::vector<std::invoke_result_t<F&, std::size_t>> results;
    results.reserve(count);
    for (std::size_t i = 0; i < count; ++i) results.push_back(job(i));
    return results;
  }
  std::size_t workers() const noexcept { return 1; }
};

}  // namespace roel::exec
