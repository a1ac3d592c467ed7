// Calibration .mat export/import; see records/calibration_mat.h.
#include "records/calibration_mat.h"

#include <matio.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "io/atomic_file.h"
#include "io/mat_check.h"
#include "records/calibration_json.h"

namespace shct {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

// A double matrix variable (copied data), rows × cols, from column-major `data`.
matvar_t* DoubleMatrix(const char* name, size_t rows, size_t cols, const double* data) {
  size_t dims[2] = {rows, cols};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                       const_cast<double*>(rows * cols > 0 ? data : nullptr), 0);
}

matvar_t* CharRow(const std::string& s) {
  size_t dims[2] = {1, s.size()};
  return Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, dims,
                       const_cast<char*>(s.data()), 0);
}

matvar_t* CellColumn(const std::vector<std::string>& names) {
  size_t dims[2] = {names.size(), 1};
  matvar_t* cell = Mat_VarCreate(nullptr, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0);
  if (cell == nullptr) return nullptr;
  for (size_t i = 0; i < names.size(); ++i) {
    Mat_VarSetCell(cell, static_cast<int>(i), CharRow(names[i]));
  }
  return cell;
}

struct Cluster {
  std::vector<std::string> channel;
  Eigen::MatrixXd S, Svers, pacc1;  // N×3
  Eigen::VectorXd Smod, O;          // N
};

// One struct variable from `fields` (name, value) — the struct owns the values.
VarPtr Struct(const char* name, std::vector<std::pair<const char*, matvar_t*>> fields) {
  std::vector<const char*> names;
  for (const auto& f : fields) names.push_back(f.first);
  names.push_back(nullptr);
  size_t dims[2] = {1, 1};
  VarPtr s(Mat_VarCreateStruct2(name, 2, dims, names.data()));
  for (const auto& f : fields) {
    if (s == nullptr || f.second == nullptr) {
      if (f.second != nullptr) Mat_VarFree(f.second);
      continue;
    }
    Mat_VarSetStructFieldByName(s.get(), f.first, 0, f.second);
  }
  return s;
}

VarPtr ClusterStruct(const char* name, const Cluster& c, bool positions) {
  const size_t n = c.channel.size();
  std::vector<std::pair<const char*, matvar_t*>> fields = {
      {"S", DoubleMatrix(nullptr, n, 3, c.S.data())},
      {"Svers", DoubleMatrix(nullptr, n, 3, c.Svers.data())},
      {"Smod", DoubleMatrix(nullptr, n, 1, c.Smod.data())}};
  if (positions) fields.push_back({"pacc1", DoubleMatrix(nullptr, n, 3, c.pacc1.data())});
  fields.push_back({"O", DoubleMatrix(nullptr, n, 1, c.O.data())});
  fields.push_back({"channel", CellColumn(c.channel)});
  return Struct(name, fields);
}

std::string Shape(const matvar_t& v) {
  std::string s;
  for (int i = 0; i < v.rank && v.dims != nullptr; ++i) {
    if (i > 0) s += "\u00d7";
    s += std::to_string(v.dims[i]);
  }
  return s.empty() ? "empty" : s;
}

size_t Dim(const matvar_t& v, int k) {
  return (v.dims != nullptr && k < v.rank) ? v.dims[k] : 1;
}

// A rows×cols real double matrix field; `rows` < 0 = any (set from the field).
Status ReadMatrix(const std::string& path,
                  const std::string& where,
                  matvar_t* v,
                  int* rows,
                  int cols,
                  bool vector_any_orientation,
                  Eigen::MatrixXd* out) {
  if (v == nullptr) return Status::Error(path + ": " + where + ": missing");
  const bool real_double = v->class_type == MAT_C_DOUBLE && !v->isComplex &&
                           v->data_type == MAT_T_DOUBLE && v->rank == 2;
  size_t r = Dim(*v, 0), c = Dim(*v, 1);
  if (real_double && vector_any_orientation && cols == 1 && r == 1 && c != 1)
    std::swap(r, c);
  const bool shape_ok = real_double && c == static_cast<size_t>(cols) &&
                        (*rows < 0 || r == static_cast<size_t>(*rows));
  if (!shape_ok) {
    const std::string expected = (*rows < 0 ? std::string("N") : std::to_string(*rows)) +
                                 "\u00d7" + std::to_string(cols);
    return Status::Error(path + ": " + where + ": expected a " + expected +
                         " real double matrix, found a " + Shape(*v) +
                         (real_double ? " matrix" : " non-double or complex value"));
  }
  *rows = static_cast<int>(r);
  out->resize(static_cast<Eigen::Index>(r), cols);
  if (r > 0 && v->data == nullptr)
    return Status::Error(path + ": " + where + ": no data");
  if (r > 0) {
    std::memcpy(out->data(), v->data, r * static_cast<size_t>(cols) * sizeof(double));
  }
  for (Eigen::Index i = 0; i < out->size(); ++i) {
    if (!std::isfinite(out->data()[i])) {
      return Status::Error(path + ": " + where + ": element " + std::to_string(i + 1) +
                           " is not finite");
    }
  }
  return Status::Ok();
}

