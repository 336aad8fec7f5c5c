// Cooperative stop of long core loops (Ctrl-C).  The core knows nothing of Python: the binding
// gives a check function (run Python's signal handlers) to a StopToken installed on the calling
// thread; long loops call interruption_point(), which on that thread runs the check at most
// every `interval` seconds, and on every thread throws Interrupted once a stop was requested.
#pragma once
#include <atomic>
#include <chrono>
#include <exception>

namespace ebcage {

// Thrown out of a core call that was asked to stop; the binding turns it into the Python
// exception that the check raised (KeyboardInterrupt).
struct Interrupted : std::exception {
  const char *what() const noexcept override { return "interrupted"; }
};

class StopToken {
 public:
  using Check = bool (*)();  // true: stop now
  StopToken(Check check, double interval_seconds)
      : check_(check),
        interval_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(interval_seconds))),
        next_(Clock::now() + interval_) {}

  bool stopped() const { return stop_.load(std::memory_order_relaxed); }
  // On the owning thread only: runs the check when it is due; never throws.
  void check_if_due() {
    if (!check_ || stopped()) return;
    const Clock::time_point now = Clock::now();
    if (now < next_) return;
    next_ = now + interval_;
    if (check_()) stop_.store(true, std::memory_order_relaxed);
  }

 private:
  using Clock = std::chrono::steady_clock;
  Check check_;
  Clock::duration interval_;
  Clock::time_point next_;
  std::atomic<bool> stop_{false};
};

// The token seen by the current thread and whether this thread owns it (may run its check).
struct StopSlot {
  StopToken *token = nullptr;
  bool owner = false;
};
inline thread_local StopSlot current_stop;

// Installs a token on the current thread for the scope's lifetime.
class StopScope {
 public:
  StopScope(StopToken *token, bool owner) : saved_(current_stop) { current_stop = {token, owner}; }
  ~StopScope() { current_stop = saved_; }
  StopScope(const StopScope &) = delete;
  StopScope &operator=(const StopScope &) = delete;

 private:
  StopSlot saved_;
};

// Call every few thousand iterations of a long loop: throws Interrupted after a stop request.
inline void interruption_point() {
  StopToken *t = current_stop.token;
  if (!t) return;
  if (current_stop.owner) t->check_if_due();
  if (t->stopped()) throw Interrupted();
}

}  // namespace ebcage
