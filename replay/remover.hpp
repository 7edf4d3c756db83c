// Removers decide which item a full table evicts to make room.
#pragma once

#include "replay/key_queue.hpp"

namespace ddsrl::replay {

// Evicts the oldest item. Not thread-safe: the Table serializes access.
class FifoRemover {
 public:
  void insert(Key key) { queue_.push(key); }
  void erase(Key key) { queue_.erase(key); }
  // The key to evict; requires at least one item.
  Key victim() { return queue_.oldest(); }

 private:
  KeyQueue queue_;
};

}  // namespace ddsrl::replay
