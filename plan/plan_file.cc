// The campaign plan's file (plan/plan_file.h).
#include "plan/plan_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/format.h"
#include "core/units.h"
#include "io/atomic_file.h"
#include "records/yaml_util.h"
#include "sim/campaign.h"

namespace shct::plan {
namespace {

using yaml_io::Field;
using yaml_io::FieldError;
using yaml_io::MapFields;

std::string Num(double v) { return internal::FormatNumber(v); }

std::string Where(const std::string& file, const Field& f) {
  return file + ":" + std::to_string(f.mark.line + 1) + ":" +
         std::to_string(f.mark.column + 1);
}

// The reader of one mapping: each key read into its field or refused; unknown keys are
// refused too (a misspelt key would silently keep the default, and a plan is short).
class Section {
 public:
  static StatusOr<Section> Of(const std::string& file, const Field& field) {
    StatusOr<MapFields> m = MapFields::Of(file, field);
    if (!m.ok()) return m.status();
    return Section(file, std::move(m).value());
  }
  const std::string& file() const { return file_; }
  const Field& self() const { return m_.self(); }

  // A number > 0 (positive), >= 0 (non_negative) or any finite one.
  enum Sign { kAny, kPositive, kNonNegative };
  Status Number(const std::string& key, double* out, Sign sign = kAny) {
    std::optional<Field> f = Take(key);
    if (!f) return Status::Ok();
    double v = 0.0;
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file_, *f, &v));
    if (sign == kPositive && !(v > 0.0))
      return FieldError(file_, *f, "expected a value > 0, got " + Num(v));
    if (sign == kNonNegative && !(v >= 0.0))
      return FieldError(file_, *f, "expected a value >= 0, got " + Num(v));
    *out = v;
    return Status::Ok();
  }
  Status Integer(const std::string& key, int* out, int lo, int hi) {
    std::optional<Field> f = Take(key);
    if (!f) return Status::Ok();
    double v = 0.0;
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file_, *f, &v));
    if (v != std::floor(v) || v < lo || v > hi)
      return FieldError(file_, *f,
                        "expected a whole number in [" + std::to_string(lo) + ", " +
                            std::to_string(hi) + "], got " + Num(v));
    *out = static_cast<int>(v);
    return Status::Ok();
  }
  Status Vector(const std::string& key, Eigen::Vector3d* out) {
    std::optional<Field> f = Take(key);
    if (!f) return Status::Ok();
    return yaml_io::ToVector3(file_, *f, out);
  }
  Status Bool(const std::string& key, bool* out) {
    std::optional<Field> f = Take(key);
    if (!f) return Status::Ok();
    if (!f->node.IsScalar() ||
        (f->node.Scalar() != "true" && f->node.Scalar() != "false"))
      return FieldError(file_, *f, "expected true or false");
    *out = f->node.Scalar() == "true";
    return Status::Ok();
  }
  // A sub-mapping read by `read` (absent: nothing).
  Status Sub(const std::string& key, const std::function<Status(Section*)>& read) {
    std::optional<Field> f = Take(key);
    if (!f) return Status::Ok();
    StatusOr<Section> s = Of(file_, *f);
    if (!s.ok()) return s.status();
    SHCT_RETURN_IF_ERROR(read(&*s));
    return s->Done();
  }
  std::optional<Field> Take(const std::string& key) {
    std::optional<Field> f = m_.Get(key);
    if (f) taken_.push_back(key);
    return f;
  }
  // Every key read: an unknown one is refused naming it.
  Status Done() const {
    for (const auto& [key, f] : m_.fields()) {
      bool known = false;
      for (const std::string& k : taken_) known = known || k == key;
      if (!known)
        return FieldError(file_, f,
                          "unknown key '" + key +
                              "' (docs/data-contract.md "
                              "§15 lists the keys)");
    }
    return Status::Ok();
  }

 private:
  Section(std::string file, MapFields m) : file_(std::move(file)), m_(std::move(m)) {}
  std::string file_;
  MapFields m_;
  std::vector<std::string> taken_;
};

Status ReadMultiSine(Section* s, sim::MultiSine* out) {
  SHCT_RETURN_IF_ERROR(s->Number("offset_deg", &out->offset_deg));
  SHCT_RETURN_IF_ERROR(s->Number("fade_s", &out->fade_s, Section::kNonNegative));
  if (std::optional<Field> c = s->Take("components")) {
    std::vector<Field> items;
    SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(s->file(), *c, &items));
    out->components.clear();
    for (const Field& item : items) {
      StatusOr<Section> cs = Section::Of(s->file(), item);
      if (!cs.ok()) return cs.status();
      sim::Sinusoid sine;
      SHCT_RETURN_IF_ERROR(cs->Number("amplitude_deg", &sine.amplitude_deg));
      SHCT_RETURN_IF_ERROR(
          cs->Number("frequency_hz", &sine.frequency_hz, Section::kPositive));
      SHCT_RETURN_IF_ERROR(cs->Number("phase_rad", &sine.phase_rad));
      SHCT_RETURN_IF_ERROR(cs->Done());
      out->components.push_back(sine);
    }
  }
  return Status::Ok();
}

