#include "boomsense/calibration_files/imu_calibration_file.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "boomsense/protocol/files.hpp"
#include "boomsense/protocol/json_integer.hpp"

namespace boomsense::calibration_files {

using calibration::CalibrationKnot;
using calibration::ImuCalibration;
using calibration::kCalibrationFileVersion;
using calibration::MethodScore;
using calibration::PoseEvidencePoint;
using calibration::Vec3;

namespace {
nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v[0], v[1], v[2]}); }

Vec3 vec_from(const nlohmann::json& j, const char* what) {
  if (!j.is_array() || j.size() != 3) throw std::runtime_error(std::string(what) + " must be an array of 3 numbers");
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}
}  // namespace

std::filesystem::path calibration_file_name(const std::filesystem::path& dir, uint32_t serial) {
  return dir / ("imu-" + std::to_string(serial) + ".json");
}

void write_calibration(const ImuCalibration& cal, const std::filesystem::path& path,
                       const std::vector<std::filesystem::path>& inputs) {
  nlohmann::ordered_json j;
  j["format"] = "boomsense-imu-calibration";
  j["version"] = cal.version;
  j["serial"] = cal.serial;
  j["method"] = cal.method;
  j["model"] = "a = C * ((s - b(T)) / g(T)), C = [[1,cxy,cxz],[0,1,cyz],[0,0,1]]; gyro = s - b_gyro(T)";
  j["gravity_mps2"] = cal.gravity_mps2;
  j["temperature_range_degC"] = {cal.min_degC, cal.max_degC};
  j["accel_cross"] = vec_json(cal.accel_cross);
  if (cal.accel_cross_sigma[0] >= 0.0) j["accel_cross_sigma"] = vec_json(cal.accel_cross_sigma);
  auto knots = nlohmann::ordered_json::array();
  for (const auto& k : cal.knots) {
    nlohmann::ordered_json kj;
    kj["temp_degC"] = k.temp_degC;
    kj["accel_bias_mps2"] = vec_json(k.accel_bias_mps2);
    kj["accel_gain"] = vec_json(k.accel_gain);
    kj["gyro_bias_radps"] = vec_json(k.gyro_bias_radps);
    knots.push_back(kj);
  }
  j["knots"] = knots;
  auto poses = nlohmann::ordered_json::array();
  for (size_t p = 0; p < cal.pose_files.size(); ++p) {
    nlohmann::ordered_json pj;
    pj["file"] = cal.pose_files[p];
    if (p < cal.pose_rms_mps2.size()) pj["residual_rms_mps2"] = cal.pose_rms_mps2[p];
    if (p < cal.pose_points.size()) {
      // temp_degC, ax, ay, az (m/s^2, scaled, uncalibrated): what the fit saw.
      auto pts = nlohmann::ordered_json::array();
      for (const auto& pt : cal.pose_points[p]) {
        const auto r = [](double v, double s) { return std::round(v * s) / s; };
        pts.push_back(
            {r(pt.temp_degC, 1e4), r(pt.accel_mps2[0], 1e6), r(pt.accel_mps2[1], 1e6), r(pt.accel_mps2[2], 1e6)});
      }
      pj["points"] = pts;
    }
    poses.push_back(pj);
  }
  j["poses"] = poses;
  auto scores = nlohmann::ordered_json::array();
  for (const auto& s : cal.scores) {
    nlohmann::ordered_json sj;
    sj["method"] = s.method;
    sj["heldout_rms_mps2"] = s.heldout_rms_mps2;
    sj["heldout_gyro_rms_radps"] = s.heldout_gyro_rms_radps;
    sj["folds"] = s.folds;
    if (s.cross_sigma[0] > 0.0 || s.cross_sigma[1] > 0.0 || s.cross_sigma[2] > 0.0)
      sj["cross_sigma"] = vec_json(s.cross_sigma);
    scores.push_back(sj);
  }
  j["heldout_scores"] = scores;

  // Written to a temporary name and renamed: a reader never sees half a file.
  protocol::write_file_atomically(path, j.dump(2) + "\n", inputs);
}

