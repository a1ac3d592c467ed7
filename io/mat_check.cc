// Walks the top-level elements of a MATLAB v5 file; see io/mat_check.h.
#include "io/mat_check.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <vector>

namespace shct {
namespace {

constexpr uint64_t kHeaderBytes = 128;
constexpr uint32_t kCompressed = 15;  // miCOMPRESSED: not padded to 8 bytes

uint32_t Load32(const unsigned char* p, bool big_endian) {
  return big_endian ? (uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 |
                       uint32_t{p[3]})
                    : (uint32_t{p[3]} << 24 | uint32_t{p[2]} << 16 | uint32_t{p[1]} << 8 |
                       uint32_t{p[0]});
}

}  // namespace

StatusOr<MatFileExtent> MeasureMatFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return SystemFileError(path, "cannot open");
  MatFileExtent e;
  in.seekg(0, std::ios::end);
  e.file_bytes = static_cast<uint64_t>(in.tellg());
  in.seekg(0);
  unsigned char header[kHeaderBytes] = {};
  in.read(reinterpret_cast<char*>(header), kHeaderBytes);
  if (e.file_bytes < kHeaderBytes) {
    // Too short for the header; matio's own writers start it with this text (the
    // text is free, so other short files are left to the reader's checks).
    static const char kText[] = "MATLAB 5.0 MAT-file";
    if (e.file_bytes >= sizeof(kText) - 1 &&
        std::memcmp(header, kText, sizeof(kText) - 1) == 0) {
      e.is_v5 = e.truncated = true;
      e.needed_bytes = kHeaderBytes;
    }
    return e;
  }
  // Bytes 126–127 read "IM" when the file's byte order is little-endian, "MI" if big;
  // bytes 124–125 the version, 0x0100 (0x0200: v7.3, HDF5 inside).
  const bool little_endian = header[126] == 'I' && header[127] == 'M';
  const bool big_endian = header[126] == 'M' && header[127] == 'I';
  if (!little_endian && !big_endian) return e;  // not v5 (v4 has no such header)
  const unsigned version =
      big_endian ? (header[124] << 8 | header[125]) : (header[125] << 8 | header[124]);
  if (version != 0x0100) return e;
  e.is_v5 = true;
  uint64_t pos = kHeaderBytes;
  while (pos < e.file_bytes) {
    // A few trailing bytes (< one tag) after the last element are tolerated: some
    // writers leave the last element's padding out or in.
    if (e.file_bytes - pos < 8) break;
    unsigned char tag[8];
    in.seekg(static_cast<std::streamoff>(pos));
    if (!in.read(reinterpret_cast<char*>(tag), 8)) {
      return SystemFileError(path, "read failed");
    }
    const uint32_t first = Load32(tag, big_endian);
    uint64_t next;
    if ((first >> 16) != 0) {  // small data element: type and size in 4 bytes, data in 4
      next = pos + 8;
    } else {
      const uint32_t type = first, bytes = Load32(tag + 4, big_endian);
      const uint64_t end = pos + 8 + bytes;
      // Lenient: only the element's own bytes must be there, its padding may be cut.
      if (end > e.file_bytes) {
        e.truncated = true;
        e.needed_bytes = end;
        return e;
      }
      next = type == kCompressed ? end : pos + 8 + ((uint64_t{bytes} + 7) / 8) * 8;
    }
    ++e.elements;
    pos = next;
  }
  return e;
}

Status CheckMatFileNotTruncated(const std::string& path) {
  StatusOr<MatFileExtent> e = MeasureMatFile(path);
  if (!e.ok() || !e->is_v5 || !e->truncated) return Status::Ok();
  const std::string what = e->file_bytes < kHeaderBytes
                               ? "the 128-byte header"
                               : "variable " + std::to_string(e->elements + 1);
  return InputError(path, "truncated or corrupt MATLAB file (" +
                              std::to_string(e->file_bytes) + " bytes, but " + what +
                              " ends at byte " + std::to_string(e->needed_bytes) + ")");
}

}  // namespace shct