Status ReadDpMotion(Section* s,
                    double* duration_s,
                    std::pair<sim::MultiSine, sim::MultiSine>* motion) {
  SHCT_RETURN_IF_ERROR(s->Number("duration_s", duration_s, Section::kPositive));
  SHCT_RETURN_IF_ERROR(
      s->Sub("axis1", [&](Section* a) { return ReadMultiSine(a, &motion->first); }));
  return s->Sub("axis2", [&](Section* a) { return ReadMultiSine(a, &motion->second); });
}

Status ReadHelmet(Section* s, sim::TruthOptions* t) {
  SHCT_RETURN_IF_ERROR(
      s->Number("acc_sensitivity_v_per_mm_s2", &t->acc_sensitivity, Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Number("acc_offset_v", &t->acc_offset_v));
  SHCT_RETURN_IF_ERROR(s->Integer("gyroscopes", &t->gyroscopes, 0, 3));
  SHCT_RETURN_IF_ERROR(s->Number("gyro_sensitivity_v_per_rad_s", &t->gyro_sensitivity,
                                 Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Number("gyro_offset_v", &t->gyro_offset_v));
  if (std::optional<Field> f = s->Take("sites")) {
    std::vector<Field> items;
    SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(s->file(), *f, &items));
    t->sites.clear();
    for (const Field& item : items) {
      StatusOr<Section> ss = Section::Of(s->file(), item);
      if (!ss.ok()) return ss.status();
      sim::SiteSpec site;
      std::optional<Field> name = ss->Take("name");
      if (!name) return FieldError(s->file(), item, "missing required key 'name'");
      SHCT_RETURN_IF_ERROR(yaml_io::ToString(s->file(), *name, &site.name));
      std::optional<Field> centre = ss->Take("centre_mm");
      if (!centre) return FieldError(s->file(), item, "missing required key 'centre_mm'");
      SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(s->file(), *centre, &site.centre_mm));
      std::optional<Field> axes = ss->Take("axes");
      if (!axes) return FieldError(s->file(), item, "missing required key 'axes'");
      std::vector<Field> axis_items;
      SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(s->file(), *axes, &axis_items));
      if (axis_items.empty())
        return FieldError(s->file(), *axes, "expected at least one element axis");
      for (const Field& a : axis_items) {
        Eigen::Vector3d v;
        SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(s->file(), a, &v));
        if (!(v.norm() > 1e-9))
          return FieldError(s->file(), a, "expected a non-zero axis");
        site.nominal_axes.push_back(v);  // normalised when used (sim/options.h)
      }
      SHCT_RETURN_IF_ERROR(ss->Done());
      t->sites.push_back(std::move(site));
    }
    if (t->sites.empty()) return FieldError(s->file(), *f, "expected at least one site");
  }
  if (std::optional<Field> f = s->Take("markers")) {
    std::vector<Field> items;
    SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(s->file(), *f, &items));
    t->markers.clear();
    for (const Field& item : items) {
      StatusOr<Section> ms = Section::Of(s->file(), item);
      if (!ms.ok()) return ms.status();
      sim::MarkerSpec m;
      std::optional<Field> name = ms->Take("name");
      if (!name) return FieldError(s->file(), item, "missing required key 'name'");
      SHCT_RETURN_IF_ERROR(yaml_io::ToString(s->file(), *name, &m.name));
      std::optional<Field> p = ms->Take("position_mm");
      if (!p) return FieldError(s->file(), item, "missing required key 'position_mm'");
      SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(s->file(), *p, &m.position_mm));
      SHCT_RETURN_IF_ERROR(ms->Done());
      t->markers.push_back(std::move(m));
    }
    if (t->markers.size() < 3)
      return FieldError(s->file(), *f, "expected at least 3 helmet markers");
  }
  return Status::Ok();
}

