#pragma once
/// The one seam for every network product: C = A·B or C += A·B, in the network's precision.
///
/// - `Precision::fp32` (the default, the paper's precision): an Eigen product, so Eigen's own
///   GEMM or OpenBLAS (EIGEN_USE_BLAS) — the same expressions and bits as before this seam.
/// - `Precision::bf16`: both factors rounded to bfloat16 (round to nearest even), multiplied
///   with fp32 accumulation by a oneDNN matmul primitive (what PyTorch's CPU autocast uses).
///   Only the products are bf16: master weights, Adam moments, biases, activations' derivatives,
///   losses, log-sum-exp and normalizers stay fp32, and C is fp32.
///
/// bf16 is refused with a roel::Error where roel was built without oneDNN (target roel::roel
/// links it when libdnnl-dev is installed) or the CPU lacks AVX512_BF16 (oneDNN would fall back
/// to kernels slower than fp32). Each thread keeps its primitives, cached per shape, and its
/// bf16 copies of the factors, so a step at a fixed batch size allocates nothing. oneDNN runs
/// on one OpenMP thread per calling thread: parallelism lives in the executor and the lanes
/// (design.md), and a product's bits then depend only on its operands, never on thread counts.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "roel/core/error.hpp"
#include "roel/core/settings.hpp"

#if defined(ROEL_HAVE_DNNL)
#include <immintrin.h>
#if __has_include(<omp.h>)
#include <omp.h>
#else
// libgomp's entry point (oneDNN's OpenMP runtime), for compilers that ship no omp.h of their own.
extern "C" void omp_set_num_threads(int);
#endif

#include <algorithm>
#include <oneapi/dnnl/dnnl.hpp>
#endif

namespace roel::nn {

/// The precision of a network's products (see the file comment).
enum class Precision { fp32, bf16 };

}  // namespace roel::nn

template <>
struct roel::SettingChoices<roel::nn::Precision> {
  static constexpr std::array<std::pair<nn::Precision, const char*>, 2> values{
      {{nn::Precision::fp32, "fp32"}, {nn::Precision::bf16, "bf16"}}};
};