ImuCalibration read_calibration(const std::filesystem::path& path) {
  const std::string text = protocol::read_text_file(path);
  try {
    const auto j = nlohmann::json::parse(text);
    if (j.value("format", std::string()) != "boomsense-imu-calibration")
      throw std::runtime_error("not a boomsense IMU calibration (format field)");
    ImuCalibration cal;
    cal.version = static_cast<int>(protocol::json_integer(j.at("version"), "version", 0, 1'000'000));
    if (cal.version != kCalibrationFileVersion)
      throw std::runtime_error("unsupported version " + std::to_string(cal.version));
    cal.serial = static_cast<uint32_t>(protocol::json_integer(j.at("serial"), "serial", 0, 0xFFFFFF));
    cal.method = j.value("method", std::string());
    cal.gravity_mps2 = j.value("gravity_mps2", protocol::kGravity_mps2);
    const auto& range = j.at("temperature_range_degC");
    cal.min_degC = range.at(0).get<double>();
    cal.max_degC = range.at(1).get<double>();
    if (j.contains("accel_cross")) cal.accel_cross = vec_from(j.at("accel_cross"), "accel_cross");
    if (j.contains("accel_cross_sigma"))
      cal.accel_cross_sigma = vec_from(j.at("accel_cross_sigma"), "accel_cross_sigma");
    for (const auto& kj : j.at("knots")) {
      CalibrationKnot k;
      k.temp_degC = kj.at("temp_degC").get<double>();
      k.accel_bias_mps2 = vec_from(kj.at("accel_bias_mps2"), "accel_bias_mps2");
      k.accel_gain = vec_from(kj.at("accel_gain"), "accel_gain");
      k.gyro_bias_radps = vec_from(kj.at("gyro_bias_radps"), "gyro_bias_radps");
      for (double g : k.accel_gain)
        if (!(g > 0.5 && g < 2.0))
          throw std::runtime_error("implausible accel_gain at " + std::to_string(k.temp_degC) + " degC");
      cal.knots.push_back(k);
    }
    if (cal.knots.empty()) throw std::runtime_error("no knots");
    for (size_t i = 1; i < cal.knots.size(); ++i)
      if (!(cal.knots[i].temp_degC > cal.knots[i - 1].temp_degC))
        throw std::runtime_error("knots not in ascending temperature");
    if (!(cal.max_degC >= cal.min_degC)) throw std::runtime_error("temperature_range_degC reversed");
    if (j.contains("poses"))
      for (const auto& pj : j.at("poses")) {
        cal.pose_files.push_back(pj.value("file", std::string()));
        cal.pose_rms_mps2.push_back(pj.value("residual_rms_mps2", 0.0));
        std::vector<PoseEvidencePoint> pts;
        if (pj.contains("points"))
          for (const auto& p : pj.at("points")) {
            if (!p.is_array() || p.size() != 4)
              throw std::runtime_error("poses[].points: each point is [T, ax, ay, az]");
            PoseEvidencePoint e;
            e.temp_degC = p.at(0).get<double>();
            e.accel_mps2 = {p.at(1).get<double>(), p.at(2).get<double>(), p.at(3).get<double>()};
            for (double v : {e.temp_degC, e.accel_mps2[0], e.accel_mps2[1], e.accel_mps2[2]})
              if (!std::isfinite(v) || std::abs(v) > 1e4)
                throw std::runtime_error("poses[].points: a value out of range");
            pts.push_back(e);
          }
        cal.pose_points.push_back(std::move(pts));
      }
    if (j.contains("heldout_scores"))
      for (const auto& sj : j.at("heldout_scores"))
        cal.scores.push_back({sj.value("method", std::string()), sj.value("heldout_rms_mps2", 0.0),
                              sj.value("heldout_gyro_rms_radps", 0.0), sj.value("folds", size_t{0})});
    return cal;
  } catch (const nlohmann::json::parse_error& e) {
    throw protocol::ParseError(path, protocol::line_of_offset(text, e.byte == 0 ? 0 : e.byte - 1),
                               "not valid JSON: " + protocol::plain_reason(e.what()));
  } catch (const nlohmann::json::exception& e) {
    throw protocol::ParseError(path, 0, protocol::plain_reason(e.what()));
  } catch (const protocol::ParseError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw protocol::ParseError(path, 0, e.what());
  }
}

void warn_to_stderr(const std::string& message) { std::fprintf(stderr, "boomsense: warning: %s\n", message.c_str()); }

calibration::CalibrationSet load_calibration_directory(const std::filesystem::path& dir,
                                                       std::vector<std::filesystem::path>* files_read,
                                                       calibration::WarningSink warn) {
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error(dir.string() + ": calibration directory not found");
  calibration::CalibrationSet set;
  set.set_warning_sink(std::move(warn));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const auto name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("imu-", 0) == 0 && e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    auto cal = read_calibration(f);
    if (set.find(cal.serial) != nullptr)
      throw std::runtime_error(f.string() + ": second calibration for serial " + std::to_string(cal.serial));
    set.add(std::move(cal));
  }
  if (files_read != nullptr) files_read->insert(files_read->end(), files.begin(), files.end());
  return set;
}

}  // namespace boomsense::calibration_files