Status ReadCluster(const std::string& path,
                   const std::string& name,
                   matvar_t* s,
                   bool positions,
                   Cluster* out) {
  if (s->class_type != MAT_C_STRUCT || Mat_VarGetSize(s) == 0 ||
      Dim(*s, 0) * Dim(*s, 1) != 1) {
    return Status::Error(path + ": " + name + ": expected a 1\u00d71 struct, found a " +
                         Shape(*s) +
                         (s->class_type == MAT_C_STRUCT ? " struct" : " non-struct"));
  }
  const auto field = [&](const char* f) { return Mat_VarGetStructFieldByName(s, f, 0); };
  int n = -1;
  Eigen::MatrixXd S, Svers, Smod, pacc1, O;
  const bool has_s = field("S") != nullptr;
  const bool has_vers = field("Svers") != nullptr && field("Smod") != nullptr;
  if (!has_s && !has_vers) {
    return Status::Error(path + ": " + name + ": needs the fields Svers and Smod, or S");
  }
  if (has_vers) {
    SHCT_RETURN_IF_ERROR(
        ReadMatrix(path, name + ".Svers", field("Svers"), &n, 3, false, &Svers));
    SHCT_RETURN_IF_ERROR(
        ReadMatrix(path, name + ".Smod", field("Smod"), &n, 1, true, &Smod));
  }
  if (has_s)
    SHCT_RETURN_IF_ERROR(ReadMatrix(path, name + ".S", field("S"), &n, 3, false, &S));
  if (!has_vers) {
    Smod = S.rowwise().norm();
    Svers = S;
    for (int i = 0; i < n; ++i) {
      if (Smod(i, 0) > 0.0) Svers.row(i) /= Smod(i, 0);
    }
  } else if (has_s) {
    for (int i = 0; i < n; ++i) {
      const Eigen::RowVector3d expected = Smod(i, 0) * Svers.row(i);
      if ((S.row(i) - expected).norm() > 1e-6 * expected.norm()) {
        return Status::Error(path + ": " + name + ".S row " + std::to_string(i + 1) +
                             " disagrees with Smod·Svers (beyond 1e-6 relative)");
      }
    }
  }
  if (positions) {
    SHCT_RETURN_IF_ERROR(
        ReadMatrix(path, name + ".pacc1", field("pacc1"), &n, 3, false, &pacc1));
  }
  if (field("O") != nullptr) {
    SHCT_RETURN_IF_ERROR(ReadMatrix(path, name + ".O", field("O"), &n, 1, true, &O));
  } else {
    O = Eigen::MatrixXd::Zero(n, 1);
  }
  out->channel.clear();
  if (matvar_t* ch = field("channel"); ch != nullptr) {
    const bool cell_ok = ch->class_type == MAT_C_CELL && ch->rank == 2 &&
                         Dim(*ch, 0) * Dim(*ch, 1) == static_cast<size_t>(n) &&
                         (Dim(*ch, 0) == 1 || Dim(*ch, 1) == 1);
    if (!cell_ok) {
      return Status::Error(path + ": " + name + ".channel: expected a cell vector of " +
                           std::to_string(n) + " channel names, found a " + Shape(*ch) +
                           (ch->class_type == MAT_C_CELL ? " cell" : " non-cell"));
    }
    for (int i = 0; i < n; ++i) {
      matvar_t* e = Mat_VarGetCell(ch, i);
      if (e == nullptr || e->class_type != MAT_C_CHAR || Dim(*e, 0) > 1 ||
          (e->data == nullptr && Mat_VarGetSize(e) > 0)) {
        return Status::Error(path + ": " + name + ".channel{" + std::to_string(i + 1) +
                             "}: expected a character row");
      }
      const size_t len = Dim(*e, 0) == 0 ? 0 : Dim(*e, 1);
      std::string text;
      if (e->data_type == MAT_T_UINT8 || e->data_type == MAT_T_INT8 ||
          e->data_type == MAT_T_UTF8) {
        text.assign(static_cast<const char*>(e->data), len);
      } else if (e->data_type == MAT_T_UINT16 || e->data_type == MAT_T_UTF16) {
        const uint16_t* p = static_cast<const uint16_t*>(e->data);
        for (size_t k = 0; k < len; ++k)
          text += static_cast<char>(p[k] < 128 ? p[k] : '?');
      } else {
        return Status::Error(path + ": " + name + ".channel{" + std::to_string(i + 1) +
                             "}: unsupported character encoding");
      }
      out->channel.push_back(text);
    }
  } else {
    const std::string prefix = positions ? "acc_" : "gyro_";
    for (int i = 0; i < n; ++i) out->channel.push_back(prefix + std::to_string(i + 1));
  }
  out->S = S;
  out->Svers = Svers;
  out->Smod = Smod.col(0);
  out->pacc1 = pacc1;
  out->O = O.col(0);
  return Status::Ok();
}

}  // namespace

