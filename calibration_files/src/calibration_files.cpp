#include "boomsense/calibration_files/calibration_files.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <tuple>

#include "boomsense/calibration_files/imu_calibration_file.hpp"
#include "boomsense/protocol/files.hpp"

namespace boomsense::calibration_files {
// The pipeline's calibration types are what these files hold.
using namespace boomsense::pipeline;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kPoseVersion = 3;
constexpr int kImpactVersion = 2;

void write_json_atomically(const nlohmann::json& j, const std::filesystem::path& path,
                           const std::vector<std::filesystem::path>& inputs) {
  protocol::write_file_atomically(path, j.dump(2) + "\n", inputs);
}

nlohmann::json read_json(const std::filesystem::path& path) {
  const std::string text = protocol::read_text_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw protocol::ParseError(path, protocol::line_of_offset(text, e.byte == 0 ? 0 : e.byte - 1),
                               "not valid JSON: " + protocol::plain_reason(e.what()));
  } catch (const nlohmann::json::exception& e) {
    // parse() also throws out_of_range ("number overflow" for 1e999):
    // caught too, or it escaped as a library exception with its internal
    // tag (fuzz_pose_json).
    throw protocol::ParseError(path, 0, "not valid JSON: " + protocol::plain_reason(e.what()));
  }
  if (!j.is_object()) throw protocol::ParseError(path, 1, "not a JSON object");
  return j;
}

void check_version(const nlohmann::json& j, int supported, const std::filesystem::path& path) {
  if (j.contains("version") && !j.at("version").is_number_integer())
    throw protocol::ParseError(path, 0, "version must be an integer");
  const int v = j.value("version", 0);
  if (v < 1 || v > supported)
    throw protocol::ParseError(
        path, 0,
        "unsupported version " + std::to_string(v) + " (this build reads 1.." + std::to_string(supported) + ")");
}

// pose.json's reader on a JSON value (read_pose_calibration; the writer checks with it).
pose::PoseCalibration parse_pose_calibration(const nlohmann::json& j, const std::filesystem::path& path);

}  // namespace

std::filesystem::path pose_calibration_path(const std::filesystem::path& dir) { return dir / "pose.json"; }
std::filesystem::path impact_calibration_path(const std::filesystem::path& dir) { return dir / "impacts.json"; }

