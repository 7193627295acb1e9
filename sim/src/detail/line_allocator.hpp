#pragma once
// LineAllocator: storage that starts on a 64-byte cache-line boundary.
//
// The engine's block buffers are multiples of 4 KB long (256 epochs x 32 rows of floats,
// 256 x 30 doubles, ...), and malloc returned them 16 bytes past a line: every 64-byte
// vector access of the composing kernel, the moving average, the transpose and the
// fusion straddled two lines. Which 16 bytes past which line depended on the heap's
// history, and BM_Pipeline/1 moved from 2.36 to 2.47 ns per sample when the benchmark
// allocated a few hundred bytes more before it; on lines it stays at 2.32-2.37 ns
// whatever comes before (docs/sim.md section 7). Giving each buffer its own offset within
// a 4 KB page as well (against 4K aliasing of loads and stores) was measured and gained
// nothing more.
#include <cstddef>
#include <limits>
#include <new>
#include <vector>

namespace gyroarray::sim::detail {

template <class T>
struct LineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kLine{64};

  LineAllocator() noexcept = default;
  template <class U>
  LineAllocator(const LineAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::numeric_limits<std::size_t>::max() / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(::operator new(n * sizeof(T), kLine));
  }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kLine); }

  template <class U>
  bool operator==(const LineAllocator<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const LineAllocator<U>&) const noexcept { return false; }
};

/// A std::vector on cache-line-aligned storage.
template <class T>
using LineVector = std::vector<T, LineAllocator<T>>;

}  // namespace gyroarray::sim::detail
