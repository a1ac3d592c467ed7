// Rig description YAML (SPEC §4.2, §5.3).

#include "records/rig_yaml.h"

#include <Eigen/Dense>
#include <cmath>
#include <map>

#include "core/format.h"
#include "core/trial.h"
#include "io/atomic_file.h"
#include "records/yaml_util.h"

namespace shct {
namespace {

using yaml_io::Field;
using yaml_io::FieldError;
using yaml_io::MapFields;

std::string Num(double v) { return internal::FormatNumber(v); }

// An optional 1-σ of the description (issue 18): absent = `fallback`; present, a
// finite number >= 0 (> 0 with `positive`), else "file:line:col: key: expected ...".
Status ReadStd(const std::string& file,
               const MapFields& m,
               const std::string& key,
               const std::string& unit,
               double* out,
               bool positive = false) {
  std::optional<Field> f = m.Get(key);
  if (!f) return Status::Ok();
  SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *f, out));
  if (positive ? !(*out > 0.0) : !(*out >= 0.0)) {
    return FieldError(file, *f,
                      std::string("expected ") +
                          (positive ? "a value > 0" : "a 1-sigma >= 0") + " (" + unit +
                          "), got " + Num(*out));
  }
  return Status::Ok();
}

Status ReadJoint(const std::string& file,
                 const Field& entry,
                 std::map<std::string, int>* encoder_lines,
                 RevoluteJoint* joint) {
  StatusOr<MapFields> m = MapFields::Of(file, entry);
  if (!m.ok()) return m.status();

  StatusOr<Field> axis = m->Require("axis");
  if (!axis.ok()) return axis.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(file, *axis, &joint->axis));
  const double norm = joint->axis.norm();
  if (!(norm > 0.0)) return FieldError(file, *axis, "expected a unit vector, got zero");
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > kRigUnitTolerance) {
    return FieldError(
        file, *axis,
        "expected a unit vector (|axis| within 1e-6 of 1), got |axis| = " + Num(norm));
  }
  joint->axis /= norm;

  StatusOr<Field> point = m->Require("point_mm");
  if (!point.ok()) return point.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(file, *point, &joint->point_mm));

  StatusOr<Field> encoder = m->Require("encoder");
  if (!encoder.ok()) return encoder.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *encoder, &joint->encoder));
  if (ClassifyColumn(joint->encoder) != ColumnClass::kEncoder) {
    return FieldError(
        file, *encoder,
        "expected an encoder column name enc_<N>, got '" + joint->encoder + "'");
  }
  auto [it, inserted] = encoder_lines->emplace(joint->encoder, encoder->mark.line + 1);
  if (!inserted) {
    return FieldError(file, *encoder,
                      "encoder '" + joint->encoder +
                          "' already used by the joint at line " +
                          std::to_string(it->second));
  }

  joint->zero_deg = 0.0;
  if (std::optional<Field> zero = m->Get("zero_deg")) {
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *zero, &joint->zero_deg));
  }
  SHCT_RETURN_IF_ERROR(ReadStd(file, *m, "axis_std_deg", "deg", &joint->axis_std_deg));
  SHCT_RETURN_IF_ERROR(ReadStd(file, *m, "point_std_mm", "mm", &joint->point_std_mm));
  SHCT_RETURN_IF_ERROR(ReadStd(file, *m, "zero_std_deg", "deg", &joint->zero_std_deg));
  if (m->Get("resolution_deg")) {
    double q = 0.0;
    SHCT_RETURN_IF_ERROR(
        ReadStd(file, *m, "resolution_deg", "deg per count", &q, /*positive=*/true));
    joint->resolution_deg = q;
  }
  return Status::Ok();
}

Status ReadMount(const std::string& file, const Field& field, RigMount* mount) {
  StatusOr<MapFields> m = MapFields::Of(file, field);
  if (!m.ok()) return m.status();
  StatusOr<Field> rotation = m->Require("rotation");
  if (!rotation.ok()) return rotation.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToMatrix3(file, *rotation, &mount->rotation));
  const double orthonormality =
      (mount->rotation.transpose() * mount->rotation - Eigen::Matrix3d::Identity())
          .cwiseAbs()
          .maxCoeff();
  if (!(orthonormality <= kRigUnitTolerance)) {
    return FieldError(file, *rotation,
                      "expected a rotation matrix (orthonormal within 1e-6), got max "
                      "|R^T R - I| = " +
                          Num(orthonormality));
  }
  const double det = mount->rotation.determinant();
  if (!(std::abs(det - 1.0) <= kRigUnitTolerance)) {
    return FieldError(file, *rotation,
                      "expected a rotation matrix (det +1), got det = " + Num(det) +
                          (det < 0 ? " (a reflection)" : ""));
  }
  StatusOr<Field> origin = m->Require("origin_mm");
  if (!origin.ok()) return origin.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(file, *origin, &mount->origin_mm));
  SHCT_RETURN_IF_ERROR(
      ReadStd(file, *m, "rotation_std_deg", "deg", &mount->rotation_std_deg));
  return ReadStd(file, *m, "origin_std_mm", "mm", &mount->origin_std_mm);
}

