#include "problems/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

namespace keel {

namespace {

std::string input_file_what(const std::string& field, const std::string& path,
                            const std::string& reason) {
  return (field.empty() ? "" : field + ": ") + path + ": " + reason;
}

// Closes the descriptor on every path out of read_input_file.
struct Descriptor {
  int fd = -1;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

std::string type_reason(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory, not a regular file";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe), not a regular file";
  if (S_ISCHR(mode)) return "a character device, not a regular file";
  if (S_ISBLK(mode)) return "a block device, not a regular file";
  if (S_ISSOCK(mode)) return "a socket, not a regular file";
  return "not a regular file";
}

}  // namespace

InputFileError::InputFileError(const std::string& field, std::string path, std::string reason)
    : InvalidArgument(input_file_what(field, path, reason)),
      path_(std::move(path)),
      reason_(std::move(reason)) {}

std::string byte_count_text(std::uintmax_t bytes) {
  if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) {
    return std::to_string(bytes >> 20) + " MiB";
  }
  if (bytes >= (1u << 10) && bytes % (1u << 10) == 0) {
    return std::to_string(bytes >> 10) + " KiB";
  }
  return std::to_string(bytes) + (bytes == 1 ? " byte" : " bytes");
}

std::string read_input_file(const std::string& path, std::uintmax_t max_bytes,
                            const std::string& field, const std::string& what) {
  auto fail = [&](const std::string& reason) -> InputFileError {
    return InputFileError(field, path, reason);
  };
  if (path.empty()) throw fail("empty path");
  Descriptor d;
  // O_NONBLOCK: opening a FIFO that no process writes returns at once instead of waiting;
  // O_NOCTTY: a terminal named as input does not become the controlling one.
  d.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (d.fd < 0) {
    const int e = errno;
    if (e == ENOENT) throw fail("no such file");
    throw fail(std::strerror(e));  // "Too many levels of symbolic links", "Permission denied"
  }
  struct stat st {};
  if (::fstat(d.fd, &st) != 0) throw fail(std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw fail(type_reason(st.st_mode));
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  const std::string cap =
      std::to_string(max_bytes) + " (" + byte_count_text(max_bytes) + ") " + what + " may have";
  if (size > max_bytes) {
    throw fail("a file of " + std::to_string(size) + " bytes, more than the " + cap);
  }
  const int flags = ::fcntl(d.fd, F_GETFL);
  if (flags >= 0) ::fcntl(d.fd, F_SETFL, flags & ~O_NONBLOCK);
  // Read what is there, up to one byte over the cap: a file that grew since fstat, or one whose
  // size is not known in advance (st_size 0 under /proc), is refused once it passes the cap.
  std::string text;
  text.resize(static_cast<std::size_t>(size > 0 ? size + 1 : 4096));
  std::size_t have = 0;
  for (;;) {
    if (have == text.size()) {
      if (text.size() > max_bytes) break;
      text.resize(std::min<std::uintmax_t>(2 * text.size(), max_bytes + 1));
    }
    const ssize_t n = ::read(d.fd, text.data() + have, text.size() - have);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw fail(std::string("read error: ") + std::strerror(errno));
    }
    if (n == 0) break;
    have += static_cast<std::size_t>(n);
  }
  if (have > max_bytes) {
    throw fail("more than the " + cap +
               " (the file grew while it was read, or its size is not known in advance)");
  }
  text.resize(have);
  return text;
}

}  // namespace keel