void write_pose_calibration(const pose::PoseCalibration& cal, const std::filesystem::path& path,
                            const std::vector<std::filesystem::path>& inputs) {
  nlohmann::json j = {{"version", kPoseVersion},
                      {"kind", "boomsense joint-angle calibration"},
                      {"method", cal.method == pose::PoseFitMethod::kRobust ? "robust" : "design-document"},
                      {"beta2_deg", cal.beta2_rad / kDeg},
                      {"beta3_deg", cal.beta3_rad / kDeg},
                      {"samples_used", cal.samples_used},
                      {"fit_spread_deg", cal.fit_spread_deg}};
  if (cal.beta3_unit2_rad) j["beta3_unit2_deg"] = *cal.beta3_unit2_rad / kDeg;
  const auto mat = [](const Eigen::Matrix3d& m) {
    nlohmann::json c = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) c.push_back({m(r, 0), m(r, 1), m(r, 2)});
    return c;
  };
  nlohmann::json units = nlohmann::json::object();
  for (int k = 2; k <= 5; ++k) {
    nlohmann::json u = nlohmann::json::object();
    if (const auto& g = cal.gyro[static_cast<size_t>(k)]) {
      u = {{"gyro_correction", mat(g->correction)},
           {"slew_axis", {g->slew_axis.x(), g->slew_axis.y(), g->slew_axis.z()}},
           {"joint_gain", g->joint_gain},
           {"slew_gain", g->slew_gain},
           {"residual_dps", g->residual_radps / kDeg},
           {"joint_travel_deg", g->joint_travel_rad / kDeg},
           {"slew_travel_deg", g->slew_travel_rad / kDeg},
           {"samples", g->samples}};
      if (g->joint_axis) u["joint_axis"] = {g->joint_axis->x(), g->joint_axis->y(), g->joint_axis->z()};
    }
    if (const auto& a = cal.accel[static_cast<size_t>(k)])
      u["accel_correction"] = {{"K", mat(a->K)}, {"d_mps2", {a->d_mps2.x(), a->d_mps2.y(), a->d_mps2.z()}}};
    if (cal.model) {
      // In the joint plane (e1, e2), then along the joint's axis; files of
      // an offset in the plane alone keep their two numbers.
      const Eigen::Vector3d& p = cal.model->offset_m[static_cast<size_t>(k)];
      if (p.z() != 0.0)
        u["position_offset_m"] = {p.x(), p.y(), p.z()};
      else if (!p.isZero())
        u["position_offset_m"] = {p.x(), p.y()};
    }
    if (!u.empty()) units[std::to_string(k)] = u;
  }
  if (!units.empty()) j["units"] = units;
  if (cal.model) {
    const auto& m = *cal.model;
    nlohmann::json terms = nlohmann::json::array();
    if (m.terms.lever_arms) terms.push_back("lever_arms");
    if (m.terms.bend_inner) terms.push_back("bend_inner");
    if (m.terms.bend_outer) terms.push_back("bend_outer");
    if (m.terms.unit2) terms.push_back("unit2");
    const auto v2 = [](const Eigen::Vector2d& v) { return nlohmann::json::array({v.x() / kDeg, v.y() / kDeg}); };
    j["model"] = {{"terms", terms},
                  {"equations",
                   "q2 = beta2 - gamma4 + gamma5 + bend_q2 . f; q2 + q3 = beta3 - gamma3 + gamma5 + bend_q3 . f; "
                   "f = (cos q2, cos(q2 + q3 + 90 deg)); gammas with the units at position_offset_m"},
                  {"beta3_unit2_deg", m.beta3_unit2_rad / kDeg},
                  {"bend_q2_deg", v2(m.bend_q2_rad)},
                  {"bend_q3_deg", v2(m.bend_q3_rad)},
                  {"bend_q3_unit2_deg", v2(m.bend_q3_unit2_rad)}};
    // f's range on the drive: outside it the bending terms are held (pose_model.hpp).
    bool bounded = true;
    for (size_t k = 0; k < 2; ++k)
      bounded = bounded && std::isfinite(m.bend_f_min[k]) && std::isfinite(m.bend_f_max[k]);
    if (bounded)
      j["model"]["bend_f_range"] = nlohmann::json::array({nlohmann::json::array({m.bend_f_min[0], m.bend_f_max[0]}),
                                                          nlohmann::json::array({m.bend_f_min[1], m.bend_f_max[1]})});
  }
  if (cal.envelope.known) {
    const auto& e = cal.envelope;
    j["envelope"] = {{"q2_deg", {e.q2_min_rad / kDeg, e.q2_max_rad / kDeg}},
                     {"q3_deg", {e.q3_min_rad / kDeg, e.q3_max_rad / kDeg}},
                     {"slew_rate_max_dps", e.slew_rate_max_radps / kDeg},
                     {"margin_deg", e.margin_rad / kDeg}};
  }
  if (cal.level)
    j["level"] = {{"against", cal.level->against_gravity ? "gravity" : "column"},
                  {"column_gamma_deg", cal.level->column_gamma_rad / kDeg},
                  {"offset_deg", {cal.level->offset_rad[0] / kDeg, cal.level->offset_rad[1] / kDeg}}};
  if (!cal.notes.empty()) j["notes"] = cal.notes;
  // Never write what the reader refuses: a fit that produced it would stop
  // the next command (calib impacts, replay, the client) instead of this one.
  try {
    (void)parse_pose_calibration(j, path);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string(e.what()) + " (not written; the one in place, if any, is kept)");
  }
  write_json_atomically(j, path, inputs);
}

