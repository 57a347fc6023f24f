// A thread's object reused from call to call (buffers, a run model), with a
// fresh one for a call nested in another call on the same thread.
#pragma once

#include <optional>

namespace sprung {

/// The object a thread keeps for its calls, and whether a call uses it.
template <class T>
struct ReusedSlot {
  T value{};
  bool busy = false;
};

/// A call's use of a thread's slot: the slot itself when free, else (a call
/// started on the same thread while one is in use, as a nested TBB task
/// could) an object of this lease's own. Marks the slot busy for the lease's
/// lifetime. What the slot held before never matters to its users: each
/// writes what it reads (their tests check that results do not depend on it).
template <class T>
class ReusedSlotLease {
 public:
  explicit ReusedSlotLease(ReusedSlot<T>& slot) : slot_(slot.busy ? own_.emplace() : slot) { slot_.busy = true; }
  ~ReusedSlotLease() { slot_.busy = false; }
  ReusedSlotLease(const ReusedSlotLease&) = delete;
  ReusedSlotLease& operator=(const ReusedSlotLease&) = delete;
  T& operator*() { return slot_.value; }
  T* operator->() { return &slot_.value; }

 private:
  std::optional<ReusedSlot<T>> own_;  // declared first: built before slot_ may refer to it
  ReusedSlot<T>& slot_;
};

}  // namespace sprung
