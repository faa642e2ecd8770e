// Interruption of long computations (keel's Python module stops a search, a bench run or a study
// on Ctrl-C with it): the caller installs a flag on the computing thread with an InterruptScope
// and raises the flag from elsewhere (a signal poll, another thread); the computation polls
// interrupted() between steps (every evaluation of a solve, every start of a search, every bench
// entry) and leaves by throwing keel::Interrupted. Without a scope nothing is ever interrupted
// (the keel command handles its signals itself).
#pragma once

#include <atomic>

namespace keel {

/// Thrown by throw_if_interrupted() and by Solver::solve when the thread's interrupt flag was
/// raised. Deliberately not a std::exception: the `catch (const std::exception&)` that turn a
/// failed step into a reported failure let it through to the caller that raised the flag.
struct Interrupted {};

namespace detail {
inline thread_local const std::atomic<bool>* interrupt_flag = nullptr;
}  // namespace detail

/// Makes `flag` (nullptr = none) the calling thread's interrupt flag for the scope's lifetime;
/// the previous one is restored at its end. Threads a computation starts for its own work take
/// the starting thread's flag (current_interrupt_flag()) into a scope of their own.
class InterruptScope {
 public:
  explicit InterruptScope(const std::atomic<bool>* flag) : previous_(detail::interrupt_flag) {
    detail::interrupt_flag = flag;
  }
  ~InterruptScope() { detail::interrupt_flag = previous_; }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  const std::atomic<bool>* previous_;
};

/// The calling thread's interrupt flag (nullptr when none is installed).
inline const std::atomic<bool>* current_interrupt_flag() {
  return detail::interrupt_flag;
}

/// True when the calling thread's interrupt flag is installed and raised (one relaxed load).
inline bool interrupted() {
  const std::atomic<bool>* f = detail::interrupt_flag;
  return f != nullptr && f->load(std::memory_order_relaxed);
}

/// Throws Interrupted when interrupted().
inline void throw_if_interrupted() {
  if (interrupted()) throw Interrupted{};
}

}  // namespace keel
