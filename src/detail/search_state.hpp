// D* Lite's search state: g and rhs of every vertex and the priority queue U.
//
// Memory grows with the vertices a search touches, not with the map. Vertices are numbered
// linearly; their values live in pages of 64 consecutive vertices (a run along x), allocated on
// the first write to one of them. A page table of one pointer per 64 vertices (an eighth of a
// byte per cell) finds them; a vertex whose page is absent has g = rhs = infinity and is not
// queued. Pages come from chunks that never move, so a reference to a node stays valid while
// other pages are allocated, and clear() keeps the chunks for the next search.
//
// The queue is a binary min-heap of (key, vertex); every node holds its heap position, so that
// update and remove are O(log n).
//
// Order: k1 first; ties in k1 go to the smaller k2 (D* Lite's order), or, in the fresh-search
// order, to the larger k2. See Planner::Impl::initialise() for why the second is safe before the
// first cost change and much faster on grids, whose octile heuristic leaves vast plateaus of
// equal k1.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <vector>

namespace dsp::detail {

struct Key {
  double k1 = std::numeric_limits<double>::infinity();
  double k2 = std::numeric_limits<double>::infinity();
};

/// Heap position of a vertex that is not in the queue.
inline constexpr std::uint32_t kNotQueued = 0xFFFFFFFFu;

struct Node {
  double g = std::numeric_limits<double>::infinity();
  double rhs = std::numeric_limits<double>::infinity();
  std::uint32_t pos = kNotQueued;  ///< index in the heap, or kNotQueued

  [[nodiscard]] bool queued() const { return pos != kNotQueued; }
  /// Nothing to keep: the values of a vertex no search has reached.
  [[nodiscard]] bool untouched() const {
    return g == std::numeric_limits<double>::infinity() &&
           rhs == std::numeric_limits<double>::infinity() && !queued();
  }
};

class SearchState {
 public:
  static constexpr unsigned kPageBits = 6;
  static constexpr std::uint32_t kPageSize = 1u << kPageBits;
  /// Pages come in chunks of 8, 16, ... up to 256 pages (393 kB), so that a short search on a
  /// fresh planner does not pay for a large block.
  static constexpr std::uint32_t kFirstChunkPages = 8;
  static constexpr std::uint32_t kMaxChunkPages = 256;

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
    heap_.clear();
    heap_.shrink_to_fit();
    table_.assign((n + kPageSize - 1) >> kPageBits, nullptr);
    used_.clear();
    used_.shrink_to_fit();
    chunks_.clear();
    chunk_bytes_ = 0;
    pages_in_use_ = 0;
    chunk_ = 0;
    used_in_chunk_ = 0;
  }
  /// Every vertex back to untouched and the queue emptied, in time proportional to the pages in
  /// use; the pages stay allocated for the next search.
  void clear() {
    heap_.clear();
    for (const std::uint32_t t : used_)
      table_[t] = nullptr;
    used_.clear();
    pages_in_use_ = 0;
    chunk_ = 0;
    used_in_chunk_ = 0;
  }

  /// The values of v (untouched ones for a vertex without a page).
  [[nodiscard]] const Node& get(std::uint32_t v) const {
    const Node* page = table_[v >> kPageBits];
    return page != nullptr ? page[v & (kPageSize - 1)] : kUntouched;
  }
  /// The values of v for writing; allocates its page. The reference stays valid until clear()
  /// or reset().
  [[nodiscard]] Node& at(std::uint32_t v) {
    Node*& page = table_[v >> kPageBits];
    if (page == nullptr)
      page = new_page(v >> kPageBits);
    return page[v & (kPageSize - 1)];
  }
  /// The values of v if its page exists, else nullptr (no allocation).
  [[nodiscard]] Node* find(std::uint32_t v) {
    Node* page = table_[v >> kPageBits];
    return page != nullptr ? page + (v & (kPageSize - 1)) : nullptr;
  }
  /// Calls f(v, node) for every vertex of every allocated page (untouched ones included).
  template <class F>
  void for_each_allocated(F&& f) const {
    for (const std::uint32_t t : used_) {
      const Node* page = table_[t];
      for (std::uint32_t i = 0; i < kPageSize; ++i)
        f((t << kPageBits) | i, page[i]);
    }
  }

  [[nodiscard]] std::size_t pages_in_use() const { return pages_in_use_; }
  /// Bytes the pages and the queue may take (0: no limit). A page chunk that would pass it is
  /// not allocated: at() throws std::bad_alloc instead, as when the allocation itself fails.
  /// The queue holds at most one entry per allocated vertex, so it is checked with the chunks.
  void set_memory_limit(std::size_t bytes) { memory_limit_ = bytes; }
  [[nodiscard]] std::size_t memory_bytes() const {
    return table_.capacity() * sizeof(Node*) + used_.capacity() * sizeof(std::uint32_t) +
           chunk_bytes_ + heap_.capacity() * sizeof(Entry);
  }

  // ---- the queue ----
  /// a comes before b in the queue's order.
  [[nodiscard]] bool before(const Key& a, const Key& b) const {
    if (a.k1 != b.k1)
      return a.k1 < b.k1;
    return larger_k2_first_ ? a.k2 > b.k2 : a.k2 < b.k2;
  }
  /// Switches the order of k1 ties (see above) and restores the heap in O(size).
  void set_larger_k2_first(bool on) {
    if (on == larger_k2_first_)
      return;
    larger_k2_first_ = on;
    for (std::size_t i = heap_.size() / 2; i-- > 0;)
      sift_down(i);
  }
  [[nodiscard]] bool empty() const { return heap_.empty(); }
  [[nodiscard]] std::size_t size() const { return heap_.size(); }
  [[nodiscard]] Key top_key() const { return heap_.empty() ? Key{} : heap_.front().key; }
  [[nodiscard]] std::uint32_t top() const { return heap_.front().vertex; }