StatusOr<RigDescription> ParseImpl(std::string_view text, const std::string& file) {
  StatusOr<Field> doc = yaml_io::LoadDocument(text, file);
  if (!doc.ok()) return doc.status();
  StatusOr<MapFields> top = MapFields::Of(file, *doc);
  if (!top.ok()) return top.status();

  RigDescription rig;
  rig.path = file;
  if (std::optional<Field> g = top->Get("gravity_mm_s2")) {
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *g, &rig.gravity_mm_s2));
    rig.gravity_line = g->mark.line + 1;
    if (!(rig.gravity_mm_s2 > 0.0)) {
      return FieldError(file, *g,
                        "expected a positive magnitude of gravity (mm/s^2), got " +
                            Num(rig.gravity_mm_s2));
    }
  }

  SHCT_RETURN_IF_ERROR(
      ReadStd(file, *top, "gravity_std_mm_s2", "mm/s^2", &rig.gravity_std_mm_s2));

  StatusOr<Field> joints = top->Require("joints");
  if (!joints.ok()) return joints.status();
  std::vector<Field> entries;
  SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(file, *joints, &entries));
  std::map<std::string, int> encoder_lines;
  for (const Field& entry : entries) {
    RevoluteJoint joint;
    SHCT_RETURN_IF_ERROR(ReadJoint(file, entry, &encoder_lines, &joint));
    rig.joints.push_back(joint);
  }

  StatusOr<Field> mount = top->Require("mount");
  if (!mount.ok()) return mount.status();
  SHCT_RETURN_IF_ERROR(ReadMount(file, *mount, &rig.mount));
  return rig;
}

}  // namespace

StatusOr<RigDescription> ParseRigYaml(std::string_view text, const std::string& name) {
  return yaml_io::Guarded<RigDescription>(name, "rig description",
                                          [&] { return ParseImpl(text, name); });
}

StatusOr<RigDescription> ReadRigYaml(const std::string& path) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseRigYaml(*text, path);
}

Status WriteRigYaml(const std::string& path, const RigDescription& rig) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "gravity_mm_s2" << YAML::Value << Num(rig.gravity_mm_s2);
  if (rig.gravity_std_mm_s2 != 0.0)
    out << YAML::Key << "gravity_std_mm_s2" << YAML::Value << Num(rig.gravity_std_mm_s2);
  out << YAML::Key << "joints" << YAML::Value;
  if (rig.joints.empty()) out << YAML::Flow;
  out << YAML::BeginSeq;
  for (const RevoluteJoint& j : rig.joints) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "axis" << YAML::Value;
    yaml_io::EmitVector3(out, j.axis);
    out << YAML::Key << "point_mm" << YAML::Value;
    yaml_io::EmitVector3(out, j.point_mm);
    out << YAML::Key << "encoder" << YAML::Value << j.encoder;
    out << YAML::Key << "zero_deg" << YAML::Value << Num(j.zero_deg);
    // The 1-σ only when stated (a file without them reads back the same).
    if (j.axis_std_deg != 0.0)
      out << YAML::Key << "axis_std_deg" << YAML::Value << Num(j.axis_std_deg);
    if (j.point_std_mm != 0.0)
      out << YAML::Key << "point_std_mm" << YAML::Value << Num(j.point_std_mm);
    if (j.zero_std_deg != 0.0)
      out << YAML::Key << "zero_std_deg" << YAML::Value << Num(j.zero_std_deg);
    if (j.resolution_deg)
      out << YAML::Key << "resolution_deg" << YAML::Value << Num(*j.resolution_deg);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "mount" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rotation" << YAML::Value;
  yaml_io::EmitMatrix3(out, rig.mount.rotation);
  out << YAML::Key << "origin_mm" << YAML::Value;
  yaml_io::EmitVector3(out, rig.mount.origin_mm);
  if (rig.mount.rotation_std_deg != 0.0)
    out << YAML::Key << "rotation_std_deg" << YAML::Value
        << Num(rig.mount.rotation_std_deg);
  if (rig.mount.origin_std_mm != 0.0)
    out << YAML::Key << "origin_std_mm" << YAML::Value << Num(rig.mount.origin_std_mm);
  out << YAML::EndMap;
  out << YAML::EndMap;

  StatusOr<std::string> text = yaml_io::EmittedText(path, out);
  if (!text.ok()) return text.status();
  StatusOr<RigDescription> check = ParseRigYaml(*text, path);
  if (!check.ok()) {
    return Status::Error(path + ": refusing to write an invalid rig description (" +
                         check.status().message() + ")");
  }
  return WriteFileAtomically(path, *text);
}

}  // namespace shct