namespace {

pose::PoseCalibration parse_pose_calibration(const nlohmann::json& j, const std::filesystem::path& path) {
  check_version(j, kPoseVersion, path);
  try {
    pose::PoseCalibration cal;
    const std::string method = j.at("method").get<std::string>();
    if (method != "robust" && method != "design-document")
      throw std::runtime_error("method must be robust or design-document");
    cal.method = method == "robust" ? pose::PoseFitMethod::kRobust : pose::PoseFitMethod::kDesignDocument;
    cal.beta2_rad = j.at("beta2_deg").get<double>() * kDeg;
    cal.beta3_rad = j.at("beta3_deg").get<double>() * kDeg;
    if (j.contains("beta3_unit2_deg")) cal.beta3_unit2_rad = j.at("beta3_unit2_deg").get<double>() * kDeg;
    cal.samples_used = j.value("samples_used", size_t{0});
    cal.fit_spread_deg = j.value("fit_spread_deg", 0.0);
    std::array<Eigen::Vector3d, 7> offsets = pose::zero_offsets();
    if (j.contains("units")) {
      const auto vec3 = [](const nlohmann::json& v, const char* what) {
        if (!v.is_array() || v.size() != 3) throw std::runtime_error(std::string(what) + " must hold 3 numbers");
        const Eigen::Vector3d x(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
        if (!x.allFinite()) throw std::runtime_error(std::string(what) + " must be finite");
        return x;
      };
      const auto mat3 = [&](const nlohmann::json& c, const std::string& what) {
        if (!c.is_array() || c.size() != 3) throw std::runtime_error(what + " must be 3x3");
        Eigen::Matrix3d m;
        for (int r = 0; r < 3; ++r) m.row(r) = vec3(c[static_cast<size_t>(r)], "a matrix row").transpose();
        return m;
      };
      for (const auto& [key, u] : j.at("units").items()) {
        const int k = key.size() == 1 ? key[0] - '0' : 0;
        if (k < 2 || k > 5) throw std::runtime_error("units: unit \"" + key + "\" is not 2..5");
        if (!u.is_object()) throw std::runtime_error("units." + key + " must be an object");
        if (u.contains("accel_correction")) {
          const auto& a = u.at("accel_correction");
          pose::AccelCorrection corr;
          corr.K = mat3(a.at("K"), "units." + key + ".accel_correction.K");
          corr.d_mps2 = vec3(a.at("d_mps2"), "accel_correction.d_mps2");
          if ((corr.K - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 0.1 || corr.d_mps2.norm() > 1.0)
            throw std::runtime_error("units." + key + ".accel_correction is implausibly large");
          cal.accel[static_cast<size_t>(k)] = corr;
        }
        if (u.contains("position_offset_m")) {
          const auto& p = u.at("position_offset_m");
          if (!p.is_array() || (p.size() != 2 && p.size() != 3))
            throw std::runtime_error("units." + key + ".position_offset_m must hold 2 or 3 numbers");
          const Eigen::Vector3d v(p[0].get<double>(), p[1].get<double>(), p.size() == 3 ? p[2].get<double>() : 0.0);
          if (!v.allFinite() || v.norm() > 2.0)
            throw std::runtime_error("units." + key + ".position_offset_m out of range");
          offsets[static_cast<size_t>(k)] = v;
        }
        if (!u.contains("gyro_correction")) continue;
        pose::UnitGyroCalibration g;
        const auto& c = u.at("gyro_correction");
        if (!c.is_array() || c.size() != 3) throw std::runtime_error("units." + key + ".gyro_correction must be 3x3");
        for (int r = 0; r < 3; ++r)
          g.correction.row(r) = vec3(c[static_cast<size_t>(r)], "a gyro_correction row").transpose();
        // A garbage check (a matrix of zeros, a typo), not a physical bound:
        // calib pose's own bound on what it writes is 0.4.
        if (!(std::abs(g.correction.determinant() - 1.0) <= 0.5))
          throw std::runtime_error("units." + key + ".gyro_correction is not near a rotation (determinant " +
                                   std::to_string(g.correction.determinant()) + ")");
        g.slew_axis = vec3(u.at("slew_axis"), "slew_axis").normalized();
        if (u.contains("joint_axis")) g.joint_axis = vec3(u.at("joint_axis"), "joint_axis").normalized();
        g.joint_gain = u.value("joint_gain", 1.0);
        g.slew_gain = u.value("slew_gain", 1.0);
        g.residual_radps = u.value("residual_dps", 0.0) * kDeg;
        g.joint_travel_rad = u.value("joint_travel_deg", 0.0) * kDeg;
        g.slew_travel_rad = u.value("slew_travel_deg", 0.0) * kDeg;
        g.samples = u.value("samples", size_t{0});
        cal.gyro[static_cast<size_t>(k)] = g;
      }
    }
    const auto finite2 = [](const nlohmann::json& v, const char* what) {
      if (!v.is_array() || v.size() != 2) throw std::runtime_error(std::string(what) + " must hold 2 numbers");
      const Eigen::Vector2d x(v[0].get<double>() * kDeg, v[1].get<double>() * kDeg);
      if (!x.allFinite() || x.cwiseAbs().maxCoeff() > 10.0 * kDeg)
        throw std::runtime_error(std::string(what) + " out of range (|x| <= 10 deg)");
      return x;
    };
    if (j.contains("model")) {
      const auto& mj = j.at("model");
      pose::PoseModel m;
      for (const auto& t : mj.at("terms")) {
        const std::string name = t.get<std::string>();
        if (name == "lever_arms")
          m.terms.lever_arms = true;
        else if (name == "bend_inner")
          m.terms.bend_inner = true;
        else if (name == "bend_outer")
          m.terms.bend_outer = true;
        else if (name == "unit2")
          m.terms.unit2 = true;
        else
          throw std::runtime_error("model.terms: unknown term \"" + name + "\"");
      }
      m.beta2_rad = cal.beta2_rad;
      m.beta3_rad = cal.beta3_rad;
      m.beta3_unit2_rad = mj.value("beta3_unit2_deg", 0.0) * kDeg;
      m.bend_q2_rad = finite2(mj.at("bend_q2_deg"), "model.bend_q2_deg");
      m.bend_q3_rad = finite2(mj.at("bend_q3_deg"), "model.bend_q3_deg");
      if (mj.contains("bend_q3_unit2_deg"))
        m.bend_q3_unit2_rad = finite2(mj.at("bend_q3_unit2_deg"), "model.bend_q3_unit2_deg");
      if (mj.contains("bend_f_range")) {
        const auto& r = mj.at("bend_f_range");
        if (!r.is_array() || r.size() != 2)
          throw std::runtime_error("model.bend_f_range must be [[min, max], [min, max]]");
        for (size_t k = 0; k < 2; ++k) {
          const auto& e = r[k];
          if (!e.is_array() || e.size() != 2)
            throw std::runtime_error("model.bend_f_range must be [[min, max], [min, max]]");
          const double lo = e[0].get<double>(), hi = e[1].get<double>();
          // f is a cosine.
          if (!(lo >= -1.0 && lo <= hi && hi <= 1.0))
            throw std::runtime_error("model.bend_f_range[" + std::to_string(k) + "] must be a range within -1..1");
          m.bend_f_min[k] = lo;
          m.bend_f_max[k] = hi;
        }
      }
      m.offset_m = offsets;
      cal.model = m;
    } else {
      for (const auto& o : offsets)
        if (!o.isZero()) throw std::runtime_error("units: position_offset_m without a model");
    }
    if (j.contains("envelope")) {
      const auto& e = j.at("envelope");
      const auto range = [&](const char* key) {
        const auto& r = e.at(key);
        if (!r.is_array() || r.size() != 2)
          throw std::runtime_error(std::string("envelope.") + key + " must be [min, max]");
        const double lo = r[0].get<double>() * kDeg, hi = r[1].get<double>() * kDeg;
        if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi))
          throw std::runtime_error(std::string("envelope.") + key + " is not a range");
        return std::pair{lo, hi};
      };
      cal.envelope.known = true;
      std::tie(cal.envelope.q2_min_rad, cal.envelope.q2_max_rad) = range("q2_deg");
      std::tie(cal.envelope.q3_min_rad, cal.envelope.q3_max_rad) = range("q3_deg");
      cal.envelope.slew_rate_max_radps = e.value("slew_rate_max_dps", 0.0) * kDeg;
      cal.envelope.margin_rad = e.value("margin_deg", 3.0) * kDeg;
      if (!(cal.envelope.slew_rate_max_radps >= 0 && cal.envelope.margin_rad >= 0 &&
            std::isfinite(cal.envelope.slew_rate_max_radps + cal.envelope.margin_rad)))
        throw std::runtime_error("envelope: slew_rate_max_dps and margin_deg must be finite and >= 0");
    }
    if (j.contains("level")) {
      const auto& l = j.at("level");
      const std::string against = l.at("against").get<std::string>();
      if (against != "gravity" && against != "column")
        throw std::runtime_error("level.against must be gravity or column");
      const double c = l.at("column_gamma_deg").get<double>() * kDeg;
      if (!std::isfinite(c)) throw std::runtime_error("level.column_gamma_deg must be finite");
      pose::PoseCalibration::LevelReference ref{against == "gravity", c, {0.0, 0.0}};
      if (l.contains("offset_deg")) {
        const auto& o = l.at("offset_deg");
        if (!o.is_array() || o.size() != 2) throw std::runtime_error("level.offset_deg must be [segment 2, segment 3]");
        for (size_t k = 0; k < 2; ++k) ref.offset_rad[k] = o[k].get<double>() * kDeg;
        if (!std::isfinite(ref.offset_rad[0] + ref.offset_rad[1]))
          throw std::runtime_error("level.offset_deg must be finite");
      }
      cal.level = ref;
    }
    if (j.contains("notes"))
      for (const auto& n : j.at("notes")) cal.notes.push_back(n.get<std::string>());
    return cal;
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw protocol::ParseError(path, 0, protocol::plain_reason(e.what()));
  }
}

}  // namespace