Status ReadRigs(Section* s, sim::TruthOptions* t, RigRange* range) {
  SHCT_RETURN_IF_ERROR(s->Number("axis_height_mm", &t->rig_axis_height_mm));
  SHCT_RETURN_IF_ERROR(s->Number("mp_length_mm", &t->mp_length_mm, Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Number("mp_zero_deg", &t->mp_zero_deg));
  SHCT_RETURN_IF_ERROR(s->Number("dp_arm_mm", &t->dp_arm_mm, Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Number("dp_drop_mm", &t->dp_drop_mm));
  SHCT_RETURN_IF_ERROR(s->Number("dp_slider_mm", &t->dp_slider_mm));
  SHCT_RETURN_IF_ERROR(s->Number("dp_zero1_deg", &t->dp_zero1_deg));
  SHCT_RETURN_IF_ERROR(s->Number("dp_zero2_deg", &t->dp_zero2_deg));
  return s->Sub("range", [&](Section* r) {
    SHCT_RETURN_IF_ERROR(r->Number("mp_max_deg", &range->mp_max_deg, Section::kPositive));
    SHCT_RETURN_IF_ERROR(r->Number("mp_mount_max_tilt_deg", &range->mp_mount_max_tilt_deg,
                                   Section::kNonNegative));
    SHCT_RETURN_IF_ERROR(
        r->Number("dp_axis1_max_deg", &range->dp_axis1_max_deg, Section::kPositive));
    SHCT_RETURN_IF_ERROR(
        r->Number("dp_axis2_max_deg", &range->dp_axis2_max_deg, Section::kPositive));
    return r->Number("max_rate_deg_s", &range->max_rate_deg_s, Section::kPositive);
  });
}

Status ReadNoise(Section* s, sim::NoiseOptions* n) {
  SHCT_RETURN_IF_ERROR(s->Number("acc_noise_v", &n->acc_noise_v, Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Number("gyro_noise_v", &n->gyro_noise_v, Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Integer("adc_bits", &n->adc_bits, 0, 32));
  SHCT_RETURN_IF_ERROR(s->Number("adc_min_v", &n->adc_min_v));
  SHCT_RETURN_IF_ERROR(s->Number("adc_max_v", &n->adc_max_v));
  SHCT_RETURN_IF_ERROR(
      s->Number("marker_noise_mm", &n->marker_noise_mm, Section::kNonNegative));
  return s->Number("encoder_resolution_deg", &n->encoder_resolution_deg,
                   Section::kNonNegative);
}

Status ReadTrials(Section* s, Plan* plan) {
  sim::TruthOptions& t = plan->campaign.truth;
  SHCT_RETURN_IF_ERROR(s->Number("rig_rate_hz", &t.rig_rate_hz, Section::kPositive));
  SHCT_RETURN_IF_ERROR(s->Number("so_rate_hz", &t.so_rate_hz, Section::kPositive));
  const auto sub = [&](const std::string& kind,
                       const std::function<Status(Section*)>& f) {
    return s->Sub(kind, [&](Section* x) {
      plan->locations[kind] = Where(s->file(), x->self());
      return f(x);
    });
  };
  SHCT_RETURN_IF_ERROR(sub("rest", [&](Section* x) {
    return x->Number("duration_s", &t.rest_s, Section::kPositive);
  }));
  SHCT_RETURN_IF_ERROR(sub("so_reference", [&](Section* x) {
    return x->Number("duration_s", &t.so_reference_s, Section::kPositive);
  }));
  SHCT_RETURN_IF_ERROR(sub("so_wand", [&](Section* x) {
    SHCT_RETURN_IF_ERROR(x->Number("duration_s", &t.so_wand_s, Section::kPositive));
    SHCT_RETURN_IF_ERROR(x->Number("cone_deg", &t.wand_cone_deg, Section::kNonNegative));
    return x->Number("precession_hz", &t.wand_precession_hz, Section::kNonNegative);
  }));
  SHCT_RETURN_IF_ERROR(sub("so_motion", [&](Section* x) {
    SHCT_RETURN_IF_ERROR(x->Number("duration_s", &t.so_motion_s, Section::kPositive));
    SHCT_RETURN_IF_ERROR(x->Number("yaw_rate_deg_s", &t.so_motion_yaw_rate_deg_s));
    return x->Number("sway_mm", &t.so_motion_sway_mm, Section::kNonNegative);
  }));
  SHCT_RETURN_IF_ERROR(sub("mp", [&](Section* x) {
    SHCT_RETURN_IF_ERROR(x->Number("duration_s", &t.mp_s, Section::kPositive));
    SHCT_RETURN_IF_ERROR(
        x->Number("amplitude_deg", &t.mp_amplitude_deg, Section::kPositive));
    SHCT_RETURN_IF_ERROR(
        x->Number("frequency_hz", &t.mp_frequency_hz, Section::kPositive));
    SHCT_RETURN_IF_ERROR(x->Bool("free_swing", &plan->campaign.mp_free_swing));
    if (std::optional<Field> f = x->Take("mountings")) {
      std::vector<Field> items;
      SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(x->file(), *f, &items));
      if (items.size() != 2)
        return FieldError(
            x->file(), *f,
            "expected 2 mountings (mp_x, mp_y), got " + std::to_string(items.size()));
      sim::MpMount* mounts[2] = {&t.mp_x_mount, &t.mp_y_mount};
      for (size_t k = 0; k < 2; ++k) {
        StatusOr<Section> ms = Section::Of(x->file(), items[k]);
        if (!ms.ok()) return ms.status();
        sim::MpMount m;
        SHCT_RETURN_IF_ERROR(ms->Number("yaw_deg", &m.yaw_deg));
        SHCT_RETURN_IF_ERROR(ms->Number("pitch_deg", &m.pitch_deg));
        SHCT_RETURN_IF_ERROR(ms->Number("roll_deg", &m.roll_deg));
        SHCT_RETURN_IF_ERROR(ms->Done());
        *mounts[k] = m;
      }
    }
    return Status::Ok();
  }));
  SHCT_RETURN_IF_ERROR(sub("dp_static", [&](Section* x) {
    SHCT_RETURN_IF_ERROR(x->Number("hold_s", &t.dp_static_hold_s, Section::kPositive));
    SHCT_RETURN_IF_ERROR(x->Number("move_s", &t.dp_static_move_s, Section::kPositive));
    if (std::optional<Field> f = x->Take("attitudes")) {
      std::vector<Field> items;
      SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(x->file(), *f, &items));
      t.dp_static_attitudes.clear();
      for (const Field& item : items) {
        std::vector<Field> two;
        SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(x->file(), item, &two));
        if (two.size() != 2)
          return FieldError(x->file(), item, "expected [theta1_deg, theta2_deg]");
        sim::DpAttitude a;
        SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(x->file(), two[0], &a.theta1_deg));
        SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(x->file(), two[1], &a.theta2_deg));
        t.dp_static_attitudes.push_back(a);
      }
      if (t.dp_static_attitudes.size() < 2)
        return FieldError(x->file(), *f, "expected at least 2 attitudes");
    }
    return Status::Ok();
  }));
  SHCT_RETURN_IF_ERROR(sub("dp_dynamic", [&](Section* x) {
    return ReadDpMotion(x, &t.dp_dynamic_s, &t.dp_dynamic);
  }));
  return sub("dp_verify",
             [&](Section* x) { return ReadDpMotion(x, &t.dp_verify_s, &t.dp_verify); });
}

