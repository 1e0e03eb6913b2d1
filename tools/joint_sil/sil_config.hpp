// The SIL's whole configuration (plant, sensors, drive, controller, gains) and its TOML form.
// Every field has a documented default (configs/default.toml mirrors them; a test keeps the two
// equal). Unknown keys, wrong types and out-of-range values are reported with file and line.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/joint_config.hpp"
#include "app/paper_config.hpp"
#include "sim_hal/flexible_joint_plant.hpp"
#include "sim_hal/sensor_models.hpp"

namespace tjc::sil {

// PI and PD gains of one controller variant, in SI (app/paper_config.hpp has the paper's).
using GainSet = app::LoopGains;

// The simulated joint itself: the true plant, its sensors and its drive (the [plant],
// [motor_encoder], [link_encoder], [torque_sensor] and [drive] sections). `joint_sil --plant`,
// `jointctl --sil --plant` and `hil_bench --plant` set it apart from what the firmware is told.
struct TruePlant {
  sim::PlantParams plant{};
  sim::MotorEncoderParams motor_encoder{};
  sim::LinkEncoderParams link_encoder{};
  sim::TorqueSensorParams torque_sensor{};
  sim::DriveParams drive{};
};

struct SilConfig {
  double period_s = 1e-3;
  int substeps = 10;
  uint64_t seed = 1;
  double torque_constant_nm_per_a = 25.9e-3;

  sim::PlantParams plant{};
  sim::MotorEncoderParams motor_encoder{};
  sim::LinkEncoderParams link_encoder{};
  sim::TorqueSensorParams torque_sensor{};
  sim::DriveParams drive{};
  // The joint simulated, when it is not the one above (--plant). The sections above are then the
  // firmware's belief only: the sensor resolutions it is configured with, the gravity
  // feed-forward's link; the firmware's own model is in `joint` (model, calibration) either way.
  std::optional<TruePlant> true_plant;

  app::JointConfig joint{};  // controller, limits, model and calibration; gains below override
  // The firmware's torque-sensor gain as a factor on the nominal range_nm / 2^(bits - 1) Nm per
  // code ([calibration] torque_sensor_gain): what a gain calibration changes.
  double torque_sensor_gain = 1.0;
  GainSet dob_gains{};
  GainSet friction_gains{};
  GainSet none_gains{};
  bool gravity_feedforward = false;
};

// The documented defaults: the paper's Table 1 plant at n = 100, realistic sensors and friction,
// and the paper's Table 2 gains converted to SI (app::paper_gains).
SilConfig default_config();

// "dob", "friction" or "none": the variant's name in the TOML ([gains.<name>]) and on the CLI.
const char* compensation_name(control::Compensation c);

// The controller configuration for one compensation, with that variant's gains and the sensors'
// resolutions filled in (app::joint_config_with, as the board and the target-SIL build theirs).
app::JointConfig joint_config_for(const SilConfig& config, control::Compensation compensation);

struct ConfigIssue {
  std::string file;
  int line = 0;  // 0 when not tied to a line
  std::string message;
  std::string to_string() const;
};

// Parses TOML text over `base` (keys absent from the file keep base's values). Returns every
// issue found; `out` is only written when there is none.
std::vector<ConfigIssue> parse_config(const std::string& toml_text, const std::string& file_name,
                                      const SilConfig& base, SilConfig* out);
// The configuration as TOML, every field (what --print-config shows; parses back to the same).
std::string to_toml(const SilConfig& config);

std::vector<ConfigIssue> load_config_file(const std::string& path, SilConfig* out);

// Whole-configuration checks that span sections (plant validate(), controller validate(), ...).
std::vector<ConfigIssue> validate(const SilConfig& config, const std::string& file_name);

// The joint that is simulated: config.true_plant, or the config's own plant sections.
TruePlant simulated_plant(const SilConfig& config);

// A plant file (--plant): only the [plant], [motor_encoder], [link_encoder], [torque_sensor] and
// [drive] sections, over the plant `config` simulates (absent keys keep its values). Every issue
// with file and line (a firmware section in it is one); `out` is only written when there is none.
std::vector<ConfigIssue> parse_plant(const std::string& toml_text, const std::string& file_name,
                                     const SilConfig& config, TruePlant* out);
// Reads PLANT.toml and sets config->true_plant (unchanged on an issue).
std::vector<ConfigIssue> load_plant_file(const std::string& path, SilConfig* config);
// The plant sections as TOML (parse_plant reads them back to the same).
std::string to_toml(const TruePlant& plant);

}  // namespace tjc::sil