pose::PoseCalibration read_pose_calibration(const std::filesystem::path& path) {
  return parse_pose_calibration(read_json(path), path);
}

void write_impact_calibration(const ImpactCalibration& cal, const std::filesystem::path& path,
                              const std::vector<std::filesystem::path>& inputs) {
  const auto& b = cal.band;
  const auto& d = cal.design_document_detector;
  nlohmann::json locator;
  impacts::to_json(locator, cal.locator);
  nlohmann::json j = {{"version", kImpactVersion},
                      {"kind", "boomsense impact calibration"},
                      {"detector",
                       {{"kind", cal.detector == DetectorKind::kBand ? "band" : "design-document"},
                        {"band",
                         {{"highpass_hz", b.highpass_hz},
                          {"trigger_snr", b.trigger_snr},
                          {"participate_snr", b.participate_snr},
                          {"rise_ratio", b.rise_ratio},
                          {"floor_tau_s", b.floor_tau_s}}},
                        {"design_document",
                         {{"trigger_threshold_mps2", d.trigger_threshold_mps2},
                          {"tau_min_mps2", d.tau_min_mps2},
                          {"tau_margin_mps2", d.tau_margin_mps2},
                          {"window_s", d.window_s}}}}},
                      {"locator", locator}};
  if (!cal.selection.is_null()) j["selection"] = cal.selection;
  write_json_atomically(j, path, inputs);
}

