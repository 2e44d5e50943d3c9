// One DICOM file at a time: its header values parsed by refine-mesh itself (GDCM's own
// parsers assert or substitute defaults), and the whole file through GDCM in a child process.
#include <fcntl.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmMediaStorage.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <optional>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/volume/dicom_series_check.h"

namespace fs = std::filesystem;

namespace refine {
namespace {

const gdcm::Tag kPixelData(0x7fe0, 0x0010);

// GDCM's error messages go to the stream CapturedDiagnostics (volume_io_itk.cpp) watches; a
// file refine-mesh skips as not DICOM must not fail the read that way.
class GdcmErrorsOff {
 public:
  GdcmErrorsOff() { gdcm::Trace::ErrorOff(); }
  ~GdcmErrorsOff() { gdcm::Trace::ErrorOn(); }
  GdcmErrorsOff(const GdcmErrorsOff&) = delete;
  GdcmErrorsOff& operator=(const GdcmErrorsOff&) = delete;
};

[[noreturn]] void refuse(const std::string& dir, const std::string& file, const std::string& why) {
  throw InvalidInput(dir + ": DICOM file '" + file + "': " + why);
}

// The element's value without the padding DICOM adds (trailing blanks or NUL); nothing when
// the element is absent or empty.
std::optional<std::string> text_of(const gdcm::DataSet& ds, const gdcm::Tag& tag) {
  if (!ds.FindDataElement(tag)) return std::nullopt;
  const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
  if (bv == nullptr || bv->GetPointer() == nullptr || bv->GetLength() == 0) return std::nullopt;
  std::string s(bv->GetPointer(), bv->GetLength());
  const auto last = s.find_last_not_of(std::string(" \0", 2));
  s.erase(last == std::string::npos ? 0 : last + 1);
  s.erase(0, std::min(s.find_first_not_of(' '), s.size()));
  return s;
}

struct ElementReader {
  const gdcm::DataSet& ds;
  const std::string& dir;
  const std::string& file;

