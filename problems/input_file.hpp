// Reading the files a user names (case files, `keel certify --realization`, the bench results
// cache): one function that refuses, before reading anything, what is not a regular file (a
// directory, a FIFO, a character or block device such as /dev/zero, a socket) and what is larger
// than the reader's cap, so that no input file can hang keel or fill its memory.
#pragma once

#include <cstdint>
#include <string>

#include "base/error.hpp"

namespace keel {

/// An input file that cannot be read. what() is one line, "<field>: <path>: <reason>" (without
/// "<field>: " when the reader gave no field name); reason() is the part after the path, e.g.
/// "a FIFO (named pipe), not a regular file".
class InputFileError : public InvalidArgument {
 public:
  InputFileError(const std::string& field, std::string path, std::string reason);

  const std::string& path() const { return path_; }      ///< the path as the user gave it
  const std::string& reason() const { return reason_; }  ///< what is wrong, one line

 private:
  std::string path_, reason_;
};

/// "256 MiB", "64 KiB", "1000 bytes": a byte count as the messages of read_input_file give it.
std::string byte_count_text(std::uintmax_t bytes);

/// The whole content of the regular file at `path` (symbolic links followed), as bytes.
/// The file is opened without blocking (a FIFO with no writer does not hang) and checked through
/// the open descriptor: anything but a regular file is refused by its type, and a file of more
/// than max_bytes bytes by its size, before anything is read; a file whose size the system does
/// not know in advance (/proc) is read up to max_bytes + 1 bytes and refused when it has more.
/// Throws InputFileError naming `field` (the option or key that gave the path, may be empty):
/// "no such file", "a directory, not a regular file", "a file of N bytes, more than the
/// max_bytes (X MiB) <what> may have", the system's reason for an open failure ("Too many levels
/// of symbolic links") or "read error: <reason>".
/// `what` names the kind of file in the size message ("a case file").
std::string read_input_file(const std::string& path, std::uintmax_t max_bytes,
                            const std::string& field, const std::string& what);

}  // namespace keel
