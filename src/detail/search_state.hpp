// D* Lite's search state: g and rhs of every vertex and the priority queue U.
//
// Memory grows with the vertices a search touches, not with the map, and is 8 bytes per touched
// vertex. D* Lite keeps a vertex in the queue exactly when it is locally inconsistent
// (g != rhs), so:
//  - a consistent vertex stores only its g (rhs == g), as a double;
//  - a queued vertex stores its heap position instead (a NaN bit pattern that no cost can take,
//    since costs are never NaN), and its g and rhs live in its queue entry.
// Vertices are numbered linearly; their slots live in pages of 64 consecutive vertices (a run
// along x), allocated on the first write to one of them. A page table of one pointer per page
// finds them, in memory committed only where it is written (detail/page_table.hpp), so that it
// follows the touched vertices too (a box of 7.5 G cells has a 940 MB table, of which a search
// writes a few MB). A vertex whose page is absent has g = rhs = infinity and is not queued. Pages
// come from chunks that never move, and clear() keeps the chunks for the next search.
//
// The queue is a 4-ary min-heap, each vertex's slot holding its heap position, so that update and
// remove are O(log n). Its entries are split in two arrays by heap position: the keys, which the
// sifts compare (16 bytes: a node's four children span one or two cache lines), and the items
// (g, rhs and the vertex), which only the entries moved and the vertices read touch. The keys are
// stored as 128-bit integers of the same order (Rank), which compare without branches. A 4-ary heap
// is half as deep as a binary one, so a pop moves half as many entries (each move also rewrites
// the moved vertex's slot, a cache miss on a large queue); in a flood the sifts were most of the
// search state's cache misses.
//
// Order: the coarse k1 first (coarse_k1), then the tie key (tie_key).
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#include "detail/page_table.hpp"
#include "detail/vertex.hpp"

namespace dsp::detail {

/// g and rhs of a vertex.
struct Values {
  double g = std::numeric_limits<double>::infinity();
  double rhs = std::numeric_limits<double>::infinity();
};

/// The values of a row of three vertices (SearchState::row_values), not initialised.
struct RowValues {
  double g[3];
  double rhs[3];
  void set(int j, const Values& x) {
    g[j] = x.g;
    rhs[j] = x.rhs;
  }
};

struct Key {
  double k1 = std::numeric_limits<double>::infinity();
  double k2 = std::numeric_limits<double>::infinity();
};

/// The second key: the order of k1 ties. An underconsistent vertex (g < rhs) comes before
/// every other, smaller g first (D* Lite's order: a raise reaches each vertex after the vertex
/// it rested on); then the overconsistent and consistent ones, larger rhs first (nearer the
/// start: on the octile heuristic's plateaus of equal k1 the search dives to the start instead
/// of expanding the whole plateau). Encoded in one double: -1/(1+g) in [-1, 0) for the first,
/// 1/(1+rhs) in (0, 1] for the others.
[[nodiscard]] inline double tie_key(const Values& x) {
  // One division for both cases (-1/y and -(1/y) round alike), no branch on the vertex's kind.
  const double t = 1.0 / (1.0 + std::min(x.g, x.rhs));
  return x.g < x.rhs ? -t : t;
}

/// The low mantissa bits of k1 that the queue ignores (see coarse_k1).
inline constexpr unsigned kCoarseK1Bits = 16;

/// k1 rounded down to a multiple of 2^16 ulps (about 1.5e-11 of its value), so that keys that are
/// equal in exact arithmetic compare equal in floating point and D* Lite's second key decides.
///
/// Why: along a move u -> s' whose heuristic is tight (h(s') = c(u, s') + h(u), e.g. every
/// straight move towards the start through cells costing C_f), k1(u) = (c + g(s')) + h(u) and
/// k1(s') = g(s') + h(s') are equal in exact arithmetic but are rounded differently, a few ulps
/// either way. D* Lite needs such ties broken by k2 (the supporting s' first): otherwise an
/// overconsistent u is expanded before the raise of its support s' reaches it, is raised again
/// afterwards, and a raise that crosses a plateau of tight moves re-expands each vertex once per
/// supporting neighbour that is raised in the wrong order. On geb079.bt (a change that raised
/// the path's cost from 782 to 4116) one replan expanded 12.1 M vertices, one vertex 1293 times;
/// with these keys it expands 295 k, each vertex at most twice (shared/repro/replan-blowup).
///
/// Rounding down is monotone, so every `k1(a) <= k1(b)` of the exact keys survives and the
/// correctness argument of D* Lite is unchanged; only keys within 2^-36 of each other become
/// ties, so the start's g is final to within that relative amount (the property tests compare
/// costs to 1e-9). Keys are never negative (g, rhs, h and k_m are not), so rounding the bit
/// pattern down rounds the value down; +infinity stays +infinity.
[[nodiscard]] inline double coarse_k1(double k1) {
  constexpr std::uint64_t mask = ~((std::uint64_t{1} << kCoarseK1Bits) - 1);
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(k1) & mask);
}

