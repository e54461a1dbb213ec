// The search state's page table: one pointer per page of 64 vertices, for every vertex of the box,
// in memory the operating system commits only where it is written.
//
// Why: a box of 7.5 G cells (a mine at 0.1 m) has 117 M pages, a 940 MB table, of which a search
// writes the parts around the vertices it touches. On Linux the table is an anonymous private
// mapping, untouched parts of which read as the shared zero page and cost no memory; it is kept
// out of transparent huge pages so that a write commits 4 kB, not 2 MB. So one table read finds a
// page, as with a dense table (a two-level table adds a dependent read to every vertex lookup),
// and the memory follows the touched vertices. Elsewhere the table is
// calloc'd, which large allocations also commit lazily on common systems.
//
// memory_bytes() counts the 4 kB parts of the table written since it was made (a bitmap, a bit
// per part, says which), not its address space; a small table is written whole when made.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace dsp::detail {

class PageTable {
 public:
  static constexpr std::size_t kPartBytes = 4096;
  /// Tables up to this size (boxes up to 8 M cells: the Moving AI maps, geb079) are committed when
  /// made, as a vector would be, so that the first searches on them take no page faults (0.3 ms
  /// of a 2.5 ms run of 20 plans on Simple.3dmap); larger ones as they are written.
  static constexpr std::size_t kEagerBytes = std::size_t{1} << 20;

  PageTable() = default;
  /// n entries, all nullptr. Throws std::bad_alloc when the address space is not granted.
  explicit PageTable(std::size_t n) : n_(n) {
    if (n == 0)
      return;
    bytes_ = n * sizeof(std::uint64_t*);
#if defined(__linux__)
    void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED)
      throw std::bad_alloc();
#if defined(MADV_NOHUGEPAGE)
    (void)madvise(p, bytes_, MADV_NOHUGEPAGE);  // a hint only
#endif
#else
    void* p = std::calloc(n, sizeof(std::uint64_t*));
    if (p == nullptr)
      throw std::bad_alloc();
#endif
    data_ = static_cast<std::uint64_t**>(p);
    written_.assign(bitmap_bytes(n) / sizeof(std::uint64_t), 0);
    if (bytes_ <= kEagerBytes) {
      // Committed now: a search on a small map then takes no page faults on its table.
      std::fill(data_, data_ + n_, nullptr);
      std::fill(written_.begin(), written_.end(), ~std::uint64_t{0});
      written_parts_ = (bytes_ + kPartBytes - 1) / kPartBytes;
    }
  }
  PageTable(PageTable&& o) noexcept {
    swap(o);
  }
  PageTable& operator=(PageTable&& o) noexcept {
    PageTable(std::move(o)).swap(*this);
    return *this;
  }
  PageTable(const PageTable&) = delete;
  PageTable& operator=(const PageTable&) = delete;
  ~PageTable() {
    release();
  }

  [[nodiscard]] std::size_t size() const {
    return n_;
  }
  /// Entry i, for reading (an entry never written is nullptr).
  [[nodiscard]] std::uint64_t* get(std::size_t i) const {
    return data_[i];
  }
  /// Entry i, for writing a page's pointer into it.
  [[nodiscard]] std::uint64_t*& set(std::size_t i) {
    const std::size_t part = i * sizeof(std::uint64_t*) / kPartBytes;
    std::uint64_t& w = written_[part >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (part & 63);
    if ((w & bit) == 0) {
      w |= bit;
      ++written_parts_;
    }
    return data_[i];
  }
  /// Entry i back to nullptr (its part was written before).
  void clear(std::size_t i) {
    data_[i] = nullptr;
  }
  /// The bitmap's bytes for a table of n entries: what a table costs before it is written.
  [[nodiscard]] static std::size_t bitmap_bytes(std::size_t n) {
    const std::size_t parts = (n * sizeof(std::uint64_t*) + kPartBytes - 1) / kPartBytes;
    return (parts + 63) / 64 * sizeof(std::uint64_t);
  }
  /// memory_bytes() of a table of n entries when made: the bitmap, and the table itself when it
  /// is committed at once (kEagerBytes).
  [[nodiscard]] static std::size_t bytes_when_made(std::size_t n) {
    const std::size_t bytes = n * sizeof(std::uint64_t*);
    const std::size_t table = bytes <= kEagerBytes ? (bytes + kPartBytes - 1) / kPartBytes : 0;
    return table * kPartBytes + bitmap_bytes(n);
  }
  /// What the table costs: its written parts and the bitmap.
  [[nodiscard]] std::size_t memory_bytes() const {
    return written_parts_ * kPartBytes + written_.capacity() * sizeof(std::uint64_t);
  }

 private:
  void swap(PageTable& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(n_, o.n_);
    std::swap(bytes_, o.bytes_);
    std::swap(written_, o.written_);
    std::swap(written_parts_, o.written_parts_);
  }
  void release() {
    if (data_ == nullptr)
      return;
#if defined(__linux__)
    (void)munmap(data_, bytes_);
#else
    std::free(data_);
#endif
    data_ = nullptr;
  }

  std::uint64_t** data_ = nullptr;
  std::size_t n_ = 0;
  std::size_t bytes_ = 0;
  std::vector<std::uint64_t> written_;  // a bit per 4 kB part of the table: written
  std::size_t written_parts_ = 0;
};

}  // namespace dsp::detail