Status PrepareCalibrationMat(AtomicOutputFile* out, const Calibration& c) {
  const std::string& path = out->path();
  {
    StatusOr<Calibration> check = CalibrationFromJson(CalibrationToJson(c), path);
    if (!check.ok()) {
      out->Abandon();
      return Status::Error(check.status().message() + " (not written)");
    }
  }
  Cluster a, g;
  const int n = static_cast<int>(c.accelerometers.size());
  const int ng = static_cast<int>(c.gyroscopes.size());
  a.S.resize(n, 3), a.Svers.resize(n, 3), a.pacc1.resize(n, 3), a.Smod.resize(n),
      a.O.resize(n);
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& x = c.accelerometers[i];
    a.channel.push_back(x.channel);
    a.Svers.row(i) = x.axis.transpose();
    a.S.row(i) = x.sensitivity * x.axis.transpose();
    a.Smod[i] = x.sensitivity;
    a.pacc1.row(i) = x.position_mm.transpose();
    a.O[i] = x.offset;
  }
  g.S.resize(ng, 3), g.Svers.resize(ng, 3), g.Smod.resize(ng), g.O.resize(ng);
  for (int j = 0; j < ng; ++j) {
    const GyroscopeCalibration& x = c.gyroscopes[j];
    g.channel.push_back(x.channel);
    g.Svers.row(j) = x.axis.transpose();
    g.S.row(j) = x.sensitivity * x.axis.transpose();
    g.Smod[j] = x.sensitivity;
    g.O[j] = x.offset;
  }

  // matio writes by name, into the temporary of `out`; Finish then fsyncs it.
  {
    mat_t* raw = Mat_CreateVer(out->temp_path().c_str(),
                               "SHCT helmet calibration (clusters A and G)", MAT_FT_MAT5);
    if (raw == nullptr) {
      const std::string why = std::strerror(errno);
      out->Abandon();
      return Status::FileError(out->path() + ": cannot create the output file (" + why +
                               ")");
    }
    VarPtr va = ClusterStruct("A", a, true);
    VarPtr vg = ClusterStruct("G", g, false);
    VarPtr grav(DoubleMatrix("gravity_mm_s2", 1, 1, &c.gravity_mm_s2));
    const char* failed = nullptr;
    int error = 0;
    if (va == nullptr || vg == nullptr || grav == nullptr) {
      failed = "Mat_VarCreate";
    } else if (Mat_VarWrite(raw, va.get(), MAT_COMPRESSION_NONE) != 0 ||
               Mat_VarWrite(raw, vg.get(), MAT_COMPRESSION_NONE) != 0 ||
               Mat_VarWrite(raw, grav.get(), MAT_COMPRESSION_NONE) != 0) {
      failed = "Mat_VarWrite";
      error = errno;
    }
    errno = 0;
    // matio 1.5 writes through stdio: a full disk may only show here, in its fclose.
    if (Mat_Close(raw) != 0 && failed == nullptr) {
      failed = "Mat_Close";
      error = errno;
    }
    if (failed != nullptr) {
      out->Abandon();
      return Status::Error(out->path() + ": writing the .mat file failed (" + failed +
                           (error != 0 ? std::string(": ") + std::strerror(error) : "") +
                           "); not written");
    }
  }
  // matio 1.5 does not check every fwrite: the file must be whole (every element as
  // long as its tag says, the 3 variables A, G, gravity_mm_s2) and read back to the
  // same channels and g₀, so a short write (full disk, EFBIG) cannot pass.
  StatusOr<MatFileExtent> extent = MeasureMatFile(out->temp_path());
  std::string why;
  if (!extent.ok()) {
    why = extent.status().message();
  } else if (extent->truncated) {
    why = "cut short: " + std::to_string(extent->file_bytes) +
          " bytes written, variable " + std::to_string(extent->elements + 1) +
          " ends at byte " + std::to_string(extent->needed_bytes) + "; disk full?";
  } else if (extent->elements != 3) {
    why = std::to_string(extent->elements) + " of 3 variables written; disk full?";
  }
  const Status whole = why.empty() ? Status::Ok() : Status::Error(why);
  StatusOr<Calibration> back =
      whole.ok() ? ReadCalibrationMat(out->temp_path()) : StatusOr<Calibration>(whole);
  bool same = back.ok() && back->gravity_mm_s2 == c.gravity_mm_s2 &&
              back->accelerometers.size() == c.accelerometers.size() &&
              back->gyroscopes.size() == c.gyroscopes.size();
  for (size_t i = 0; same && i < c.accelerometers.size(); ++i)
    same = back->accelerometers[i].channel == c.accelerometers[i].channel;
  for (size_t j = 0; same && j < c.gyroscopes.size(); ++j)
    same = back->gyroscopes[j].channel == c.gyroscopes[j].channel;
  if (!same) {
    out->Abandon();
    if (why.empty()) {
      why = back.ok() ? "it reads back with other channels or g\u2080"
                      : back.status().message();
    }
    return Status::Error(out->path() + ": writing the .mat file failed (" + why +
                         "); not written");
  }
  return out->Finish();
}