class SearchState {
 public:
  static constexpr unsigned kPageBits = 6;
  static constexpr std::uint32_t kPageSize = 1u << kPageBits;
  /// Pages come in chunks of 8, 16, ... up to 1024 pages (512 kB), so that a short search on a
  /// fresh planner does not pay for a large block.
  static constexpr std::uint32_t kFirstChunkPages = 8;
  static constexpr std::uint32_t kMaxChunkPages = 1024;

  SearchState() = default;
  SearchState(SearchState&&) noexcept = default;
  SearchState& operator=(SearchState&&) noexcept = default;
  SearchState(const SearchState& other) { copy_from(other); }
  SearchState& operator=(const SearchState& other) {
    if (this != &other) {
      SearchState copy(other);
      *this = std::move(copy);
    }
    return *this;
  }

  /// Room for vertices 0..n-1, all untouched; releases every page.
  void reset(std::size_t n) {
    clear_queue();
    keys_.shrink_to_fit();
    items_.shrink_to_fit();
    table_ = PageTable();  // the old mapping goes before the new one is made
    table_ = PageTable((n + kPageSize - 1) >> kPageBits);
    used_.clear();
    used_.shrink_to_fit();
    chunks_.clear();
    chunk_bytes_ = 0;
    chunk_ = 0;
    used_in_chunk_ = 0;
  }
  /// Every vertex back to untouched and every page and the queue released; the page table is
  /// kept.
  void release_pages() {
    clear();
    keys_.shrink_to_fit();
    items_.shrink_to_fit();
    used_.shrink_to_fit();
    chunks_.clear();
    chunk_bytes_ = 0;
  }
  /// Every vertex back to untouched and the queue emptied, in time proportional to the pages in
  /// use; the pages stay allocated for the next search.
  void clear() {
    clear_queue();
    for (const std::uint64_t t : used_)
      table_.clear(t);
    used_.clear();
    chunk_ = 0;
    used_in_chunk_ = 0;
  }

  // ---- reading ----
  [[nodiscard]] Values values(Vertex v) const { return values_of(slot(v)); }
  /// values() of v - 1, v and v + 1 (a row of a neighbourhood): one page holds the three but at
  /// a page's two ends, so one page-table lookup serves them.
  void row_values(Vertex v, RowValues& out) const {
    const auto i = static_cast<std::uint32_t>(v & (kPageSize - 1));
    if (i - 1 < kPageSize - 2) {
      const std::uint64_t* page = table_.get(v >> kPageBits);
      if (page == nullptr) {
        for (int j = 0; j < 3; ++j)
          out.g[j] = out.rhs[j] = kInf;
      } else {
        for (int j = 0; j < 3; ++j)
          out.set(j, values_of(page[i - 1 + static_cast<std::uint32_t>(j)]));
      }
    } else {
      for (int j = 0; j < 3; ++j)
        out.set(j, values(v - 1 + static_cast<Vertex>(j)));
    }
  }
  [[nodiscard]] double g(Vertex v) const {
    const std::uint64_t s = slot(v);
    return is_position(s) ? items_[position(s)].g : std::bit_cast<double>(s);
  }
  [[nodiscard]] bool queued(Vertex v) const { return is_position(slot(v)); }
  /// g of a consistent vertex, +infinity for a queued or untouched one: in a search from scratch
  /// that only lowered values, the cost of the vertices it expanded. Also valid after
  /// release_queue().
  [[nodiscard]] double closed_g(Vertex v) const {
    const std::uint64_t s = slot(v);
    return is_position(s) ? kInf : std::bit_cast<double>(s);
  }
  /// Frees the queue, keeping every vertex's slot: only closed_g() may read the state after it.
  void release_queue() {
    clear_queue();
    keys_.shrink_to_fit();
    items_.shrink_to_fit();
  }

