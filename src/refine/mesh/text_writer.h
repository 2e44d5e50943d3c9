#pragma once
// Numbers as text for the ASCII mesh formats, in the shortest form that reads back to the same
// value (std::to_chars). An ostream with precision 17 took 1.5 s for a 207k-vertex PLY with its
// arrays, and printed floats with 17 digits that only 9 of carry.
#include <charconv>
#include <ostream>
#include <string>
#include <type_traits>

namespace refine {

class TextWriter {
 public:
  explicit TextWriter(std::ostream& out) : out_(out) { buffer_.reserve(kFlushAt + kRoom); }
  ~TextWriter() { flush(); }  // a failed write shows in the stream's state
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;

  template <typename Number, typename = std::enable_if_t<std::is_arithmetic_v<Number>>>
  TextWriter& operator<<(Number v) {
    char digits[kRoom];
    const auto end = std::to_chars(digits, digits + kRoom, v).ptr;
    buffer_.append(digits, end);
    return maybe_flush();
  }
  TextWriter& operator<<(char c) {
    buffer_.push_back(c);
    return maybe_flush();
  }
  TextWriter& operator<<(const char* s) {
    buffer_.append(s);
    return maybe_flush();
  }
  TextWriter& operator<<(const std::string& s) {
    buffer_.append(s);
    return maybe_flush();
  }

  // Writes what is buffered; call it before writing to the stream directly.
  void flush() {
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kFlushAt = 1 << 20;
  static constexpr int kRoom = 64;  // longer than any double, float or integer's text

  TextWriter& maybe_flush() {
    if (buffer_.size() >= kFlushAt) flush();
    return *this;
  }

  std::ostream& out_;
  std::string buffer_;
};

}  // namespace refine