Status WriteCalibrationMat(const std::string& path, const Calibration& c) {
  AtomicOutputFile out;
  SHCT_RETURN_IF_ERROR(out.Open(path));
  SHCT_RETURN_IF_ERROR(PrepareCalibrationMat(&out, c));
  return out.Commit();
}

StatusOr<Calibration> ReadCalibrationMat(const std::string& path) {
  {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return SystemFileError(path, "cannot open");
    std::fclose(f);
  }
  SHCT_RETURN_IF_ERROR(CheckMatFileNotTruncated(path));
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (mat == nullptr) {
    return InputError(path,
                      "expected a MATLAB .mat file (v5, v7 or v7.3), cannot read it");
  }
  Calibration c;
  VarPtr va(Mat_VarRead(mat.get(), "A"));
  Mat_Rewind(mat.get());
  VarPtr vg(Mat_VarRead(mat.get(), "G"));
  Mat_Rewind(mat.get());
  VarPtr grav(Mat_VarRead(mat.get(), "gravity_mm_s2"));
  if (va == nullptr && vg == nullptr) {
    return InputError(path, "expected a struct A (accelerometers) and/or G (gyroscopes)");
  }
  if (va != nullptr) {
    Cluster a;
    SHCT_RETURN_IF_ERROR(ReadCluster(path, "A", va.get(), true, &a));
    for (size_t i = 0; i < a.channel.size(); ++i) {
      AccelerometerCalibration x;
      x.channel = a.channel[i];
      x.sensitivity = a.Smod[i];
      x.axis = a.Svers.row(i).transpose();
      x.offset = a.O[i];
      x.position_mm = a.pacc1.row(i).transpose();
      c.accelerometers.push_back(x);
    }
  }
  if (vg != nullptr) {
    Cluster g;
    SHCT_RETURN_IF_ERROR(ReadCluster(path, "G", vg.get(), false, &g));
    for (size_t j = 0; j < g.channel.size(); ++j) {
      GyroscopeCalibration x;
      x.channel = g.channel[j];
      x.sensitivity = g.Smod[j];
      x.axis = g.Svers.row(j).transpose();
      x.offset = g.O[j];
      c.gyroscopes.push_back(x);
    }
  }
  if (grav != nullptr) {
    int one = 1;
    Eigen::MatrixXd value;
    SHCT_RETURN_IF_ERROR(
        ReadMatrix(path, "gravity_mm_s2", grav.get(), &one, 1, true, &value));
    c.gravity_mm_s2 = value(0, 0);
  }
  // The JSON reader's checks (names, duplicates, S > 0, unit axes, g₀ > 0) and its
  // normalisation of the axes.
  return CalibrationFromJson(CalibrationToJson(c), path);
}

}  // namespace shct
