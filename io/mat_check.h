#pragma once
// Whether a MATLAB v5/v7 .mat file is whole, by its own layout (independent of matio):
// a 128-byte header, then top-level data elements, each an 8-byte tag (type, byte
// count) followed by that many bytes (uncompressed ones padded to 8; a "small data
// element" packs both into the 8 bytes). A file cut short — a copy interrupted, a full
// disk — has its last element running past the end. matio then stops quietly at the
// previous element, so without this check a truncated trial looks like one whose
// columns are missing.
//
// v7.3 files (HDF5 inside) are not walked: `is_v5` is false for them.

#include <cstdint>
#include <string>

#include "core/status.h"

namespace shct {

struct MatFileExtent {
  bool is_v5 = false;         // a v5 header (v5 and v7 files): version 0x0100
  bool truncated = false;     // the header or an element runs past the end of the file
  uint64_t file_bytes = 0;    // size of the file
  uint64_t needed_bytes = 0;  // truncated: where the cut element (or header) would end
  int elements = 0;           // whole top-level elements (the variables)
};

// Errors only if the file cannot be read.
StatusOr<MatFileExtent> MeasureMatFile(const std::string& path);

// For the readers: an error "<path>: truncated or corrupt MATLAB file (N bytes, but
// variable k ends at byte M)" if MeasureMatFile finds it cut short, else OK (also for
// files it cannot read or that are not v5: the reader's own checks then speak).
Status CheckMatFileNotTruncated(const std::string& path);

}  // namespace shct