ImpactCalibration read_impact_calibration(const std::filesystem::path& path) {
  const nlohmann::json j = read_json(path);
  check_version(j, kImpactVersion, path);
  if (j.value("version", 0) < kImpactVersion)
    throw protocol::ParseError(path, 0,
                               "version " + std::to_string(j.value("version", 0)) +
                                   " was written for an older detector; run `boomsense calib impacts` again");
  try {
    ImpactCalibration cal;
    const auto& det = j.at("detector");
    const std::string kind = det.at("kind").get<std::string>();
    if (kind != "band" && kind != "design-document")
      throw std::runtime_error("detector.kind must be \"band\" or \"design-document\"");
    cal.detector = kind == "band" ? DetectorKind::kBand : DetectorKind::kDesignDocument;
    const auto& b = det.at("band");
    cal.band.highpass_hz = b.at("highpass_hz").get<double>();
    cal.band.trigger_snr = b.at("trigger_snr").get<double>();
    cal.band.participate_snr = b.at("participate_snr").get<double>();
    cal.band.rise_ratio = b.at("rise_ratio").get<double>();
    cal.band.floor_tau_s = b.at("floor_tau_s").get<double>();
    if (!(cal.band.highpass_hz > 0 && cal.band.highpass_hz < 0.5 * cal.band.sample_rate_hz))
      throw std::runtime_error("detector.band.highpass_hz must lie between 0 and half the sample rate");
    if (!(cal.band.trigger_snr > 0 && cal.band.participate_snr > 0 && cal.band.rise_ratio > 0 &&
          cal.band.floor_tau_s > 0))
      throw std::runtime_error("detector.band: trigger_snr, participate_snr, rise_ratio and floor_tau_s must be > 0");
    const auto& d = det.at("design_document");
    cal.design_document_detector.trigger_threshold_mps2 = d.at("trigger_threshold_mps2").get<impacts::PerUnit>();
    cal.design_document_detector.tau_min_mps2 = d.at("tau_min_mps2").get<impacts::PerUnit>();
    cal.design_document_detector.tau_margin_mps2 = d.at("tau_margin_mps2").get<double>();
    cal.design_document_detector.window_s = d.at("window_s").get<double>();
    cal.locator = impacts::impact_locator_from_json(j.at("locator"));
    if (j.contains("selection")) cal.selection = j.at("selection");
    return cal;
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw protocol::ParseError(path, 0, protocol::plain_reason(e.what()));
  }
}