  // ---- writing (UpdateVertex's two outcomes) ----
  /// g = rhs = `g`: the vertex leaves the queue if it was in it.
  void set_consistent(Vertex v, double g) {
    std::uint64_t* s = find(v);
    if (s == nullptr) {
      if (g == kInf)
        return;  // untouched stays untouched, without a page
      s = &at(v);
    }
    if (is_position(*s))
      remove_at(position(*s));
    *s = std::bit_cast<std::uint64_t>(g);
  }
  /// g != rhs: the vertex is queued with key k (inserted, or its entry updated).
  void set_queued(Vertex v, const Values& x, const Key& k) {
    std::uint64_t& s = at(v);
    if (is_position(s)) {
      const std::size_t i = position(s);
      const Item e{x.g, x.rhs, v};
      const Rank r = rank(k);
      if (r < keys_[i]) {
        sift_up(i, r, e);
      } else {
        sift_down(i, r, e);
      }
    } else {
      const std::size_t i = keys_.size();
      const Item e{x.g, x.rhs, v};
      const Rank r = rank(k);
      keys_.push_back(r);
      items_.push_back(e);
      sift_up(i, r, e);
    }
  }
  /// New g and rhs of a queued vertex, its key kept (a later set_queued or set_consistent fixes
  /// the key). Precondition: queued(v).
  void set_values(Vertex v, const Values& x) {
    Item& e = items_[position(slot(v))];
    e.g = x.g;
    e.rhs = x.rhs;
  }
  /// Back to untouched (no page is allocated).
  void forget(Vertex v) { set_consistent(v, kInf); }

  /// Bytes the pages and the queue may take (0: no limit). A page chunk that would pass it is
  /// not allocated: the write throws std::bad_alloc instead, as when the allocation itself fails.
  /// The queue holds at most one entry per allocated vertex, so it is checked with the chunks.
  void set_memory_limit(std::size_t bytes) { memory_limit_ = bytes; }
  [[nodiscard]] std::size_t memory_bytes() const {
    return table_.memory_bytes() + used_.capacity() * sizeof(std::uint64_t) + chunk_bytes_ +
           keys_.capacity() * sizeof(Rank) + items_.capacity() * sizeof(Item);
  }

  // ---- the queue ----
  /// a comes before b in the queue's order.
  [[nodiscard]] static bool before(const Key& a, const Key& b) {
    return a.k1 < b.k1 || (a.k1 == b.k1 && a.k2 < b.k2);
  }
  /// Vertex slots held (64 per allocated page): at least the number of touched vertices, hence
  /// of the vertices any search since clear() has expanded.
  /// The number of vertices this state has room for (reset()'s n, rounded up to a page).
  [[nodiscard]] std::size_t capacity() const { return table_.size() << kPageBits; }
  [[nodiscard]] std::size_t slots() const { return used_.size() * std::size_t{kPageSize}; }
  [[nodiscard]] bool empty() const { return keys_.empty(); }
  [[nodiscard]] std::size_t size() const { return keys_.size(); }
  [[nodiscard]] Key top_key() const { return keys_.empty() ? Key{} : key_of(keys_.front()); }
  [[nodiscard]] Vertex top() const { return items_.front().vertex; }
  /// values(top()), read from its queue entry.
  [[nodiscard]] Values top_values() const { return Values{items_.front().g, items_.front().rhs}; }

  /// Calls f(v) for every queued vertex, in heap order.
  template <class F>
  void for_each_queued(F&& f) const {
    for (const Item& e : items_)
      f(e.vertex);
  }

  /// Calls f(v) for every touched vertex (one with values or a queue entry), page by page.
  template <class F>
  void for_each_touched(F&& f) const {
    for (const std::uint64_t t : used_) {
      const std::uint64_t* page = table_.get(t);
      for (std::uint32_t i = 0; i < kPageSize; ++i) {
        if (page[i] != kUntouched)
          f((t << kPageBits) | i);
      }
    }
  }

