// `sprung synth` as a library call (synth_case.h): the chain presets mapped
// onto EmulateBench's channels and options.
#include "sprung/validate/synth_case.h"

#include <algorithm>
#include <array>
#include <numbers>
#include <sstream>

#include <Eigen/Core>

#include "sprung/case_loader.h"
#include "sprung/errors.h"
#include "sprung/validate/fit.h"
#include "sprung/validate/synth.h"
#include "sprung/constants.h"

namespace sprung::validate {

namespace {
using sprung::kPi;
}  // namespace

void SynthCaseOptions::Validate() const {
  if (chain != "typical" && chain != "ideal")
    throw InputError("synth: --chain '" + chain + "': expected typical or ideal");
  if ((acc_range_ms2 && !(*acc_range_ms2 > 0)) || (speed_noise_rpm && *speed_noise_rpm < 0) ||
      (acc_noise_ms2 && *acc_noise_ms2 < 0) || (acc_pink_ms2 && *acc_pink_ms2 < 0))
    throw InputError(
        "synth: --acc-range must be > 0 and --speed-noise, --acc-noise, --acc-pink >= 0");
  if (!sensor_offset_mm.empty() && sensor_offset_mm.size() != 3)
    throw InputError("synth: --sensor-offset: expected dx,dy,dz in mm");
}

Measurement SynthesizeCase(CaseFile file, const SynthCaseOptions& o) {
  o.Validate();
  const auto probe = BuildModel(file);
  const double fs = o.sample_rate_hz > 0 ? o.sample_rate_hz : probe->sensor().sample_rate_hz;
  // The measurement chain: the preset's values, then each option given.
  const bool ideal = o.chain == "ideal";
  const double k = o.clean ? 0.0 : o.noise_scale;
  BenchOptions bo;
  bo.speed.source = ParseSpeedSensor(
      o.speed_source.value_or(ideal ? std::string("direct") : std::string("encoder")));
  bo.speed.encoder_counts_per_rev = o.encoder_counts_per_rev.value_or(4096);
  bo.speed.smoothing_s = o.speed_smoothing_s.value_or(2e-3);
  bo.speed.tacho_pulses_per_rev = o.tacho_pulses_per_rev.value_or(1);
  bo.speed.write_header = !o.no_chain_header;
  // --clean keeps the encoder's differentiation but not its quantisation.
  if (o.clean) bo.speed.encoder_counts_per_rev = 1 << 24;
  const bool speed_direct = bo.speed.source == SpeedSensor::kDirect;
  // Direct speed: 0.5 rad/s (~4.8 rpm) white noise; an encoder's noise is its quantisation.
  const double speed_noise_si =
      o.speed_noise_rpm ? *o.speed_noise_rpm * kPi / 30 : (speed_direct ? 0.5 : 0.0);
  const double acc_noise = o.acc_noise_ms2.value_or(0.05);
  const double acc_pink = o.acc_pink_ms2.value_or(ideal ? 0.0 : 0.02);
  const int acc_bits = o.clean ? 0 : o.acc_bits.value_or(16);
  const double acc_range = o.acc_range_ms2.value_or(50.0);
  // The true sensor: the stated point plus the offset (the header states the point).
  const Eigen::Vector3d sp = probe->sensor().point;
  if (!o.sensor_offset_mm.empty()) {
    const Eigen::Vector3d truth =
        sp + 1e-3 * Eigen::Vector3d(o.sensor_offset_mm[0], o.sensor_offset_mm[1],
                                    o.sensor_offset_mm[2]);
    std::ostringstream os;
    os.precision(17);
    os << "\"[" << truth.x() * 1e3 << ", " << truth.y() * 1e3 << ", " << truth.z() * 1e3 << "] mm\"";
    file.Set("sensor.point", os.str(), true);
  }
  for (std::size_t i = 0; i < o.sensor_tilt_deg.size() && i < 3; ++i)
    bo.accelerometer_tilt_rad[i] = o.sensor_tilt_deg[i] * kPi / 180;
  // Fine model grid: 4x the bench rate (the emulator samples it). The raw
  // specific force goes in: EmulateBench applies the sensor high-pass itself
  // (high-passing here too would filter twice).
  const BenchChannels mc = SimulateBenchChannels(file, 4 * fs, /*sensor_highpass=*/false);
  bo.sample_rate_hz = fs;
  // File times t_file = t_true + offset; the file starts 0.1 s before the
  // motor is switched on (pre-start samples at rest, for the noise estimate).
  bo.t_start_s = -0.1 + std::max(0.0, o.trigger_offset_s);
  bo.t_end_s = mc.t.back() + std::min(0.0, o.trigger_offset_s);
  bo.trigger_offset_s = o.trigger_offset_s;
  bo.dropped_samples = o.dropped_samples;
  bo.nan_cells = o.nan_cells;
  bo.holes = o.holes;
  bo.hole_length_s = o.hole_length_s;
  bo.seed = o.seed;
  bo.accelerometer_highpass_hz = o.acc_highpass_hz.value_or(probe->sensor().highpass_hz);
  bo.accelerometer_position_m = std::array<double, 3>{sp.x(), sp.y(), sp.z()};
  std::vector<BenchChannel> ch;
  auto add = [&](const std::string& name, double noise, double lo, double hi, int bits,
                 double drift, double pink = 0.0) {
    BenchChannel c;
    c.name = name;
    c.values_si = mc.si.at(name);
    c.noise_sd_si = noise * k;
    c.adc_bits = o.clean ? 0 : bits;
    c.adc_min_si = lo;
    c.adc_max_si = hi;
    c.drift_rate_si_per_s = drift * k;
    c.pink_sd_si = pink * k;
    ch.push_back(c);
  };
  add("crank_angle_deg", speed_direct ? 0.001 : 0.0, -1e6, 1e6, 0, 0.0);  // direct: ~0.06 deg
  add("crank_speed_rpm", speed_noise_si, -1e4, 1e4, 0, 0.0);
  if (mc.si.count("cylinder_pressure_bar")) add("cylinder_pressure_bar", 2000.0, 0, 2e6, 16, 50.0);
  for (char ax : {'x', 'y', 'z'})  // IEPE accelerometer, 16-bit ADC over +-50 m/s^2
    add(std::string("acc_") + ax + "_ms2", acc_noise, -acc_range, acc_range, acc_bits, 0.0,
        acc_pink);
  return EmulateBench(mc.t, ch, bo);
}

}  // namespace sprung::validate
