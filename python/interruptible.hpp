// Interruptible calls of keel's Python module (python/bind_studies.cpp, bind_solve.cpp): the
// library computes without the GIL and stops on Ctrl-C (base/interrupt.hpp), and a Python error
// raised in a callback is raised again when the call returns.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <pybind11/pybind11.h>

#include "base/interrupt.hpp"

namespace keel::python {

namespace py = pybind11;

// One interruptible call (run_interruptible): the flag the computation polls and the Python
// exception that stopped it (a KeyboardInterrupt from Ctrl-C, one raised in a callback, or a
// ValueError for a callback's malformed value), raised again when the call returns.
class Interruption {
 public:
  std::atomic<bool>& flag() { return flag_; }
  // With the GIL: keeps the current Python error (clearing it) and raises the flag.
  void keep_python_error() {
    if (!error_) error_.emplace();  // py::error_already_set fetches and clears the error
    PyErr_Clear();
    flag_.store(true);
  }
  // With the GIL: a ValueError with `message`, kept as above.
  void keep_value_error(const std::string& message) {
    PyErr_SetString(PyExc_ValueError, message.c_str());
    keep_python_error();
  }
  bool has_error() const { return error_.has_value(); }
  // With the GIL: raises the kept error (as a C++ exception pybind11 turns back into it).
  [[noreturn]] void raise() {
    py::error_already_set e = std::move(*error_);
    error_.reset();
    throw e;
  }

 private:
  std::atomic<bool> flag_{false};
  std::optional<py::error_already_set> error_;
};

// f() without the GIL, stoppable. On Python's main thread f runs in a helper thread (with this
// call's interrupt flag, base/interrupt.hpp) while this thread checks for signals every 20 ms
// (PyErr_CheckSignals, which runs Python's handlers: Ctrl-C's KeyboardInterrupt); a signal's
// exception raises the flag, the library stops at its next evaluation, and the exception is
// raised here. On another thread (where Python runs no signal handlers) f runs in place, still
// stoppable by `stop` (a callback's error). Either way an error kept in `stop` is raised when f
// returns, whatever f returned.
template <class F>
auto run_interruptible(Interruption& stop, F&& f) {
  using R = decltype(f());
  std::optional<R> result;
  std::exception_ptr failure;
  auto body = [&] {
    const InterruptScope scope(&stop.flag());
    try {
      result.emplace(f());
    } catch (...) {
      failure = std::current_exception();
    }
  };
  const bool main_thread =
      PyThread_get_thread_ident() ==
      py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
  {
    py::gil_scoped_release release;
    if (!main_thread) {
      body();
    } else {
      std::mutex m;
      std::condition_variable cv;
      bool done = false;
      std::thread worker([&] {
        {
          // A Python thread state for the helper thread, kept for the whole call: the callbacks
          // of a Python-defined problem take the GIL with it (otherwise each would create and
          // delete one: 25 us instead of 1-2 us a callback).
          const py::gil_scoped_acquire thread_state;
          const py::gil_scoped_release run_without_gil;
          body();
        }
        const std::lock_guard<std::mutex> lock(m);
        done = true;
        cv.notify_all();
      });
      std::unique_lock<std::mutex> lock(m);
      while (!cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) {
        lock.unlock();
        {
          py::gil_scoped_acquire gil;
          if (!stop.flag().load() && PyErr_CheckSignals() != 0) stop.keep_python_error();
        }
        lock.lock();
      }
      lock.unlock();
      worker.join();
    }
  }
  if (stop.has_error()) stop.raise();
  if (failure) std::rethrow_exception(failure);
  return std::move(*result);
}

// f() with the GIL released (it must not touch Python objects): the long computations.
template <class F>
auto without_gil(F&& f) {
  py::gil_scoped_release release;
  return f();
}

}  // namespace keel::python