  /// This state moved to a new numbering of n vertices: every touched vertex v becomes map(v)
  /// when keep(v), with its values, key and heap position; the others are dropped (a dropped
  /// vertex must not be queued).
  template <class Keep, class Map>
  [[nodiscard]] SearchState relabelled(std::size_t n, Keep&& keep, Map&& map) const {
    SearchState out;
    out.reset(n);
    for (const std::uint64_t t : used_) {
      const std::uint64_t* page = table_.get(t);
      for (std::uint32_t i = 0; i < kPageSize; ++i) {
        const Vertex v = (t << kPageBits) | i;
        if (page[i] != kUntouched && keep(v))
          out.at(map(v)) = page[i];  // a heap position stays valid: the heap keeps its order
      }
    }
    out.keys_ = keys_;
    out.items_ = items_;
    for (Item& e : out.items_)
      e.vertex = map(e.vertex);
    out.memory_limit_ = memory_limit_;
    return out;
  }

 private:
  /// A queue entry but its key.
  struct Item {
    double g;
    double rhs;
    Vertex vertex;
  };
  static constexpr std::size_t kArity = 4;

  /// A key as one unsigned 128-bit integer of the same order (k1, then k2), so that the sifts
  /// compare keys without branches (the outcome of a sift's comparison is a coin toss, and the
  /// branches of comparing two doubles twice were half the mispredictions of a 2D flood). Each
  /// double maps to its bit pattern, the sign bit flipped for a positive value and every bit
  /// for a negative one: an order-preserving bijection of the non-NaN doubles but for -0 < +0,
  /// which keys never hold (g, rhs, h and k_m are sums of positive values or +0; k2 is never
  /// 0, see tie_key).
  __extension__ using Rank = unsigned __int128;
  static std::uint64_t ordered_bits(double d) {
    const auto b = std::bit_cast<std::uint64_t>(d);
    return (b >> 63) != 0 ? ~b : b | (std::uint64_t{1} << 63);
  }
  static double from_ordered_bits(std::uint64_t o) {
    return std::bit_cast<double>((o >> 63) != 0 ? o & ~(std::uint64_t{1} << 63) : ~o);
  }
  static Rank rank(const Key& k) { return (Rank{ordered_bits(k.k1)} << 64) | ordered_bits(k.k2); }
  static Key key_of(Rank r) {
    return Key{from_ordered_bits(static_cast<std::uint64_t>(r >> 64)),
               from_ordered_bits(static_cast<std::uint64_t>(r))};
  }
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  static constexpr std::uint64_t kUntouched = 0x7FF0000000000000u;  // +infinity
  /// The high half of a slot holding a heap position: a negative quiet NaN.
  static constexpr std::uint64_t kPositionTag = 0xFFF8000000000000u;
  static_assert(std::bit_cast<std::uint64_t>(kInf) == kUntouched);

  static bool is_position(std::uint64_t s) { return (s >> 32) == (kPositionTag >> 32); }
  static std::size_t position(std::uint64_t s) { return static_cast<std::uint32_t>(s); }
  static std::uint64_t tag(std::size_t i) { return kPositionTag | static_cast<std::uint32_t>(i); }

  [[nodiscard]] Values values_of(std::uint64_t s) const {
    if (is_position(s)) {
      const Item& e = items_[position(s)];
      return Values{e.g, e.rhs};
    }
    const double g = std::bit_cast<double>(s);
    return Values{g, g};
  }
  [[nodiscard]] std::uint64_t slot(Vertex v) const {
    const std::uint64_t* page = table_.get(v >> kPageBits);
    return page != nullptr ? page[v & (kPageSize - 1)] : kUntouched;
  }
  [[nodiscard]] std::uint64_t* find(Vertex v) {
    std::uint64_t* page = table_.get(v >> kPageBits);
    return page != nullptr ? page + (v & (kPageSize - 1)) : nullptr;
  }
  /// The slot of v for writing; allocates its page.
  [[nodiscard]] std::uint64_t& at(Vertex v) {
    std::uint64_t* page = table_.get(v >> kPageBits);
    if (page == nullptr) [[unlikely]]
      page = new_page(v >> kPageBits);
    return page[v & (kPageSize - 1)];
  }
  /// A vertex known to have a page.
  std::uint64_t& slot_ref(Vertex v) { return table_.get(v >> kPageBits)[v & (kPageSize - 1)]; }