  // An unsigned short (US) element: exactly two bytes (native order: GDCM swaps on reading).
  std::optional<unsigned> us(const gdcm::Tag& tag, const char* name) const {
    if (!ds.FindDataElement(tag)) return std::nullopt;
    const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
    if (bv == nullptr || bv->GetPointer() == nullptr || bv->GetLength() != 2)
      refuse(dir, file, std::string(name) + " is not one 16-bit value");
    std::uint16_t v = 0;
    std::memcpy(&v, bv->GetPointer(), 2);
    return v;
  }
  unsigned required_us(const gdcm::Tag& tag, const char* name) const {
    const auto v = us(tag, name);
    if (!v) refuse(dir, file, std::string("has no ") + name);
    return *v;
  }
  // A decimal string (DS) or integer string (IS) of exactly `count` finite numbers.
  std::vector<double> numbers(const gdcm::Tag& tag, const char* name, std::size_t count) const {
    const auto text = text_of(ds, tag);
    if (!text) refuse(dir, file, std::string("has no ") + name);
    std::vector<double> values;
    std::istringstream in(*text);
    std::string item;
    while (std::getline(in, item, '\\')) {
      const auto b = item.find_first_not_of(" +"), e = item.find_last_not_of(' ');
      double v = NAN;
      const char* end = b == std::string::npos ? item.data() : item.data() + e + 1;
      const auto r = b == std::string::npos
                         ? std::from_chars_result{end, std::errc::invalid_argument}
                         : std::from_chars(item.data() + b, end, v);
      if (r.ec != std::errc() || r.ptr != end || !std::isfinite(v))
        refuse(dir, file,
               std::string(name) + " '" + *text + "' is not " +
                   (count == 1 ? "a finite number" : "finite numbers"));
      values.push_back(v);
    }
    if (values.size() != count)
      refuse(dir, file,
             std::string(name) + " '" + *text + "' holds " + std::to_string(values.size()) +
                 " value" + (values.size() == 1 ? "" : "s") + ", not " + std::to_string(count));
    return values;
  }
};

// GDCM reads a slice whose pixel data is cut short as zeros without a word: the file must be
// long enough for everything before its pixel data plus the pixel bytes its header declares
// (uncompressed transfer syntaxes; the decoding in the child checks compressed streams).
void check_pixel_bytes(const std::string& dir, const std::string& file, gdcm::Reader& reader,
                       const DicomSliceHeader& h, unsigned samples) {
  const gdcm::FileMetaInformation& meta = reader.GetFile().GetHeader();
  const gdcm::TransferSyntax ts = meta.GetDataSetTransferSyntax();
  if (ts.IsEncapsulated()) return;
  gdcm::DataSet ds = reader.GetFile().GetDataSet();
  const std::uint64_t needed =
      std::uint64_t{h.rows} * h.columns * samples * h.bits_allocated / 8 * h.frames;
  ds.Remove(kPixelData);
  const bool implicit = ts.GetNegociatedType() == gdcm::TransferSyntax::Implicit;
  // Preamble and meta header, the elements before the pixel data, its element header.
  std::uint64_t before = std::uint64_t{meta.GetFullLength()};
  if (meta.GetPreamble().IsEmpty()) before -= meta.GetPreamble().GetLength();
  before += implicit ? std::uint64_t{ds.GetLength<gdcm::ImplicitDataElement>()} + 8
                     : std::uint64_t{ds.GetLength<gdcm::ExplicitDataElement>()} + 12;
  std::error_code ec;
  const std::uint64_t size = fs::file_size(file, ec);
  const std::uint64_t held = size > before ? size - before : 0;
  if (ec || held < needed)
    refuse(dir, file,
           "pixel data is truncated: the header needs " + std::to_string(needed) +
               " bytes, the file holds " + std::to_string(held));
  // GDCM parses whatever follows the pixel data as elements (a sparse 4 GB tail of zeros takes
  // minutes); trailing padding or a signature is small.
  const std::uint64_t slack = std::max<std::uint64_t>(needed, 1 << 20);
  if (held > needed + slack)
    refuse(dir, file,
           std::to_string(held - needed) + " bytes follow the " + std::to_string(needed) +
               " bytes of pixel data the header declares");
}

// GDCM allocates the length a pixel data element declares before it reads the value (almost
// 4 GB from an 84-byte element): that length is checked against the file first. With the
// pixel data among the tags to skip, GDCM stops right after the element's header without
// reading its value; the length is the header's last four bytes.
void check_declared_pixel_length(const std::string& dir, const std::string& file) {
  gdcm::Reader probe;
  probe.SetFileName(file.c_str());
  if (!probe.ReadUpToTag(kPixelData, {kPixelData})) return;  // the full read says what is wrong
  const std::uint64_t end = probe.GetStreamCurrentPosition();
  std::error_code ec;
  const std::uint64_t size = fs::file_size(file, ec);
  if (ec || end < 12 || end > size) return;
  unsigned char header[12];
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) return;
  const bool read = std::fseek(f, static_cast<long>(end - 12), SEEK_SET) == 0 &&
                    std::fread(header, 1, sizeof header, f) == sizeof header;
  std::fclose(f);
  if (!read) return;
  const bool big = probe.GetFile().GetHeader().GetDataSetTransferSyntax().GetSwapCode() ==
                   gdcm::SwapCode::BigEndian;
  // The tag starts the header: 12 bytes with an explicit VR (OB, OW: 2 reserved bytes), 8
  // with an implicit one.
  auto tag_at = [&](int i) {
    return big ? header[i] == 0x7f && header[i + 1] == 0xe0 && header[i + 2] == 0x00 &&
                     header[i + 3] == 0x10
               : header[i] == 0xe0 && header[i + 1] == 0x7f && header[i + 2] == 0x10 &&
                     header[i + 3] == 0x00;
  };
  if (!tag_at(0) && !tag_at(4)) return;  // no pixel data: the full read tells
  const unsigned char* l = header + 8;
  const std::uint32_t length =
      big ? std::uint32_t{l[0]} << 24 | std::uint32_t{l[1]} << 16 | std::uint32_t{l[2]} << 8 | l[3]
          : std::uint32_t{l[3]} << 24 | std::uint32_t{l[2]} << 16 | std::uint32_t{l[1]} << 8 | l[0];
  if (length != 0xffffffffu && length > size - end)  // all ones: encapsulated, in fragments
    refuse(dir, file,
           "pixel data is truncated: its element claims " + std::to_string(length) +
               " bytes, the file holds " + std::to_string(size - end) + " after it");
}

bool has_dicm_magic(const std::string& file) {
  char magic[132] = {};
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) return false;
  const std::size_t n = std::fread(magic, 1, sizeof magic, f);
  std::fclose(f);
  return n == sizeof magic && std::memcmp(magic + 128, "DICM", 4) == 0;
}

