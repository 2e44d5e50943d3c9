#include "refine/mesh/vtk_xml_payload.h"

#include <zlib.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "refine/core/errors.h"
#include "refine/core/inflate_stream.h"

namespace refine::vtk_xml {
namespace {

constexpr std::uint64_t kMaxInflation = 1100;
constexpr std::uint64_t kInflateStretch = 1 << 20;

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// The bytes of a payload in order. Base64 is decoded a quantum at a time, a padded quantum
// ending one encoded run and the next run following it: vtkXMLWriter encodes a compressed
// array's header and its blocks as separate runs, an uncompressed one's as one.
class ByteStream {
 public:
  ByteStream(const std::string& path, const std::string& what, const Payload& p)
      : path_(path), what_(what), p_(p) {}

  // At most how many bytes are left (base64: three per four characters).
  std::size_t bound() const {
    const std::size_t left = p_.data.size() - pos_;
    return (p_.base64 ? left / 4 * 3 + 3 : left) + (pending_ - taken_);
  }

  void read(std::size_t n, char* out) {
    if (!p_.base64) {
      if (n > p_.data.size() - pos_) fail("ends before its data does (truncated?)");
      std::copy_n(p_.data.data() + pos_, n, out);
      pos_ += n;
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (taken_ == pending_) next_quantum();
      out[i] = static_cast<char>(quantum_[taken_++]);
    }
  }

  std::uint64_t word(const Encoding& e) {
    unsigned char b[8] = {};
    read(static_cast<std::size_t>(e.header_bytes), reinterpret_cast<char*>(b));
    std::uint64_t v = 0;
    for (int i = 0; i < e.header_bytes; ++i) {
      const int k = e.big_endian ? i : e.header_bytes - 1 - i;
      v = (v << 8) | b[k];
    }
    return v;
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw InvalidInput(path_ + ": " + what_ + ": " + why);
  }

 private:
  void next_quantum() {
    int values[4], got = 0, padding = 0;
    while (got < 4) {
      if (pos_ >= p_.data.size()) fail("its base64 data ends before its data does (truncated?)");
      const char c = p_.data[pos_++];
      if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
      if (c == '=' && got >= 2) {
        values[got++] = 0;
        ++padding;
        continue;
      }
      const int v = base64_value(c);
      if (v < 0 || padding > 0)
        fail(std::string("'") + c + "' where base64 data was expected (corrupt?)");
      values[got++] = v;
    }
    const unsigned bits =
        static_cast<unsigned>(values[0] << 18 | values[1] << 12 | values[2] << 6 | values[3]);
    quantum_[0] = static_cast<unsigned char>(bits >> 16);
    quantum_[1] = static_cast<unsigned char>(bits >> 8);
    quantum_[2] = static_cast<unsigned char>(bits);
    pending_ = 3 - padding;
    taken_ = 0;
  }

  const std::string& path_;
  const std::string& what_;
  Payload p_;
  std::size_t pos_ = 0;
  unsigned char quantum_[3] = {};
  int pending_ = 0, taken_ = 0;
};

// Appends the inflation of `packed` to `out` if it is a zlib stream of exactly `want` bytes.
bool inflate_block(std::string& packed, std::uint64_t want, std::string& out) {
  if (packed.size() > std::numeric_limits<uInt>::max()) return false;
  InflateStream z(MAX_WBITS);
  if (!z.ok) return false;
  z.next_in = reinterpret_cast<Bytef*>(packed.data());
  z.avail_in = static_cast<uInt>(packed.size());
  const std::size_t start = out.size();
  int rc = Z_OK;
  while (rc == Z_OK) {
    const std::size_t at = out.size();
    // Past `want`, one byte more: a stream that holds it is too long.
    const std::size_t stretch = static_cast<std::size_t>(std::max<std::uint64_t>(
        1, std::min<std::uint64_t>(kInflateStretch,
                                   want - std::min<std::uint64_t>(want, at - start))));
    out.resize(at + stretch);
    z.next_out = reinterpret_cast<Bytef*>(out.data() + at);
    z.avail_out = static_cast<uInt>(stretch);
    rc = inflate(&z, Z_NO_FLUSH);
    out.resize(at + stretch - z.avail_out);
    if (out.size() - start > want) break;
  }
  return rc == Z_STREAM_END && out.size() - start == want;
}

}  // namespace

std::string payload_bytes(const std::string& path, const std::string& what, const Payload& payload,
                          const Encoding& encoding, std::size_t expected, std::size_t max_bytes) {
  ByteStream in(path, what, payload);
  auto check_total = [&](std::uint64_t total) {
    if (expected > 0 && total != expected)
      in.fail("its header claims " + std::to_string(total) + " bytes, its counts give " +
              std::to_string(expected));
    if (expected == 0 && total > max_bytes)
      in.fail("its header claims " + std::to_string(total) + " bytes, more than the " +
              std::to_string(max_bytes) + " such an array may have");
  };
  std::string out;
  if (!encoding.compressed) {
    const std::uint64_t n = in.word(encoding);
    check_total(n);
    if (n > in.bound()) in.fail("its header claims more bytes than the file holds (truncated?)");
    out.resize(static_cast<std::size_t>(n));
    in.read(out.size(), out.data());
    return out;
  }
  const std::uint64_t blocks = in.word(encoding), block = in.word(encoding),
                      last = in.word(encoding);
  if (blocks > in.bound() / static_cast<std::uint64_t>(encoding.header_bytes))
    in.fail("its header claims more blocks than the file holds (truncated?)");
  if (blocks > 0 && (block == 0 || last > block))
    in.fail("its compression header is inconsistent (block size " + std::to_string(block) +
            ", last block " + std::to_string(last) + ")");
  // Each block is at most `block` bytes: the total is checked before it can overflow.
  if (blocks > 0 && block > std::numeric_limits<std::uint64_t>::max() / blocks)
    in.fail("its compression header claims more bytes than any file holds");
  const std::uint64_t total = blocks == 0 ? 0 : (blocks - 1) * block + (last > 0 ? last : block);
  check_total(total);
  std::vector<std::uint64_t> sizes(static_cast<std::size_t>(blocks));
  std::uint64_t compressed_total = 0;
  for (auto& s : sizes) {
    s = in.word(encoding);
    if (s > in.bound() - std::min<std::uint64_t>(compressed_total, in.bound()))
      in.fail("its compressed blocks claim more bytes than the file holds (truncated?)");
    compressed_total += s;
  }
  // zlib inflates a byte to at most ~1032: a header claiming more is refused at once.
  if (total > kMaxInflation * compressed_total + kMaxInflation)
    in.fail("its header claims " + std::to_string(total) + " bytes from " +
            std::to_string(compressed_total) + " compressed, more than zlib can inflate them to");
  // Inflated a stretch at a time, so that the array grows only by what the data holds: a
  // block of junk claiming a gigabyte fails after its first stretch.
  std::string packed;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    const std::uint64_t want = b + 1 == sizes.size() && last > 0 ? last : block;
    const std::string which =
        "zlib block " + std::to_string(b + 1) + " of " + std::to_string(sizes.size());
    if (want > kMaxInflation * sizes[b] + kMaxInflation)
      in.fail(which + " claims more bytes than zlib can inflate its data to");
    packed.resize(static_cast<std::size_t>(sizes[b]));
    in.read(packed.size(), packed.data());
    if (!inflate_block(packed, want, out))
      in.fail(which + " does not inflate to its " + std::to_string(want) + " bytes (corrupt?)");
  }
  return out;
}

}  // namespace refine::vtk_xml