  /// Precondition: !n.queued(), n is at(v).
  void insert(std::uint32_t v, Node& n, const Key& k) {
    heap_.push_back(Entry{k, v});
    n.pos = static_cast<std::uint32_t>(heap_.size() - 1);
    sift_up(heap_.size() - 1);
  }
  /// Precondition: n.queued(), n is at(v).
  void update(Node& n, const Key& k) {
    const std::size_t i = n.pos;
    const Key old = heap_[i].key;
    heap_[i].key = k;
    if (before(k, old)) {
      sift_up(i);
    } else {
      sift_down(i);
    }
  }
  /// Precondition: n.queued(), n is at(v).
  void remove(Node& n) {
    const std::size_t i = n.pos;
    n.pos = kNotQueued;
    const std::size_t last = heap_.size() - 1;
    if (i != last) {
      heap_[i] = heap_[last];
      node(heap_[i].vertex).pos = static_cast<std::uint32_t>(i);
      heap_.pop_back();
      if (i > 0 && before(heap_[i].key, heap_[(i - 1) / 2].key)) {
        sift_up(i);
      } else {
        sift_down(i);
      }
    } else {
      heap_.pop_back();
    }
  }
  /// Empties the queue; the g and rhs values stay.
  void clear_queue() {
    for (const Entry& e : heap_)
      node(e.vertex).pos = kNotQueued;
    heap_.clear();
  }

  /// This state moved to a new numbering of n vertices: every touched vertex v becomes map(v)
  /// when keep(v), with its values, key and heap position; the others are dropped (a dropped
  /// vertex must not be queued).
  template <class Keep, class Map>
  [[nodiscard]] SearchState relabelled(std::size_t n, Keep&& keep, Map&& map) const {
    SearchState out;
    out.reset(n);
    out.larger_k2_first_ = larger_k2_first_;
    for_each_allocated([&](std::uint32_t v, const Node& node) {
      if (!node.untouched() && keep(v))
        out.at(map(v)) = node;
    });
    out.heap_ = heap_;
    for (Entry& e : out.heap_)
      e.vertex = map(e.vertex);
    out.memory_limit_ = memory_limit_;
    return out;
  }

 private:
  struct Entry {
    Key key;
    std::uint32_t vertex;
  };
  static inline const Node kUntouched{};

  /// A vertex known to have a page.
  Node& node(std::uint32_t v) { return table_[v >> kPageBits][v & (kPageSize - 1)]; }

  Node* new_page(std::uint32_t t) {
    if (chunk_ < chunks_.size() && used_in_chunk_ == chunks_[chunk_].pages) {
      ++chunk_;
      used_in_chunk_ = 0;
    }
    if (chunk_ == chunks_.size()) {
      const std::uint32_t pages =
          std::min(kMaxChunkPages, kFirstChunkPages << std::min<std::size_t>(chunks_.size(), 8));
      const std::size_t bytes = std::size_t{pages} * kPageSize * sizeof(Node);
      if (memory_limit_ != 0 && memory_bytes() + bytes > memory_limit_)
        throw std::bad_alloc();
      chunks_.push_back(Chunk{std::make_unique<Node[]>(std::size_t{pages} * kPageSize), pages});
      chunk_bytes_ += bytes;
    }
    Node* page = chunks_[chunk_].nodes.get() + std::size_t{used_in_chunk_} * kPageSize;
    ++used_in_chunk_;
    for (std::uint32_t i = 0; i < kPageSize; ++i)
      page[i] = Node{};
    used_.push_back(t);
    ++pages_in_use_;
    return page;
  }

  void copy_from(const SearchState& other) {
    reset(other.table_.size() << kPageBits);
    larger_k2_first_ = other.larger_k2_first_;
    for (const std::uint32_t t : other.used_) {
      Node* page = new_page(t);
      table_[t] = page;
      const Node* from = other.table_[t];
      for (std::uint32_t i = 0; i < kPageSize; ++i)
        page[i] = from[i];
    }
    heap_ = other.heap_;
    memory_limit_ = other.memory_limit_;
  }

  void place(std::size_t i, const Entry& e) {
    heap_[i] = e;
    node(e.vertex).pos = static_cast<std::uint32_t>(i);
  }
  void sift_up(std::size_t i) {
    const Entry e = heap_[i];
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (!before(e.key, heap_[parent].key))
        break;
      place(i, heap_[parent]);
      i = parent;
    }
    place(i, e);
  }
  void sift_down(std::size_t i) {
    const Entry e = heap_[i];
    const std::size_t n = heap_.size();
    while (true) {
      std::size_t child = 2 * i + 1;
      if (child >= n)
        break;
      if (child + 1 < n && before(heap_[child + 1].key, heap_[child].key))
        ++child;
      if (!before(heap_[child].key, e.key))
        break;
      place(i, heap_[child]);
      i = child;
    }
    place(i, e);
  }

  std::vector<Node*> table_;         // one entry per page of vertices; nullptr: untouched
  std::vector<std::uint32_t> used_;  // table entries with a page, in allocation order
  struct Chunk {
    std::unique_ptr<Node[]> nodes;
    std::uint32_t pages = 0;
  };
  std::vector<Chunk> chunks_;
  std::size_t chunk_bytes_ = 0;
  std::size_t chunk_ = 0;            // the chunk new pages come from
  std::uint32_t used_in_chunk_ = 0;  // its pages in use
  std::size_t pages_in_use_ = 0;
  std::vector<Entry> heap_;
  bool larger_k2_first_ = false;
  std::size_t memory_limit_ = 0;
};

}  // namespace dsp::detail
