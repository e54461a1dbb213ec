// D* Lite's priority queue U: a binary min-heap of vertices keyed by (k1, k2), with the heap
// position of every vertex kept in a dense array so that update and remove are O(log n).
//
// Order: k1 first; ties in k1 go to the smaller k2 (D* Lite's order), or, in the fresh-search
// order, to the larger k2. See Planner::Impl::initialise() for why the second is safe before the
// first cost change and much faster on grids, whose octile heuristic leaves vast plateaus of
// equal k1.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace dsp::detail {

struct Key {
  double k1 = std::numeric_limits<double>::infinity();
  double k2 = std::numeric_limits<double>::infinity();

  friend bool operator<(const Key& a, const Key& b) {
    return a.k1 < b.k1 || (a.k1 == b.k1 && a.k2 < b.k2);
  }
};

/// Position markers stored in the per-vertex position array.
inline constexpr std::uint32_t kNeverQueued = 0xFFFFFFFFu;  ///< untouched since the last reset
inline constexpr std::uint32_t kNotQueued = 0xFFFFFFFEu;    ///< touched, not in the queue now

class KeyQueue {
 public:
  /// a comes before b in the queue's order.
  [[nodiscard]] bool before(const Key& a, const Key& b) const {
    if (a.k1 != b.k1)
      return a.k1 < b.k1;
    return larger_k2_first_ ? a.k2 > b.k2 : a.k2 < b.k2;
  }
  [[nodiscard]] bool larger_k2_first() const { return larger_k2_first_; }
  /// Switches the order of k1 ties (see above) and restores the heap in O(size).
  void set_larger_k2_first(bool on) {
    if (on == larger_k2_first_)
      return;
    larger_k2_first_ = on;
    for (std::size_t i = heap_.size() / 2; i-- > 0;)
      sift_down(i);
  }

  /// Makes room for vertices 0..n-1, all kNeverQueued, and empties the queue.
  void reset(std::size_t n) {
    heap_.clear();
    pos_.assign(n, kNeverQueued);
  }
  /// Heap position of v, or kNeverQueued / kNotQueued.
  [[nodiscard]] std::uint32_t position(std::uint32_t v) const { return pos_[v]; }
  /// Marks a vertex that is not in the queue (e.g. back to kNeverQueued after a reset).
  void set_position_marker(std::uint32_t v, std::uint32_t marker) { pos_[v] = marker; }
  [[nodiscard]] std::size_t memory_bytes() const {
    return heap_.capacity() * sizeof(Entry) + pos_.capacity() * sizeof(std::uint32_t);
  }
  [[nodiscard]] bool empty() const { return heap_.empty(); }
  [[nodiscard]] std::size_t size() const { return heap_.size(); }
  [[nodiscard]] Key top_key() const { return heap_.empty() ? Key{} : heap_.front().key; }
  [[nodiscard]] std::uint32_t top() const { return heap_.front().vertex; }
  [[nodiscard]] bool contains(std::uint32_t v) const { return pos_[v] < kNotQueued; }

  void insert(std::uint32_t v, const Key& k) {
    heap_.push_back(Entry{k, v});
    pos_[v] = static_cast<std::uint32_t>(heap_.size() - 1);
    sift_up(heap_.size() - 1);
  }
  /// Precondition: contains(v).
  void update(std::uint32_t v, const Key& k) {
    const std::size_t i = pos_[v];
    const Key old = heap_[i].key;
    heap_[i].key = k;
    if (before(k, old)) {
      sift_up(i);
    } else {
      sift_down(i);
    }
  }
  /// Precondition: contains(v).
  void remove(std::uint32_t v) {
    const std::size_t i = pos_[v];
    pos_[v] = kNotQueued;
    const std::size_t last = heap_.size() - 1;
    if (i != last) {
      heap_[i] = heap_[last];
      pos_[heap_[i].vertex] = static_cast<std::uint32_t>(i);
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
  /// Moves the queue to a new vertex numbering of n vertices: every queued vertex v becomes
  /// map(v), with its key and heap position kept; all other vertices become kNeverQueued.
  template <class Map>
  void relabel(std::size_t n, Map&& map) {
    pos_.assign(n, kNeverQueued);
    for (std::size_t i = 0; i < heap_.size(); ++i) {
      heap_[i].vertex = map(heap_[i].vertex);
      pos_[heap_[i].vertex] = static_cast<std::uint32_t>(i);
    }
  }
  /// Empties the queue; vertices that were queued become kNotQueued.
  void clear() {
    for (const Entry& e : heap_)
      pos_[e.vertex] = kNotQueued;
    heap_.clear();
  }

 private:
  struct Entry {
    Key key;
    std::uint32_t vertex;
  };

  void place(std::size_t i, const Entry& e) {
    heap_[i] = e;
    pos_[e.vertex] = static_cast<std::uint32_t>(i);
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

  std::vector<Entry> heap_;
  std::vector<std::uint32_t> pos_;
  bool larger_k2_first_ = false;
};

}  // namespace dsp::detail