bool ends_with_dcm(const std::string& file) {
  std::string ext = fs::path(file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".dcm";
}

// The header of an image file, each value checked; nothing for a file that is not DICOM (no
// "DICM" mark and GDCM cannot parse it) or has no image attributes.
std::optional<DicomSliceHeader> read_slice_header(const std::string& dir, const std::string& file,
                                                  std::uint64_t max_voxels) {
  check_declared_pixel_length(dir, file);
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  const bool parsed = reader.ReadUpToTag(kPixelData);
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  // A file named .dcm is meant to be DICOM, whatever its first bytes say.
  if (!parsed || ds.IsEmpty()) {
    if (has_dicm_magic(file) || ends_with_dcm(file))
      refuse(dir, file, "cannot be parsed (damaged or cut short)");
    return std::nullopt;
  }
  const gdcm::Tag rows(0x0028, 0x0010), position(0x0020, 0x0032);
  if (!ds.FindDataElement(kPixelData)) {
    // An image storage class, or image attributes, without pixel data: GDCM would leave the
    // slice out of the series (also a file cut short just before its pixel data).
    gdcm::MediaStorage storage;
    storage.SetFromFile(reader.GetFile());
    if (gdcm::MediaStorage::IsImage(storage) || ds.FindDataElement(rows) ||
        ds.FindDataElement(position))
      refuse(dir, file, "is an image without pixel data (damaged or cut short?)");
    return std::nullopt;  // a DICOMDIR, a report: not part of any image series
  }
  const ElementReader e{ds, dir, file};
  DicomSliceHeader h;
  h.file = file;
  h.rows = e.required_us(rows, "Rows");
  h.columns = e.required_us(gdcm::Tag(0x0028, 0x0011), "Columns");
  if (h.rows == 0 || h.columns == 0)
    refuse(dir, file,
           "has " + std::to_string(h.rows) + " x " + std::to_string(h.columns) + " pixels");
  // GDCM asserts on other sample counts and bit depths; refine-mesh reads scalar 8-, 16- and
  // 32-bit pixels.
  const unsigned samples = e.us(gdcm::Tag(0x0028, 0x0002), "SamplesPerPixel").value_or(1);
  if (samples != 1)
    refuse(dir, file,
           "SamplesPerPixel is " + std::to_string(samples) +
               "; refine-mesh needs one (grey-value) sample per pixel");
  h.bits_allocated = e.required_us(gdcm::Tag(0x0028, 0x0100), "BitsAllocated");
  if (h.bits_allocated != 8 && h.bits_allocated != 16 && h.bits_allocated != 32)
    refuse(
        dir, file,
        "BitsAllocated is " + std::to_string(h.bits_allocated) + "; refine-mesh reads 8, 16 or 32");
  h.bits_stored = e.us(gdcm::Tag(0x0028, 0x0101), "BitsStored").value_or(h.bits_allocated);
  const unsigned high_bit = e.us(gdcm::Tag(0x0028, 0x0102), "HighBit").value_or(h.bits_stored - 1);
  if (h.bits_stored == 0 || h.bits_stored > h.bits_allocated || high_bit >= h.bits_allocated)
    refuse(dir, file,
           "BitsStored " + std::to_string(h.bits_stored) + " / HighBit " +
               std::to_string(high_bit) + " do not fit BitsAllocated " +
               std::to_string(h.bits_allocated));
  h.pixel_representation = e.us(gdcm::Tag(0x0028, 0x0103), "PixelRepresentation").value_or(0);
  if (h.pixel_representation > 1)
    refuse(dir, file,
           "PixelRepresentation is " + std::to_string(h.pixel_representation) + " (0 or 1)");
  if (const auto photometric = text_of(ds, gdcm::Tag(0x0028, 0x0004));
      photometric && *photometric != "MONOCHROME1" && *photometric != "MONOCHROME2")
    refuse(dir, file,
           "PhotometricInterpretation is '" + *photometric +
               "'; refine-mesh reads grey values (MONOCHROME1/2)");
  if (ds.FindDataElement(gdcm::Tag(0x0028, 0x0008))) {
    const double frames = e.numbers(gdcm::Tag(0x0028, 0x0008), "NumberOfFrames", 1)[0];
    if (frames < 1 || frames != std::floor(frames) || frames > 65535)
      refuse(dir, file, "NumberOfFrames is not a count of frames");
    h.frames = static_cast<unsigned>(frames);
  }
  if (static_cast<long double>(h.rows) * h.columns * h.frames > max_voxels)
    refuse(dir, file, "holds more voxels than the cap (raise it with --max-voxels)");
  for (const gdcm::Tag& rescale : {gdcm::Tag(0x0028, 0x1052), gdcm::Tag(0x0028, 0x1053)})
    if (ds.FindDataElement(rescale))
      e.numbers(rescale, rescale.GetElement() == 0x1052 ? "RescaleIntercept" : "RescaleSlope", 1);
  const std::vector<double> spacing = e.numbers(gdcm::Tag(0x0028, 0x0030), "PixelSpacing", 2);
  if (!(spacing[0] > 0 && spacing[1] > 0))  // GDCM would make a zero spacing 1 mm
    refuse(dir, file,
           "PixelSpacing must be positive, not '" + *text_of(ds, gdcm::Tag(0x0028, 0x0030)) + "'");
  h.pixel_spacing = {spacing[0], spacing[1]};
  // Without them GDCM makes up an identity orientation and a zero origin.
  const std::vector<double> orientation =
      e.numbers(gdcm::Tag(0x0020, 0x0037), "ImageOrientationPatient", 6);
  std::copy(orientation.begin(), orientation.end(), h.orientation.begin());
  const std::vector<double> ipp = e.numbers(position, "ImagePositionPatient", 3);
  std::copy(ipp.begin(), ipp.end(), h.position.begin());
  // Two orthogonal unit vectors, to the 1e-4 their decimal strings are written with at
  // least (GDCM would normalise them silently, or replace them by the identity).
  const auto& o = h.orientation;
  const double row2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
  const double col2 = o[3] * o[3] + o[4] * o[4] + o[5] * o[5];
  const double dot = o[0] * o[3] + o[1] * o[4] + o[2] * o[5];
  if (std::abs(row2 - 1) > 2e-4 || std::abs(col2 - 1) > 2e-4 || std::abs(dot) > 1e-4)
    refuse(dir, file, "ImageOrientationPatient is not two orthogonal unit vectors");
  h.modality = text_of(ds, gdcm::Tag(0x0008, 0x0060)).value_or("");
  for (const gdcm::Tag& t : {gdcm::Tag(0x0020, 0x000e), gdcm::Tag(0x0020, 0x0011),
                             gdcm::Tag(0x0018, 0x0024), gdcm::Tag(0x0018, 0x0050)})
    h.series_key += text_of(ds, t).value_or("") + "|";
  check_pixel_bytes(dir, file, reader, h, samples);
  return h;
}

// The whole file through GDCM's image reader and codec, as ITK will read it.
void decode_slice(const std::string& dir, const std::string& file) {
  gdcm::ImageReader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) refuse(dir, file, "GDCM cannot read it as an image");
  const gdcm::Image& image = reader.GetImage();
  std::vector<char> pixels(image.GetBufferLength());
  if (!image.GetBuffer(pixels.data())) refuse(dir, file, "pixel data cannot be decoded");
}