namespace roel::nn {

inline std::string to_string(Precision p) { return SettingCodec<Precision>::name(p); }

/// "fp32" or "bf16"; anything else is an Error naming `where`, `key` and the value.
inline Precision parse_precision(std::string_view value, std::string_view where, std::string_view key = "precision") {
  return SettingCodec<Precision>::parse(value, std::string(where), std::string(key));
}

/// Why bf16 cannot run, given what the build and the CPU offer; nothing when it can. The one
/// place of the rule, a pure function so that tests can ask it about other machines.
inline std::optional<std::string> bf16_unavailable_reason(bool built_with_onednn, bool cpu_has_avx512_bf16) {
  if (!built_with_onednn)
    return "roel was built without oneDNN (Debian: libdnnl-dev; target roel::roel links it "
           "when it is installed)";
  if (!cpu_has_avx512_bf16) return "this CPU lacks AVX512_BF16 (bf16 products would be slower than fp32 here)";
  return std::nullopt;
}

inline bool built_with_onednn() noexcept {
#if defined(ROEL_HAVE_DNNL)
  return true;
#else
  return false;
#endif
}

inline bool cpu_has_avx512_bf16() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512bf16") && __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

/// Throws unless `p` runs here: `where` and `key` name the setting that asked for it.
inline void require_precision(Precision p, std::string_view where, std::string_view key = "precision") {
  if (p != Precision::bf16) return;
  if (auto reason = bf16_unavailable_reason(built_with_onednn(), cpu_has_avx512_bf16()))
    throw Error::invalid(where, key, "bf16", "fp32 here: " + *reason);
}

/// bfloat16 of x, rounded to nearest even, as the hardware conversion does it: NaN stays a
/// (quiet) NaN and denormal inputs become signed zeros (VCVTNE2PS2BF16 treats them as zero),
/// so that a value rounds the same whether it lands in the vector body or the scalar tail.
inline std::uint16_t to_bf16(float x) noexcept {
  std::uint32_t u = std::bit_cast<std::uint32_t>(x);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((u >> 16) | 0x40u);
  if ((u & 0x7f800000u) == 0) return static_cast<std::uint16_t>((u >> 16) & 0x8000u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(u >> 16);
}

inline float from_bf16(std::uint16_t b) noexcept { return std::bit_cast<float>(static_cast<std::uint32_t>(b) << 16); }

namespace detail {

/// C = A·B (or +=) as an Eigen product: the fp32 path, and any precision for other scalars.
template <class A, class B, class C>
void eigen_product(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, C&& c, bool accumulate) {
  if (accumulate)
    c.noalias() += a.derived() * b.derived();
  else
    c.noalias() = a.derived() * b.derived();
}

#if defined(ROEL_HAVE_DNNL)

__attribute__((target("avx512f,avx512bf16"))) inline void to_bf16_avx512(const float* in, std::uint16_t* out,
                                                                         std::size_t n) {
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m512 lo = _mm512_loadu_ps(in + i);
    const __m512 hi = _mm512_loadu_ps(in + i + 16);
    _mm512_storeu_si512(static_cast<void*>(out + i), (__m512i)_mm512_cvtne2ps_pbh(hi, lo));
  }
  for (; i < n; ++i) out[i] = to_bf16(in[i]);
}

/// A factor as oneDNN sees it: a dense bf16 copy with the source's orientation.
struct Factor {
  Eigen::Index rows, cols;
  bool row_major;  ///< contiguous along a row (a transposed column-major block)
};

/// Packs the strided float matrix (`outer` runs of `inner` contiguous values, `stride` apart)
/// into `out` densely, rounding to bf16.
inline void pack_bf16(const float* data, Eigen::Index outer, Eigen::Index inner, Eigen::Index stride,
                      std::vector<std::uint16_t>& out) {
  const auto size = static_cast<std::size_t>(outer * inner);
  if (out.size() < size) out.resize(size);
  if (stride == inner) {
    to_bf16_avx512(data, out.data(), size);
    return;
  }
  for (Eigen::Index j = 0; j < outer; ++j)
    to_bf16_avx512(data + j * stride, out.data() + j * inner, static_cast<std::size_t>(inner));
}

/// One thread's oneDNN state: engine, stream, the primitives by shape, the bf16 copies.
class Bf16Context {
 public:
  static Bf16Context& of_this_thread() {
    thread_local Bf16Context context;
    return context;
  }

  /// dst (N×M row-major, leading dimension ldc) = src (N×K) · weights (K×M) [+ dst].
  void matmul(Eigen::Index n, Eigen::Index k, Eigen::Index m, bool src_row_major, bool weights_row_major, float* dst,
              Eigen::Index ldc, bool accumulate) {
    const Key key{n, k, m, ldc, src_row_major, weights_row_major, accumulate};
    Entry* entry = nullptr;
    for (Entry& e : entries_)
      if (e.key == key) entry = &e;
    if (entry == nullptr) entry = &entries_.emplace_back(make_entry(key));
    entry->src.set_data_handle(src_.data());
    entry->weights.set_data_handle(weights_.data());
    entry->dst.set_data_handle(dst);
    entry->primitive.execute(
        stream_, {{DNNL_ARG_SRC, entry->src}, {DNNL_ARG_WEIGHTS, entry->weights}, {DNNL_ARG_DST, entry->dst}});
    stream_.wait();
  }

  std::vector<std::uint16_t>& src() noexcept { return src_; }
  std::vector<std::uint16_t>& weights() noexcept { return weights_; }

 private:
  struct Key {
    Eigen::Index n, k, m, ldc;
    bool src_row_major, weights_row_major, accumulate;
    bool operator==(const Key&) const = default;
  };
  struct Entry {
    Key key;
    dnnl::matmul primitive;
    dnnl::memory src, weights, dst;
  };

  Bf16Context() : engine_(dnnl::engine::kind::cpu, 0), stream_(engine_) {
    // One OpenMP thread for this thread's primitives (see the file comment).
    omp_set_num_threads(1);
  }

  Entry make_entry(const Key& key) {
    using dt = dnnl::memory::data_type;
    using dims = dnnl::memory::dims;
    // A dense matrix of r × c is {c, 1} strides row-major, {1, r} column-major.
    auto strides = [](Eigen::Index r, Eigen::Index c, bool row_major) { return row_major ? dims{c, 1} : dims{1, r}; };
    const dnnl::memory::desc src({key.n, key.k}, dt::bf16, strides(key.n, key.k, key.src_row_major));
    const dnnl::memory::desc weights({key.k, key.m}, dt::bf16, strides(key.k, key.m, key.weights_row_major));
    const dnnl::memory::desc dst({key.n, key.m}, dt::f32, dims{key.ldc, 1});
    dnnl::primitive_attr attr;
    if (key.accumulate) {
      dnnl::post_ops ops;
      ops.append_sum(1.0f);
      attr.set_post_ops(ops);
    }
    const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(src, weights, dst), attr, engine_);
    return Entry{key, dnnl::matmul(pd), dnnl::memory(src, engine_, nullptr), dnnl::memory(weights, engine_, nullptr),
                 dnnl::memory(dst, engine_, nullptr)};
  }

  dnnl::engine engine_;
  dnnl::stream stream_;
  std::vector<Entry> entries_;  ///< a network has a handful of shapes: a linear search is enough
  std::vector<std::uint16_t> src_, weights_;
};

/// Rounds a float expression with direct access to bf16 into `out`; returns its orientation.
template <class M>
Factor pack_factor(const Eigen::MatrixBase<M>& m, std::vector<std::uint16_t>& out) {
  static_assert(bool(M::Flags & Eigen::DirectAccessBit),
                "bf16 gemm: factors must be matrices, blocks, maps or their transposes");
  const bool row_major = bool(M::IsRowMajor);
  const Eigen::Index rows = m.rows(), cols = m.cols();
  const Eigen::Index inner = row_major ? cols : rows, outer = row_major ? rows : cols;
  if (m.derived().innerStride() != 1) throw Error("bf16 gemm: a factor with a non-unit inner stride");
  pack_bf16(m.derived().data(), outer, inner, m.derived().outerStride(), out);
  return {rows, cols, row_major};
}

/// C = A·B [+ C] in bf16 with fp32 accumulation. C (M×N, column-major) is Cᵀ = Bᵀ·Aᵀ row-major
/// to oneDNN, so the batch-as-columns layout maps onto its plain row-major matmul without any
/// transposition: src = Bᵀ (N×K), weights = Aᵀ (K×M).
template <class A, class B, class C>
void bf16_product(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, C& c, bool accumulate) {
  static_assert(!bool(std::remove_cvref_t<C>::IsRowMajor), "bf16 gemm: C must be column-major");
  if (c.rows() == 0 || c.cols() == 0) return;
  if (a.cols() == 0) {
    if (!accumulate) c.setZero();
    return;
  }
  if (c.innerStride() != 1) throw Error("bf16 gemm: C with a non-unit inner stride");
  Bf16Context& context = Bf16Context::of_this_thread();
  const Factor fa = pack_factor(a, context.weights());
  const Factor fb = pack_factor(b, context.src());
  // Bᵀ is row-major exactly when B is column-major; likewise Aᵀ.
  context.matmul(fb.cols, fb.rows, fa.rows, !fb.row_major, !fa.row_major, c.data(), c.outerStride(), accumulate);
}

#endif  // ROEL_HAVE_DNNL

}  // namespace detail

/// c = a·b, or c += a·b when `accumulate`, in `precision` (see the file comment). `a` and `b`
/// are matrices, blocks or maps, or their `.transpose()`; c is a column-major matrix or block
/// already sized rows(a) × cols(b). Other scalars than float (gradient checks in double) always
/// take the Eigen product.
template <class A, class B, class C>
void gemm(Precision precision, const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, C&& c,
          bool accumulate = false) {
  using Scalar = typename A::Scalar;
  if constexpr (std::is_same_v<Scalar, float>) {
    if (precision == Precision::bf16) {
#if defined(ROEL_HAVE_DNNL)
      detail::bf16_product(a, b, c, accumulate);
      return;
#else
      require_precision(precision, "nn::gemm");
#endif
    }
  }
  detail::eigen_product(a, b, c, accumulate);
}

}  // namespace roel::nn
