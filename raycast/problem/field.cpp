#include "field.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vrquad::detail {

std::vector<double> sample_buffer(std::size_t n) {
  std::vector<double> v;
  v.reserve(n);
#if defined(MADV_HUGEPAGE)
  // This machine kind's kernel gives transparent huge pages to the regions that ask (THP
  // "madvise"): a fresh 4 KiB page costs a fault, some 4 ms a MB here, which was what sampling a
  // large grid took (the values' compute a tenth of it). Asked before the first touch, so that
  // the zero fill below faults 2 MiB at a time. A hint: where it is refused nothing changes.
  const std::size_t bytes = n * sizeof(double), page = 4096;
  if (bytes >= (std::size_t(4) << 20)) {
    const auto start = reinterpret_cast<std::uintptr_t>(v.data()) & ~(page - 1);
    madvise(reinterpret_cast<void*>(start), bytes + (reinterpret_cast<std::uintptr_t>(v.data()) - start), MADV_HUGEPAGE);
  }
#endif
  v.resize(n);
  return v;
}

}  // namespace vrquad::detail