void write_all(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

// GDCM allocates what a length field claims before it reads the value, and loops over
// whatever bytes a file holds: the child may map what the largest file can need (read and
// decoded, with room to spare) beyond what it holds at the fork, so a claimed 4 GB element
// fails (the file refused) instead of taking the memory; and its CPU time is capped at a
// minute plus a second per MB of files, so no file can keep it busy for ever.
void limit_child_resources(const std::vector<std::string>& files) {
  std::uint64_t largest = 0, total = 0;
  for (const std::string& f : files) {
    std::error_code ec;
    const std::uint64_t n = fs::file_size(f, ec);
    largest = std::max(largest, ec ? 0 : n);
    total += ec ? 0 : n;
  }
  const struct rlimit cpu { 60 + total / (1 << 20), 60 + total / (1 << 20) };
  ::setrlimit(RLIMIT_CPU, &cpu);
  unsigned long long pages = 0;
  std::FILE* statm = std::fopen("/proc/self/statm", "r");
  if (statm == nullptr) return;
  const bool known = std::fscanf(statm, "%llu", &pages) == 1;
  std::fclose(statm);
  struct rlimit as {};
  if (!known || ::getrlimit(RLIMIT_AS, &as) != 0) return;
  const std::uint64_t cap = pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE)) +
                            4 * largest + (std::uint64_t{512} << 20);
  if (as.rlim_cur != RLIM_INFINITY && as.rlim_cur <= cap) return;
  as.rlim_cur = cap;
  ::setrlimit(RLIMIT_AS, &as);
}