// session_trials: [{session: N, trials: {...}}] (plan_file.h): each session's trials
// start from the plan's `trials` and take the keys given.
Status ReadSessionTrials(const std::string& path, const Field& f, Plan* plan) {
  std::vector<Field> items;
  SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(path, f, &items));
  sim::CampaignOptions& c = plan->campaign;
  if (c.sessions < 2)
    return FieldError(path, f, "expected sessions >= 2 (session 1 records `trials`)");
  for (const Field& item : items) {
    StatusOr<Section> is = Section::Of(path, item);
    if (!is.ok()) return is.status();
    std::optional<Field> n = is->Take("session");
    if (!n) return FieldError(path, item, "missing required key 'session'");
    double v = 0.0;
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(path, *n, &v));
    if (v != std::floor(v) || v < 2 || v > c.sessions)
      return FieldError(path, *n,
                        "expected a session number in [2, " + std::to_string(c.sessions) +
                            "] (session 1 records `trials`), got " + Num(v));
    const int session = static_cast<int>(v);
    if (static_cast<size_t>(session) <= c.session_trials.size() &&
        c.session_trials[session - 1])
      return FieldError(path, *n, "session " + std::to_string(session) + " given twice");
    Plan one;
    one.path = path;
    one.campaign = c;  // the plan's trials, then the keys given
    one.campaign.session_trials.clear();
    SHCT_RETURN_IF_ERROR(
        is->Sub("trials", [&](Section* x) { return ReadTrials(x, &one); }));
    SHCT_RETURN_IF_ERROR(is->Done());
    const sim::TruthOptions& t = one.campaign.truth;
    if (one.campaign.mp_free_swing != c.mp_free_swing ||
        !(t.mp_x_mount == c.truth.mp_x_mount) || !(t.mp_y_mount == c.truth.mp_y_mount))
      return FieldError(path, item,
                        "the MP's mountings and free_swing are the shared rigs': they "
                        "cannot differ per session");
    for (const auto& [kind, where] : one.locations)
      plan->locations["session " + std::to_string(session) + " " + kind] = where;
    if (c.session_trials.size() < static_cast<size_t>(session))
      c.session_trials.resize(session);
    c.session_trials[session - 1] = t;
  }
  return Status::Ok();
}

Status ReadReference(Section* s, ReferenceMotion* r) {
  SHCT_RETURN_IF_ERROR(s->Vector("omega_rad_s", &r->omega_rad_s));
  SHCT_RETURN_IF_ERROR(s->Vector("omegadot_rad_s2", &r->omegadot_rad_s2));
  SHCT_RETURN_IF_ERROR(s->Vector("a0_minus_g_mm_s2", &r->a0_minus_g_mm_s2));
  if (std::optional<Field> f = s->Take("point_mm")) {
    Eigen::Vector3d p;
    SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(s->file(), *f, &p));
    r->point_mm = p;
  }
  return Status::Ok();
}

