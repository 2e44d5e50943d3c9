#pragma once
// A zlib inflate stream that is ended however its scope is left: a sink that throws on a bad
// voxel, an output that fails to grow.
#include <zlib.h>

namespace refine {

struct InflateStream : z_stream {
  // `window_bits` as inflateInit2 takes them (MAX_WBITS: zlib; 15 + 32: zlib or gzip).
  explicit InflateStream(int window_bits) : z_stream{} {
    ok = inflateInit2(this, window_bits) == Z_OK;
  }
  ~InflateStream() {
    if (ok) inflateEnd(this);
  }
  InflateStream(const InflateStream&) = delete;
  InflateStream& operator=(const InflateStream&) = delete;

  bool ok = false;  // initialised: inflate may be called
};

}  // namespace refine
