#pragma once
// Internal to io/: the C3D file format (C3D.ORG, "The C3D File Format — A Technical
// User Guide"), shared by the reader (io/c3d_reader.h) and the writer
// (io/c3d_writer.h). Written from the public format description.
//
// A C3D file is a sequence of 512-byte blocks:
//   block 1          the header: 16-bit words in the processor's format —
//                    word 1  byte 1 = first parameter block, byte 2 = key 0x50;
//                    word 2  points;  word 3  analog samples per point frame (all
//                    channels);  words 4, 5  first and last frame (1-based);
//                    word 6  max interpolation gap;  words 7–8  point scale (float;
//                    negative = float storage);  word 9  first data block;
//                    word 10  analog samples per point frame per channel;
//                    words 11–12  point rate (float, Hz).
//   parameter blocks a 4-byte section header (byte 2 key 0x50 — 0 in some vendors'
//                    files, so not relied on —, byte 3 the number of
//                    parameter blocks, byte 4 = 83 + processor type), then records:
//                    int8 name length (negative = locked), int8 group id (negative =
//                    a group, positive = a parameter of that group), the name, int16
//                    offset to the next record (from this field; 0 = last); a group
//                    then has its description (uint8 length + text), a parameter
//                    int8 type (−1 char, 1 byte, 2 int16, 4 float), uint8 number of
//                    dimensions, the dimensions (uint8 each), the data (first
//                    dimension fastest), its description.
//   data blocks      per point frame: every point (x, y, z, residual word), then the
//                    analog samples (per sample, every channel); 16-bit integers
//                    (x·scale = mm or the POINT:UNITS unit) or 32-bit floats.
// Processor types: 1 Intel (little-endian IEEE), 2 DEC (little-endian integers, VAX
// F_floating floats), 3 MIPS (big-endian IEEE).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace shct::c3d {

constexpr size_t kBlockBytes = 512;
constexpr uint8_t kKey = 0x50;
constexpr int kProcessorBase = 83;  // parameter section byte 4 = 83 + processor type

enum class Processor { kIntel = 1, kDec = 2, kMips = 3 };
const char* ProcessorName(Processor p);  // "Intel", "DEC", "MIPS"

// Scalars in a processor's format. p points at 2 or 4 bytes.
uint16_t GetUint16(const uint8_t* p, Processor proc);
inline int16_t GetInt16(const uint8_t* p, Processor proc) {
  return static_cast<int16_t>(GetUint16(p, proc));
}
// DEC: VAX F_floating — the two 16-bit halves swapped relative to IEEE and an
// exponent bias of 128 with the hidden bit at 0.1₂ instead of 1.₂, i.e. the IEEE value
// of the swapped bits divided by 4 (exponent field 0 is zero).
float GetFloat(const uint8_t* p, Processor proc);
void PutUint16(uint16_t v, Processor proc, uint8_t* p);
inline void PutInt16(int16_t v, Processor proc, uint8_t* p) {
  PutUint16(static_cast<uint16_t>(v), proc, p);
}
// False (nothing written) when v cannot be stored: DEC floats reach 1.7e38 only and
// have no NaN or infinity.
bool PutFloat(float v, Processor proc, uint8_t* p);

struct Parameter {
  std::string group, name;  // as in the file (C3D names are upper case)
  int type = 0;             // −1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  // type 1, 2, 4: every element, first dimension fastest. Bytes are unsigned.
  std::vector<double> numbers;
  // type −1: with 2+ dimensions one string per dims[0] characters (trailing blanks
  // and NULs trimmed); with 0 or 1 dimension the whole text as one string.
  std::vector<std::string> strings;
  size_t offset = 0;  // byte offset of its record in the file
  bool locked = false;
};

// Parses the parameter section held in data[0, size) (its first byte is the section
// header's), which starts at byte `file_offset` of the file: errors name `file`, the
// file's byte offset and the parameter; Parameter::offset are file offsets. Fills
// *processor from the section header.
Status ParseParameters(const std::string& file,
                       const uint8_t* data,
                       size_t size,
                       size_t file_offset,
                       Processor* processor,
                       std::vector<Parameter>* parameters);

}  // namespace shct::c3d