// Runs `probe` on each file in a child process, which reports one '.' per file done, or '!'
// and the message of what it threw. A child killed by a signal (a GDCM assertion, a division
// by zero) names the file it was reading. Its stderr goes to /dev/null: the assertion's text
// is not the user's message.
void probe_in_child(const std::string& dir, const std::vector<std::string>& files,
                    const std::function<void(const std::string&)>& probe) {
  int fds[2];
  if (::pipe(fds) != 0) throw IoError(dir + ": cannot create a pipe: " + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw IoError(dir + ": cannot start the DICOM check: " + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) ::dup2(null, STDERR_FILENO);
    const struct rlimit no_core {};
    ::setrlimit(RLIMIT_CORE, &no_core);
    limit_child_resources(files);
    for (const std::string& f : files) {
      try {
        probe(f);
      } catch (const InvalidInput& e) {
        write_all(fds[1], std::string("!") + e.what());
        ::_exit(1);
      } catch (const std::bad_alloc&) {
        write_all(fds[1], "!" + dir + ": DICOM file '" + f +
                              "': a length field claims more memory than the file can need");
        ::_exit(1);
      } catch (const std::exception& e) {
        write_all(fds[1], "!" + dir + ": DICOM file '" + f + "': " + e.what());
        ::_exit(1);
      }
      write_all(fds[1], ".");
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string reply;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    reply.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::size_t mark = reply.find('!');
  if (mark != std::string::npos) throw InvalidInput(reply.substr(mark + 1));
  const std::size_t done = reply.size();
  if (WIFSIGNALED(status) && done < files.size())
    refuse(dir, files[done],
           "GDCM aborts reading it (signal " + std::to_string(WTERMSIG(status)) +
               "): the file is malformed");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || done != files.size())
    throw IoError(dir + ": the check of the DICOM files did not finish");
}

}  // namespace

std::vector<DicomSliceHeader> screen_dicom_directory(const std::string& dir,
                                                     std::uint64_t max_voxels) {
  // header_check.cpp has refused entries that are not regular files, directories or links to
  // them; what is left is read by name, sorted so that the first file refused is the same on
  // every file system.
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.is_regular_file(ec))
      files.push_back((fs::path(dir) / entry.path().filename()).string());
  if (ec) throw IoError(dir + ": cannot list the directory: " + ec.message());
  std::sort(files.begin(), files.end());
  const GdcmErrorsOff quiet;
  probe_in_child(dir, files, [&](const std::string& f) {
    if (read_slice_header(dir, f, max_voxels)) decode_slice(dir, f);
  });
  std::vector<DicomSliceHeader> headers;
  for (const std::string& f : files) {
    if (auto h = read_slice_header(dir, f, max_voxels))
      headers.push_back(std::move(*h));
    else
      logger()->warn("{}: skipping '{}': not a DICOM image", dir, fs::path(f).filename().string());
  }
  return headers;
}

}  // namespace refine