  /// Allocates page t and enters it in the table. Out of line: at() inlines into the search's
  /// updates, and with the table's bookkeeping inline GCC stopped inlining set_queued (42
  /// instructions of a call per update on maze512).
  [[gnu::noinline]] std::uint64_t* new_page(std::uint64_t t) {
    if (chunk_ < chunks_.size() && used_in_chunk_ == chunks_[chunk_].pages) {
      ++chunk_;
      used_in_chunk_ = 0;
    }
    if (chunk_ == chunks_.size()) {
      const std::uint32_t pages =
          std::min(kMaxChunkPages, kFirstChunkPages << std::min<std::size_t>(chunks_.size(), 8));
      const std::size_t bytes = std::size_t{pages} * kPageSize * sizeof(std::uint64_t);
      if (memory_limit_ != 0 && memory_bytes() + bytes > memory_limit_)
        throw std::bad_alloc();
      chunks_.push_back(Chunk{
          std::make_unique_for_overwrite<std::uint64_t[]>(std::size_t{pages} * kPageSize), pages});
      chunk_bytes_ += bytes;
    }
    std::uint64_t* page = chunks_[chunk_].slots.get() + std::size_t{used_in_chunk_} * kPageSize;
    ++used_in_chunk_;
    std::fill(page, page + kPageSize, kUntouched);
    used_.push_back(t);
    table_.set(t) = page;
    return page;
  }

  void copy_from(const SearchState& other) {
    reset(other.capacity());
    for (const std::uint64_t t : other.used_) {
      std::uint64_t* page = &at(t << kPageBits);  // allocates the page
      std::copy_n(other.table_.get(t), kPageSize, page);
    }
    keys_ = other.keys_;
    items_ = other.items_;
    memory_limit_ = other.memory_limit_;
  }

  void clear_queue() {
    keys_.clear();
    items_.clear();
  }
  void remove_at(std::size_t i) {
    const std::size_t last = keys_.size() - 1;
    if (i != last) {
      const Rank k = keys_[last];
      const Item e = items_[last];
      keys_.pop_back();
      items_.pop_back();
      if (i > 0 && k < keys_[(i - 1) / kArity]) {
        sift_up(i, k, e);
      } else {
        sift_down(i, k, e);
      }
    } else {
      keys_.pop_back();
      items_.pop_back();
    }
  }
  void place(std::size_t i, Rank k, const Item& e) {
    keys_[i] = k;
    items_[i] = e;
    slot_ref(e.vertex) = tag(i);
  }
  /// Places the entry (k, e) at position i or above it.
  void sift_up(std::size_t i, Rank k, const Item& e) {
    while (i > 0) {
      const std::size_t parent = (i - 1) / kArity;
      if (!(k < keys_[parent]))
        break;
      place(i, keys_[parent], items_[parent]);
      i = parent;
    }
    place(i, k, e);
  }
  /// Places the entry (k, e) at position i or below it. Among equal children the first wins.
  void sift_down(std::size_t i, Rank k, const Item& e) {
    const std::size_t n = keys_.size();
    while (true) {
      const std::size_t first = kArity * i + 1;
      if (first >= n)
        break;
      std::size_t child = first;
      if (first + kArity <= n) {
        // All four children (the common case): a fixed tournament, the first of equals winning,
        // with no branches.
        const Rank* c = keys_.data() + first;
        const std::size_t a = first + static_cast<std::size_t>(c[1] < c[0]);
        const std::size_t b = first + 2 + static_cast<std::size_t>(c[3] < c[2]);
        child = a ^ ((a ^ b) & (std::size_t{0} - static_cast<std::size_t>(keys_[b] < keys_[a])));
      } else {
        for (std::size_t c = first + 1; c < n; ++c) {
          if (keys_[c] < keys_[child])
            child = c;
        }
      }
      if (!(keys_[child] < k))
        break;
      place(i, keys_[child], items_[child]);
      i = child;
    }
    place(i, k, e);
  }

  struct Chunk {
    std::unique_ptr<std::uint64_t[]> slots;
    std::uint32_t pages = 0;
  };
  PageTable table_;                  // page t (vertices 64 t ...), or nullptr when untouched
  std::vector<std::uint64_t> used_;  // page numbers with a page, in allocation order
  std::vector<Chunk> chunks_;
  std::size_t chunk_bytes_ = 0;
  std::size_t chunk_ = 0;            // the chunk new pages come from
  std::uint32_t used_in_chunk_ = 0;  // its pages in use
  std::vector<Rank> keys_;           // the queue's keys, by heap position
  std::vector<Item> items_;          // the rest of its entries, by heap position
  std::size_t memory_limit_ = 0;
};

}  // namespace dsp::detail
