// The C3D format's low level: scalars of the three processor types, the parameter
// section; see io/c3d_format.h.
#include "io/c3d_format.h"

#include <cmath>
#include <cstring>
#include <map>

#include "io/trial_checks.h"

namespace shct::c3d {
namespace {

uint32_t Bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float FromBits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

std::string TrimRight(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

}  // namespace

const char* ProcessorName(Processor p) {
  switch (p) {
    case Processor::kIntel:
      return "Intel";
    case Processor::kDec:
      return "DEC";
    case Processor::kMips:
      return "MIPS";
  }
  return "?";
}

uint16_t GetUint16(const uint8_t* p, Processor proc) {
  if (proc == Processor::kMips) return static_cast<uint16_t>((p[0] << 8) | p[1]);
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}

void PutUint16(uint16_t v, Processor proc, uint8_t* p) {
  if (proc == Processor::kMips) {
    p[0] = static_cast<uint8_t>(v >> 8);
    p[1] = static_cast<uint8_t>(v & 0xff);
  } else {
    p[0] = static_cast<uint8_t>(v & 0xff);
    p[1] = static_cast<uint8_t>(v >> 8);
  }
}

float GetFloat(const uint8_t* p, Processor proc) {
  switch (proc) {
    case Processor::kIntel:
      return FromBits(static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
                      (static_cast<uint32_t>(p[2]) << 16) |
                      (static_cast<uint32_t>(p[3]) << 24));
    case Processor::kMips:
      return FromBits((static_cast<uint32_t>(p[0]) << 24) |
                      (static_cast<uint32_t>(p[1]) << 16) |
                      (static_cast<uint32_t>(p[2]) << 8) | static_cast<uint32_t>(p[3]));
    case Processor::kDec: {
      // Word 1 (bytes 0–1, little-endian) holds sign, exponent and the high fraction
      // bits; word 2 the low fraction bits.
      const uint32_t u = (static_cast<uint32_t>(p[0] | (p[1] << 8)) << 16) |
                         static_cast<uint32_t>(p[2] | (p[3] << 8));
      if (((u >> 23) & 0xff) == 0) return 0.0f;  // DEC zero (and reserved operands)
      // 2^(e−128)·0.1f = 2^(e−127)·1.f / 4: exact (a power of two), subnormal only
      // for e ≤ 2, where the division is still exact down to 2^−149.
      return FromBits(u) / 4.0f;
    }
  }
  return 0.0f;
}

bool PutFloat(float v, Processor proc, uint8_t* p) {
  uint32_t u = Bits(v);
  if (proc == Processor::kDec) {
    if (!std::isfinite(v)) return false;
    if (v == 0.0f) {
      u = 0;
    } else {
      const float scaled = v * 4.0f;  // inverse of GetFloat's division
      if (!std::isfinite(scaled)) return false;
      if (std::fabs(scaled) < 1.17549435e-38f) return false;  // below DEC's range
      u = Bits(scaled);
    }
    const uint16_t w1 = static_cast<uint16_t>(u >> 16), w2 = static_cast<uint16_t>(u);
    p[0] = static_cast<uint8_t>(w1 & 0xff);
    p[1] = static_cast<uint8_t>(w1 >> 8);
    p[2] = static_cast<uint8_t>(w2 & 0xff);
    p[3] = static_cast<uint8_t>(w2 >> 8);
    return true;
  }
  if (proc == Processor::kMips) {
    p[0] = static_cast<uint8_t>(u >> 24);
    p[1] = static_cast<uint8_t>(u >> 16);
    p[2] = static_cast<uint8_t>(u >> 8);
    p[3] = static_cast<uint8_t>(u);
  } else {
    p[0] = static_cast<uint8_t>(u);
    p[1] = static_cast<uint8_t>(u >> 8);
    p[2] = static_cast<uint8_t>(u >> 16);
    p[3] = static_cast<uint8_t>(u >> 24);
  }
  return true;
}

Status ParseParameters(const std::string& file,
                       const uint8_t* data,
                       size_t size,
                       size_t file_offset,
                       Processor* processor,
                       std::vector<Parameter>* parameters) {
  parameters->clear();
  const size_t section = 0;
  const auto at = [&file, file_offset](size_t offset, const std::string& what) {
    return Status::Error(file + ": byte " + std::to_string(offset + file_offset) + ": " +
                         what);
  };
  if (section + 4 > size)
    return at(section, "expected the parameter section, found the end of the file");
  // Byte 2 of the section header is the key 0x50 in Vicon's files but 0 in others
  // (Qualisys, Optotrak): not checked.
  const int proc = data[section + 3] - kProcessorBase;
  if (proc < 1 || proc > 3) {
    return at(section + 3,
              "expected a processor type 84 (Intel), 85 (DEC) or 86 (MIPS), found " +
                  std::to_string(data[section + 3]));
  }
  *processor = static_cast<Processor>(proc);
  // The section's own block count bounds it; a file may also simply end earlier.
  const size_t blocks = data[section + 2];
  const size_t end = std::min(size, section + std::max<size_t>(blocks, 1) * kBlockBytes);

  std::map<int, std::string> groups;
  struct Pending {
    int group;
    Parameter p;
  };
  std::vector<Pending> pending;
  size_t o = section + 4;
  for (;;) {
    if (o + 2 > end) break;  // no terminator: the section ends with its blocks
    const int name_len = static_cast<int8_t>(data[o]);
    const int id = static_cast<int8_t>(data[o + 1]);
    if (name_len == 0 || id == 0) break;  // end of the parameter records
    const size_t n = static_cast<size_t>(std::abs(name_len));
    const size_t record = o;
    if (o + 2 + n + 2 > end)
      return at(record, "parameter record runs past the parameter section");
    std::string name(reinterpret_cast<const char*>(data + o + 2), n);
    name = internal::Printable(TrimRight(name));
    const size_t next_field = o + 2 + n;
    const int next = GetInt16(data + next_field, *processor);
    size_t q = next_field + 2;
    if (id < 0) {
      groups[-id] = name;
    } else {
      Parameter p;
      p.name = name;
      p.offset = record + file_offset;
      p.locked = name_len < 0;
      if (q + 2 > end) return at(record, "parameter " + name + ": record truncated");
      p.type = static_cast<int8_t>(data[q]);
      const size_t nd = data[q + 1];
      q += 2;
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
        return at(record + 2 + n + 2, "parameter " + name +
                                          ": expected a type -1, 1, 2 or 4, found " +
                                          std::to_string(p.type));
      }
      if (q + nd > end) return at(q, "parameter " + name + ": dimensions truncated");
      size_t count = 1;
      for (size_t d = 0; d < nd; ++d) {
        p.dims.push_back(data[q + d]);
        count *= data[q + d];  // ≤ 255^255 overflows only past the section: bounded
        if (count > size) count = size + 1;
      }
      q += nd;
      const size_t width = static_cast<size_t>(std::abs(p.type));
      if (count > (end - q) / width) {
        return at(q, "parameter " + name + ": " + std::to_string(count) +
                         " elements of " + std::to_string(width) +
                         " byte(s) run past the parameter section");
      }
      if (p.type == -1) {
        const char* c = reinterpret_cast<const char*>(data + q);
        if (nd <= 1) {
          p.strings.push_back(internal::Printable(TrimRight(std::string(c, count))));
        } else {
          const size_t w = static_cast<size_t>(p.dims[0]);
          for (size_t k = 0; w > 0 && k < count / w; ++k)
            p.strings.push_back(
                internal::Printable(TrimRight(std::string(c + k * w, w))));
        }
      } else {
        p.numbers.reserve(count);
        for (size_t k = 0; k < count; ++k) {
          const uint8_t* e = data + q + k * width;
          if (p.type == 1) {
            p.numbers.push_back(e[0]);
          } else if (p.type == 2) {
            p.numbers.push_back(GetInt16(e, *processor));
          } else {
            p.numbers.push_back(GetFloat(e, *processor));
          }
        }
      }
      pending.push_back({id, std::move(p)});
    }
    if (next == 0) break;  // the last record
    if (next < 0) {
      return at(next_field, "record " + name + ": negative offset " +
                                std::to_string(next) + " to the next record");
    }
    o = next_field + static_cast<size_t>(next);
  }
  for (Pending& p : pending) {
    auto it = groups.find(p.group);
    p.p.group = it != groups.end() ? it->second : "#" + std::to_string(p.group);
    parameters->push_back(std::move(p.p));
  }
  return Status::Ok();
}

}  // namespace shct::c3d