// The largest |θ| and |θ̇| a multi-sine reaches (offset + Σ|A|, Σ 2π f |A|).
double MaxAngle(const sim::MultiSine& m) {
  double a = std::abs(m.offset_deg);
  for (const sim::Sinusoid& s : m.components) a += std::abs(s.amplitude_deg);
  return a;
}
double MaxRate(const sim::MultiSine& m) {
  double r = 0.0;
  for (const sim::Sinusoid& s : m.components)
    r += 2.0 * kPi * s.frequency_hz * std::abs(s.amplitude_deg);
  return r;
}

}  // namespace

double MountTiltDeg(const sim::MpMount& m) {
  const double c = std::clamp(sim::MpMountRotation(m)(2, 2), -1.0, 1.0);
  return std::acos(c) / kDegToRad;
}

namespace {

void Line(std::ostringstream& o, int indent, const std::string& key, double v) {
  o << std::string(indent, ' ') << key << ": " << Num(v) << "\n";
}
std::string Vec(const Eigen::Vector3d& v) {
  return "[" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + "]";
}
void WriteMultiSine(std::ostringstream& o,
                    const std::string& key,
                    const sim::MultiSine& m) {
  o << "    " << key << ":\n";
  Line(o, 6, "offset_deg", m.offset_deg);
  Line(o, 6, "fade_s", m.fade_s);
  o << "      components:\n";
  for (const sim::Sinusoid& s : m.components)
    o << "        - {amplitude_deg: " << Num(s.amplitude_deg)
      << ", frequency_hz: " << Num(s.frequency_hz) << ", phase_rad: " << Num(s.phase_rad)
      << "}\n";
  if (m.components.empty()) o << "        []\n";
}

// A session's trials as the `trials` section's keys, in JSON (a YAML flow mapping;
// nlohmann writes doubles to round-trip).
nlohmann::ordered_json TrialsJson(const sim::TruthOptions& t) {
  using J = nlohmann::ordered_json;
  const auto sine = [](const sim::MultiSine& m) {
    J c = J::array();
    for (const sim::Sinusoid& x : m.components)
      c.push_back({{"amplitude_deg", x.amplitude_deg},
                   {"frequency_hz", x.frequency_hz},
                   {"phase_rad", x.phase_rad}});
    return J{{"offset_deg", m.offset_deg}, {"fade_s", m.fade_s}, {"components", c}};
  };
  J j;
  j["rig_rate_hz"] = t.rig_rate_hz;
  j["so_rate_hz"] = t.so_rate_hz;
  j["rest"] = {{"duration_s", t.rest_s}};
  j["so_reference"] = {{"duration_s", t.so_reference_s}};
  j["so_wand"] = {{"duration_s", t.so_wand_s},
                  {"cone_deg", t.wand_cone_deg},
                  {"precession_hz", t.wand_precession_hz}};
  j["so_motion"] = {{"duration_s", t.so_motion_s},
                    {"yaw_rate_deg_s", t.so_motion_yaw_rate_deg_s},
                    {"sway_mm", t.so_motion_sway_mm}};
  j["mp"] = {{"duration_s", t.mp_s},
             {"amplitude_deg", t.mp_amplitude_deg},
             {"frequency_hz", t.mp_frequency_hz}};
  J att = J::array();
  for (const sim::DpAttitude& a : t.dp_static_attitudes)
    att.push_back({a.theta1_deg, a.theta2_deg});
  j["dp_static"] = {
      {"hold_s", t.dp_static_hold_s}, {"move_s", t.dp_static_move_s}, {"attitudes", att}};
  j["dp_dynamic"] = {{"duration_s", t.dp_dynamic_s},
                     {"axis1", sine(t.dp_dynamic.first)},
                     {"axis2", sine(t.dp_dynamic.second)}};
  j["dp_verify"] = {{"duration_s", t.dp_verify_s},
                    {"axis1", sine(t.dp_verify.first)},
                    {"axis2", sine(t.dp_verify.second)}};
  return j;
}

}  // namespace

Plan DefaultPlan() { return Plan(); }

