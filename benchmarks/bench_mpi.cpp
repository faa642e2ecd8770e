#include "benchmarks/bench_mpi.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <functional>
#include <initializer_list>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#if KEEL_WITH_MPI
#include <mpi.h>
#endif

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "base/hash.hpp"

namespace keel::bench {
namespace {

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : nullptr;
}

// The launcher's size and rank of this process (1 and 0 without a launcher).
[[maybe_unused]] int launcher_value(std::initializer_list<const char*> names, int fallback) {
  for (const char* n : names) {
    if (const char* v = env(n)) return std::atoi(v);
  }
  return fallback;
}
[[maybe_unused]] int launcher_size() {
  return launcher_value({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}, 1);
}
[[maybe_unused]] int launcher_rank() {
  return launcher_value({"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"}, 0);
}
bool launched() {
  return env("OMPI_COMM_WORLD_SIZE") || env("PMI_SIZE") || env("PMIX_RANK");
}

#if KEEL_WITH_MPI
using nlohmann::json;

constexpr auto kPoll = std::chrono::milliseconds(1);

// Waits for a request without keeping a core busy (a blocking MPI call spins): test, sleep 1 ms.
void wait_polling(MPI_Request* request) {
  for (;;) {
    int flag = 0;
    MPI_Test(request, &flag, MPI_STATUS_IGNORE);
    if (flag) return;
    std::this_thread::sleep_for(kPoll);
  }
}

// 64-bit FNV-1a of the keys, each followed by a 0 byte.
std::uint64_t keys_hash(const std::vector<std::string>& keys) {
  std::uint64_t h = kFnv1aOffset;
  for (const std::string& k : keys) h = fnv1a(k.c_str(), k.size() + 1, h);  // with its 0 byte
  return h;
}

void send_text(const std::string& text, int dest, int tag) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

// Messages, on tag 1 + (thread index on its rank): a helper thread sends {} (ready),
// {"i": entry, "record": {...}} or {"i": entry, "error": "..."}, with "stop": true once its
// rank was interrupted; rank 0 answers each with one long long, the next entry or -1 (no more:
// the thread ends). After every helper thread ended, rank 0 broadcasts {interrupted, done}.
bool distribute(int rank, int size, int provided, const std::vector<std::string>& keys,
                const std::vector<std::size_t>& todo, int jobs,
                const std::function<json(std::size_t)>& solve,
                const std::function<void(std::size_t, json)>& store,
                const std::function<bool()>& stopped) {
  const int needed = jobs > 1 ? MPI_THREAD_MULTIPLE : MPI_THREAD_SERIALIZED;
  if (provided < needed) {
    throw InvalidArgument("bench: --jobs " + std::to_string(jobs) +
                          " under MPI needs an MPI library with MPI_THREAD_" +
                          (jobs > 1 ? "MULTIPLE" : "SERIALIZED") + " (use --jobs 1)");
  }
  std::uint64_t mine[3] = {keys_hash(keys), keys.size(), static_cast<std::uint64_t>(jobs)};
  std::uint64_t root[3] = {mine[0], mine[1], mine[2]};
  MPI_Bcast(root, 3, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  if (root[0] != mine[0] || root[1] != mine[1]) {
    throw std::runtime_error("bench: this rank built " + std::to_string(keys.size()) +
                             " entries, rank 0 built " + std::to_string(root[1]) +
                             (root[1] == mine[1] ? " other ones" : "") +
                             " (different builds or input files?)");
  }

  if (rank != 0) {
    auto helper = [&](int tag) {
      json message = json::object();
      for (;;) {
        if (stopped()) message["stop"] = true;
        send_text(message.dump(), 0, tag);
        long long i = -1;
        MPI_Request request;
        MPI_Irecv(&i, 1, MPI_LONG_LONG, 0, tag, MPI_COMM_WORLD, &request);
        wait_polling(&request);
        if (i < 0) return;
        try {
          message = {{"i", i}, {"record", solve(static_cast<std::size_t>(i))}};
        } catch (const std::exception& e) {
          message = {{"i", i}, {"error", e.what()}};
        } catch (...) {
          message = {{"i", i}, {"error", "unknown exception"}};
        }
      }
    };
    std::vector<std::thread> threads;
    for (int t = 0; t < static_cast<int>(root[2]); ++t) threads.emplace_back(helper, 1 + t);
    for (std::thread& t : threads) t.join();
    long long outcome[2] = {0, 0};
    MPI_Bcast(outcome, 2, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    if (outcome[0] != 0) {
      throw BenchInterrupted(static_cast<std::size_t>(outcome[1]), keys.size());
    }
    return false;
  }

  // Rank 0: deal todo from its end (the costliest-looking entries first), to the local threads
  // and, from this thread, to the helper threads of the other ranks.
  std::mutex mutex;
  std::size_t left = todo.size(), stored = 0;
  std::string failure;
  bool remote_stop = false;
  auto take = [&]() -> long long {  // under mutex
    if (!failure.empty() || remote_stop || stopped() || left == 0) return -1;
    return static_cast<long long>(todo[--left]);
  };
  auto keep = [&](std::size_t i, json record) {
    store(i, std::move(record));
    std::lock_guard<std::mutex> lock(mutex);
    ++stored;
  };
  auto fail = [&](const std::string& what) {
    std::lock_guard<std::mutex> lock(mutex);
    if (failure.empty()) failure = what;
  };
  auto worker = [&] {
    for (;;) {
      long long i;
      {
        std::lock_guard<std::mutex> lock(mutex);
        i = take();
      }
      if (i < 0) return;
      json record;
      try {
        record = solve(static_cast<std::size_t>(i));
      } catch (const std::exception& e) {
        fail("rank 0: " + std::string(e.what()));
        return;
      } catch (...) {
        fail("rank 0: unknown exception");
        return;
      }
      keep(static_cast<std::size_t>(i), std::move(record));
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(1, todo.size())));
       ++t) {
    threads.emplace_back(worker);
  }
  const long long helpers = static_cast<long long>(size - 1) * jobs;
  long long ended = 0;
  std::string buffer;
  while (ended < helpers) {
    MPI_Status status;
    int flag = 0;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      std::this_thread::sleep_for(kPoll);
      continue;
    }
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    buffer.resize(static_cast<std::size_t>(count));
    MPI_Recv(buffer.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    const std::string from = "rank " + std::to_string(status.MPI_SOURCE) + ": ";
    json message = json::parse(buffer, nullptr, false);
    if (message.is_discarded() || !message.is_object()) {
      fail(from + "unreadable message");
    } else {
      const long long i = message.value("i", -1LL);
      if (message.contains("record") && i >= 0 && static_cast<std::size_t>(i) < keys.size()) {
        keep(static_cast<std::size_t>(i), std::move(message["record"]));
      } else if (message.contains("record")) {
        fail(from + "record for entry " + std::to_string(i) + " out of range");
      }
      if (message.contains("error")) fail(from + message["error"].get<std::string>());
      if (message.value("stop", false)) {
        std::lock_guard<std::mutex> lock(mutex);
        remote_stop = true;
      }
    }
    long long next;
    {
      std::lock_guard<std::mutex> lock(mutex);
      next = take();
    }
    if (next < 0) ++ended;
    MPI_Send(&next, 1, MPI_LONG_LONG, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD);
  }
  for (std::thread& t : threads) t.join();
  // On a failure fail() aborts every rank (the others wait in this broadcast).
  if (!failure.empty()) throw std::runtime_error("bench: " + failure);
  long long outcome[2] = {stored < todo.size() ? 1 : 0,
                          static_cast<long long>(keys.size() - todo.size() + stored)};
  MPI_Bcast(outcome, 2, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  return true;
}
#endif

}  // namespace

BenchMpi::BenchMpi([[maybe_unused]] int* argc, [[maybe_unused]] char*** argv) {
  if (!launched()) return;
#if KEEL_WITH_MPI
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_MULTIPLE, &provided);
  initialized_ = true;
  provided_ = provided;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // The launcher's own numbering must agree: a stub MPI bound before libmpi (the sequential MUMPS
  // that Ipopt links carries one whose MPI_Comm_rank always says 0) would make every process
  // rank 0, each waiting for the others forever.
  if (launcher_size() > 1 && (size_ != launcher_size() || rank_ != launcher_rank())) {
    startup_error_ = "keel: MPI reports rank " + std::to_string(rank_) + " of " +
                     std::to_string(size_) + " where the launcher started rank " +
                     std::to_string(launcher_rank()) + " of " + std::to_string(launcher_size()) +
                     " (MPI symbols bound to another library than libmpi; see cli/CMakeLists.txt)";
  }
#else
  rank_ = launcher_rank();
  launched_without_mpi_ = launcher_size() > 1;
#endif
}

BenchMpi::~BenchMpi() {
#if KEEL_WITH_MPI
  int finalized = 0;
  if (initialized_ && MPI_Finalized(&finalized) == MPI_SUCCESS && !finalized) MPI_Finalize();
#endif
}

BenchDistributor BenchMpi::distributor() const {
#if KEEL_WITH_MPI
  if (size_ > 1) {
    return [rank = rank_, size = size_, provided = provided_](
               const std::vector<std::string>& keys, const std::vector<std::size_t>& todo, int jobs,
               const std::function<nlohmann::json(std::size_t)>& solve,
               const std::function<void(std::size_t, nlohmann::json)>& store,
               const std::function<bool()>& stopped) {
      return distribute(rank, size, provided, keys, todo, jobs, solve, store, stopped);
    };
  }
#endif
  return {};
}

int BenchMpi::fail(const std::string& line, int code) const {
  if (size_ <= 1) {
    if (rank_ == 0 && !line.empty()) std::cerr << line << std::endl;  // rank: see the constructor
    return code;
  }
#if KEEL_WITH_MPI
  if (rank_ != 0) {
    std::this_thread::sleep_for(std::chrono::seconds(3));
    const std::string keel = "keel: ";
    const bool prefixed = line.rfind(keel, 0) == 0;
    std::cerr << keel << "rank " << rank_ << ": " << (prefixed ? line.substr(keel.size()) : line)
              << std::endl;
  } else if (!line.empty()) {
    std::cerr << line << std::endl;
  }
  MPI_Abort(MPI_COMM_WORLD, code);
#endif
  return code;
}

}  // namespace keel::bench