std::optional<pose::PoseCalibration> load_pose_calibration(const std::filesystem::path& dir) {
  const auto p = pose_calibration_path(dir);
  if (!std::filesystem::exists(p)) return std::nullopt;
  return read_pose_calibration(p);
}

std::optional<ImpactCalibration> load_impact_calibration(const std::filesystem::path& dir) {
  const auto p = impact_calibration_path(dir);
  if (!std::filesystem::exists(p)) return std::nullopt;
  return read_impact_calibration(p);
}

PipelineInputs load_pipeline_inputs(const std::filesystem::path& crane_toml, const std::filesystem::path& calib_dir,
                                    LoadCalibrations which) {
  PipelineInputs in;
  in.crane = crane::load_crane_config(crane_toml);
  if (in.crane.serial_by_unit.empty())
    throw std::runtime_error(crane_toml.string() + ": [units] maps no unit to a serial");
  if (!std::filesystem::is_directory(calib_dir))
    throw std::runtime_error(calib_dir.string() + ": calibration directory does not exist");
  std::vector<std::filesystem::path> imu_files;
  in.imu = load_calibration_directory(calib_dir, &imu_files);
  if (which.pose) in.pose = load_pose_calibration(calib_dir);
  if (which.impacts) in.impacts = load_impact_calibration(calib_dir);
  in.files.push_back(crane_toml);
  in.files.insert(in.files.end(), imu_files.begin(), imu_files.end());
  if (in.pose) in.files.push_back(pose_calibration_path(calib_dir));
  if (in.impacts) in.files.push_back(impact_calibration_path(calib_dir));
  return in;
}

}  // namespace boomsense::calibration_files