StatusOr<Plan> ParsePlanYaml(const std::string& text, const std::string& path) {
  return yaml_io::Guarded<Plan>(path, "campaign plan", [&]() -> StatusOr<Plan> {
    StatusOr<Field> doc = yaml_io::LoadDocument(text, path);
    if (!doc.ok()) return doc.status();
    StatusOr<Section> top = Section::Of(path, *doc);
    if (!top.ok()) return top.status();
    Plan plan;
    plan.path = path;
    std::optional<Field> format = top->Take("format");
    if (!format)
      return FieldError(
          path, top->self(),
          std::string("missing required key 'format' (") + kPlanFormat + ")");
    std::string f;
    SHCT_RETURN_IF_ERROR(yaml_io::ToString(path, *format, &f));
    if (f != kPlanFormat)
      return FieldError(path, *format,
                        std::string("expected ") + kPlanFormat + ", got '" + f + "'");
    sim::CampaignOptions& c = plan.campaign;
    SHCT_RETURN_IF_ERROR(top->Integer("sessions", &c.sessions, 1, 99));
    SHCT_RETURN_IF_ERROR(
        top->Number("duration_scale", &c.duration_scale, Section::kPositive));
    int seed = static_cast<int>(c.seed);
    SHCT_RETURN_IF_ERROR(top->Integer("seed", &seed, 0, 2000000000));
    c.seed = static_cast<uint64_t>(seed);
    SHCT_RETURN_IF_ERROR(
        top->Sub("helmet", [&](Section* s) { return ReadHelmet(s, &c.truth); }));
    SHCT_RETURN_IF_ERROR(
        top->Sub("rigs", [&](Section* s) { return ReadRigs(s, &c.truth, &plan.range); }));
    SHCT_RETURN_IF_ERROR(
        top->Sub("noise", [&](Section* s) { return ReadNoise(s, &c.noise); }));
    SHCT_RETURN_IF_ERROR(
        top->Sub("trials", [&](Section* s) { return ReadTrials(s, &plan); }));
    if (std::optional<Field> f = top->Take("session_trials"))
      SHCT_RETURN_IF_ERROR(ReadSessionTrials(path, *f, &plan));
    SHCT_RETURN_IF_ERROR(top->Sub("reference_motion", [&](Section* s) {
      return ReadReference(s, &plan.reference);
    }));
    SHCT_RETURN_IF_ERROR(top->Done());
    if (const Status s = c.Check(); !s.ok())
      return InputError(
          path, "the plan is not a campaign the simulator can record: " + s.message());
    SHCT_RETURN_IF_ERROR(CheckPlanMotions(plan));
    return plan;
  });
}

StatusOr<Plan> ReadPlanYaml(const std::string& path) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParsePlanYaml(*text, path);
}

namespace {

// The motions of one set of trials (`t`: the plan's `trials` or a session's own): the
// locations looked up under `prefix` + kind, the trials named kind + `suffix`.
Status CheckTrialMotions(const Plan& plan,
                         const sim::TruthOptions& t,
                         const std::string& prefix,
                         const std::string& suffix) {
  const auto Num = [](double v) {  // 4 significant digits in messages
    char b[32];
    std::snprintf(b, sizeof(b), "%.4g", v);
    return std::string(b);
  };
  const RigRange& r = plan.range;
  // `section`: the plan's section of the trial (its location), `trial` the trial named.
  const auto refuse_trial = [&](const std::string& section, const std::string& trial,
                                const std::string& what) {
    auto it = plan.locations.find(prefix + section);
    const std::string where = it != plan.locations.end()
                                  ? it->second
                                  : (plan.path.empty() ? std::string("plan") : plan.path);
    return Status::Error(where + ": trial " + trial + suffix + ": " + what);
  };
  const auto refuse = [&](const std::string& kind, const std::string& what) {
    return refuse_trial(kind, kind, what);
  };
  const double mp_angle =
      plan.campaign.mp_free_swing ? t.mp_free_swing_amplitude_deg : t.mp_amplitude_deg;
  if (mp_angle > r.mp_max_deg)
    return refuse("mp", "swings to " + Num(mp_angle) +
                            " deg, beyond the rig's range mp_max_deg " +
                            Num(r.mp_max_deg));
  const std::pair<const char*, const sim::MpMount*> mounts[] = {{"mp_x", &t.mp_x_mount},
                                                                {"mp_y", &t.mp_y_mount}};
  for (const auto& [name, m] : mounts) {
    const double tilt = MountTiltDeg(*m);
    if (tilt > r.mp_mount_max_tilt_deg + 1e-9)
      return refuse_trial("mp", name,
                          "mounted with {H} z " + Num(tilt) +
                              " deg off the vertical, beyond the rig's "
                              "mp_mount_max_tilt_deg " +
                              Num(r.mp_mount_max_tilt_deg));
  }
  const double mp_rate = 2.0 * kPi * t.mp_frequency_hz * t.mp_amplitude_deg;
  if (!plan.campaign.mp_free_swing && mp_rate > r.max_rate_deg_s)
    return refuse("mp", "reaches " + Num(mp_rate) +
                            " deg/s, beyond the rig's max_rate_deg_s " +
                            Num(r.max_rate_deg_s));
  for (size_t k = 0; k < t.dp_static_attitudes.size(); ++k) {
    const sim::DpAttitude& a = t.dp_static_attitudes[k];
    if (std::abs(a.theta1_deg) > r.dp_axis1_max_deg ||
        std::abs(a.theta2_deg) > r.dp_axis2_max_deg)
      return refuse("dp_static",
                    "attitude " + std::to_string(k) + " [" + Num(a.theta1_deg) + ", " +
                        Num(a.theta2_deg) +
                        "] deg is beyond the rig's range (dp_axis1_max_deg " +
                        Num(r.dp_axis1_max_deg) + ", dp_axis2_max_deg " +
                        Num(r.dp_axis2_max_deg) + ")");
  }
  const std::pair<std::string, const std::pair<sim::MultiSine, sim::MultiSine>*> dyn[] = {
      {"dp_dynamic", &t.dp_dynamic}, {"dp_verify", &t.dp_verify}};
  for (const auto& [kind, m] : dyn) {
    const double a1 = MaxAngle(m->first), a2 = MaxAngle(m->second);
    if (a1 > r.dp_axis1_max_deg)
      return refuse(kind, "axis 1 reaches " + Num(a1) +
                              " deg, beyond the rig's dp_axis1_max_deg " +
                              Num(r.dp_axis1_max_deg));
    if (a2 > r.dp_axis2_max_deg)
      return refuse(kind, "axis 2 reaches " + Num(a2) +
                              " deg, beyond the rig's dp_axis2_max_deg " +
                              Num(r.dp_axis2_max_deg));
    const double w = std::max(MaxRate(m->first), MaxRate(m->second));
    if (w > r.max_rate_deg_s)
      return refuse(kind, "a joint reaches " + Num(w) +
                              " deg/s, beyond the rig's max_rate_deg_s " +
                              Num(r.max_rate_deg_s));
  }
  return Status::Ok();
}

}  // namespace

Status CheckPlanMotions(const Plan& plan) {
  SHCT_RETURN_IF_ERROR(CheckTrialMotions(plan, plan.campaign.truth, "", ""));
  const auto& st = plan.campaign.session_trials;
  for (size_t k = 0; k < st.size(); ++k)
    if (st[k]) {
      const std::string n = std::to_string(k + 1);
      SHCT_RETURN_IF_ERROR(
          CheckTrialMotions(plan, *st[k], "session " + n + " ", " (session " + n + ")"));
    }
  return Status::Ok();
}

std::string PlanYamlText(const Plan& plan) {
  const sim::CampaignOptions& c = plan.campaign;
  const sim::TruthOptions& t = c.truth;
  const sim::NoiseOptions& n = c.noise;
  std::ostringstream o;
  o << "# Campaign plan (docs/data-contract.md §15); `shct plan "
       "--plan=THIS` predicts its sigma.\n";
  o << "format: " << kPlanFormat << "\n";
  o << "sessions: " << c.sessions << "\n";
  o << "seed: " << c.seed << "\n";
  if (c.duration_scale != 1.0) o << "duration_scale: " << Num(c.duration_scale) << "\n";
  o << "helmet:\n";
  Line(o, 2, "acc_sensitivity_v_per_mm_s2", t.acc_sensitivity);
  Line(o, 2, "acc_offset_v", t.acc_offset_v);
  o << "  gyroscopes: " << t.gyroscopes << "\n";
  Line(o, 2, "gyro_sensitivity_v_per_rad_s", t.gyro_sensitivity);
  Line(o, 2, "gyro_offset_v", t.gyro_offset_v);
  o << "  sites:\n";
  for (const sim::SiteSpec& s : t.sites) {
    o << "    - {name: " << s.name << ", centre_mm: " << Vec(s.centre_mm) << ", axes: [";
    for (size_t k = 0; k < s.nominal_axes.size(); ++k)
      o << (k ? ", " : "") << Vec(s.nominal_axes[k]);
    o << "]}\n";
  }
  o << "  markers:\n";
  for (const sim::MarkerSpec& m : t.markers)
    o << "    - {name: " << m.name << ", position_mm: " << Vec(m.position_mm) << "}\n";
  o << "rigs:\n";
  Line(o, 2, "axis_height_mm", t.rig_axis_height_mm);
  Line(o, 2, "mp_length_mm", t.mp_length_mm);
  Line(o, 2, "mp_zero_deg", t.mp_zero_deg);
  Line(o, 2, "dp_arm_mm", t.dp_arm_mm);
  Line(o, 2, "dp_drop_mm", t.dp_drop_mm);
  Line(o, 2, "dp_slider_mm", t.dp_slider_mm);
  Line(o, 2, "dp_zero1_deg", t.dp_zero1_deg);
  Line(o, 2, "dp_zero2_deg", t.dp_zero2_deg);
  o << "  range:\n";
  Line(o, 4, "mp_max_deg", plan.range.mp_max_deg);
  Line(o, 4, "mp_mount_max_tilt_deg", plan.range.mp_mount_max_tilt_deg);
  Line(o, 4, "dp_axis1_max_deg", plan.range.dp_axis1_max_deg);
  Line(o, 4, "dp_axis2_max_deg", plan.range.dp_axis2_max_deg);
  Line(o, 4, "max_rate_deg_s", plan.range.max_rate_deg_s);
  o << "noise:\n";
  Line(o, 2, "acc_noise_v", n.acc_noise_v);
  Line(o, 2, "gyro_noise_v", n.gyro_noise_v);
  o << "  adc_bits: " << n.adc_bits << "\n";
  Line(o, 2, "adc_min_v", n.adc_min_v);
  Line(o, 2, "adc_max_v", n.adc_max_v);
  Line(o, 2, "marker_noise_mm", n.marker_noise_mm);
  Line(o, 2, "encoder_resolution_deg", n.encoder_resolution_deg);
  o << "trials:\n";
  Line(o, 2, "rig_rate_hz", t.rig_rate_hz);
  Line(o, 2, "so_rate_hz", t.so_rate_hz);
  o << "  rest: {duration_s: " << Num(t.rest_s) << "}\n";
  o << "  so_reference: {duration_s: " << Num(t.so_reference_s) << "}\n";
  o << "  so_wand: {duration_s: " << Num(t.so_wand_s)
    << ", cone_deg: " << Num(t.wand_cone_deg)
    << ", precession_hz: " << Num(t.wand_precession_hz) << "}\n";
  o << "  so_motion: {duration_s: " << Num(t.so_motion_s)
    << ", yaw_rate_deg_s: " << Num(t.so_motion_yaw_rate_deg_s)
    << ", sway_mm: " << Num(t.so_motion_sway_mm) << "}\n";
  o << "  mp: {duration_s: " << Num(t.mp_s)
    << ", amplitude_deg: " << Num(t.mp_amplitude_deg)
    << ", frequency_hz: " << Num(t.mp_frequency_hz)
    << ", free_swing: " << (c.mp_free_swing ? "true" : "false") << ",\n"
    << "      mountings: [";
  for (const sim::MpMount* m : {&t.mp_x_mount, &t.mp_y_mount})
    o << (m == &t.mp_x_mount ? "" : ", ") << "{yaw_deg: " << Num(m->yaw_deg)
      << ", pitch_deg: " << Num(m->pitch_deg) << ", roll_deg: " << Num(m->roll_deg)
      << "}";
  o << "]}\n";
  o << "  dp_static:\n";
  Line(o, 4, "hold_s", t.dp_static_hold_s);
  Line(o, 4, "move_s", t.dp_static_move_s);
  o << "    attitudes: [";
  for (size_t k = 0; k < t.dp_static_attitudes.size(); ++k)
    o << (k ? ", " : "") << "[" << Num(t.dp_static_attitudes[k].theta1_deg) << ", "
      << Num(t.dp_static_attitudes[k].theta2_deg) << "]";
  o << "]\n";
  o << "  dp_dynamic:\n";
  Line(o, 4, "duration_s", t.dp_dynamic_s);
  WriteMultiSine(o, "axis1", t.dp_dynamic.first);
  WriteMultiSine(o, "axis2", t.dp_dynamic.second);
  o << "  dp_verify:\n";
  Line(o, 4, "duration_s", t.dp_verify_s);
  WriteMultiSine(o, "axis1", t.dp_verify.first);
  WriteMultiSine(o, "axis2", t.dp_verify.second);
  bool any = false;
  for (size_t k = 0; k < c.session_trials.size(); ++k) {
    if (!c.session_trials[k]) continue;
    if (!any) o << "session_trials:\n";
    any = true;
    // The kinds that differ from `trials` (the rest read back from it), each whole.
    const nlohmann::ordered_json own = TrialsJson(*c.session_trials[k]);
    const nlohmann::ordered_json base = TrialsJson(t);
    nlohmann::ordered_json diff = nlohmann::ordered_json::object();
    for (const auto& [key, value] : own.items())
      if (value != base[key]) diff[key] = value;
    o << "  - session: " << k + 1 << "\n    trials: " << diff.dump() << "\n";
  }
  o << "reference_motion:\n";
  o << "  omega_rad_s: " << Vec(plan.reference.omega_rad_s) << "\n";
  o << "  omegadot_rad_s2: " << Vec(plan.reference.omegadot_rad_s2) << "\n";
  o << "  a0_minus_g_mm_s2: " << Vec(plan.reference.a0_minus_g_mm_s2) << "\n";
  if (plan.reference.point_mm)
    o << "  point_mm: " << Vec(*plan.reference.point_mm) << "\n";
  return o.str();
}

Status WritePlanYaml(const Plan& plan, const std::string& path) {
  const std::string text = PlanYamlText(plan);
  // What is written must read back (the writers' rule, records/yaml_util.h).
  StatusOr<Plan> back = ParsePlanYaml(text, path);
  if (!back.ok())
    return Status::Error("plan: internal error, the plan written does not read back: " +
                         back.status().message());
  return WriteFileAtomically(path, text);
}

double SessionRecordingSeconds(const Plan& plan, int session) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(plan.campaign);
  if (!campaign.ok() || session < 0 || session >= plan.campaign.sessions) return 0.0;
  double s = 0.0;
  for (const sim::PlannedTrial& p : campaign->Plan(session))
    if (p.entry.kind != TrialKind::kImpact)
      s += static_cast<double>(p.plan.frames) / p.plan.rate_hz;
  return s;
}

}  // namespace shct::plan
