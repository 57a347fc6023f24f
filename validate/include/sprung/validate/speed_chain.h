// The crank-speed measurement chains of a test bench, one implementation for
// the bench emulator (synth.h, which applies them to the true angle) and the
// fits (fit.h, which apply them to the model's angle so that model and bench
// speed are alike): the encoder's quantised angle and its centred difference,
// the tachometer's pulse-interval speed; and the detection of the chain from
// the data of a file whose header does not say (DetectSpeedChain).
// docs/measurements.md ("Measurement chains", "Speed chain detection").
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "sprung/validate/measurement.h"

namespace sprung::validate {

/// Default tachometer timeout: the speed reads 0 when the last pulse is older, s.
inline constexpr double kDefaultTachoTimeoutS = 0.1;

/// Encoder angle: floor(theta / q) q, q = 2 pi / counts_per_rev (index at 0 rad = TDC).
/// @param theta_rad angle, rad.  @param counts_per_rev counts per revolution (> 0).
std::vector<double> EncoderAngle(const std::vector<double>& theta_rad, int counts_per_rev);

/// Centred difference over h samples either side, one-sided near the ends:
/// (x[i+h] - x[i-h]) / (t[i+h] - t[i-h]) (x unit per s).
/// @param t s, increasing, same length as x.  @param h samples, >= 1.
std::vector<double> CentredDifference(const std::vector<double>& t, const std::vector<double>& x,
                                      std::size_t h);

/// Tachometer speed (rad/s) at times t_query (s, increasing): a pulse each
/// time the angle passes a multiple of 2 pi / pulses_per_rev (crossing time
/// interpolated linearly on the angle's grid t_angle; reversals ignored); at
/// each query time the speed is (2 pi / P) / (t_k - t_{k-1}) of the last two
/// pulses at or before it (zero-order hold), 0 before the second pulse or
/// when the last pulse is older than timeout_s (s).
/// @param theta_rad angle on t_angle (s, increasing), rad.
std::vector<double> TachometerSpeed(const std::vector<double>& t_angle,
                                    const std::vector<double>& theta_rad, int pulses_per_rev,
                                    double timeout_s, const std::vector<double>& t_query);

/// The speed chain found in the data of a measurement.
struct DetectedSpeedChain {
  /// "encoder", "tachometer", "direct" (the speed varies from sample to sample
  /// off any lattice), or "" (there is no crank_speed_rpm, or it fits none).
  std::string kind;
  int encoder_counts_per_rev = 0;  ///< encoder: counts per revolution
  double smoothing_s = 0;          ///< encoder: differentiation window 2 h dt, s
  int tacho_pulses_per_rev = 0;    ///< tachometer: pulses per revolution
  double tacho_timeout_s = 0;      ///< tachometer: timeout, s (kDefaultTachoTimeoutS if unseen)
  std::string note;                ///< what was found and from which evidence, one sentence
};

/// Detects the speed chain from the data:
/// - encoder: the differences of crank_angle_deg are whole multiples of one
///   count q = 2 pi / N (N found as the q that makes them so) and the speed
///   column equals the angle's centred difference over h samples for one h;
/// - tachometer: while the crank turns the speed holds its value for whole
///   runs of samples (at least kTachoHeldFraction of the consecutive pairs
///   equal) off any count lattice; P from the held values and the times at
///   which they change, sum(2 pi / v_k) / sum(t_k - t_{k-1}) over the changes,
///   checked against crank_angle_deg when the file has it; the timeout from
///   the last held value's drop to 0;
/// - direct: neither, the speed changes at nearly every sample.
/// Never throws for odd data: kind "" with a note instead.
DetectedSpeedChain DetectSpeedChain(const Measurement& m);

/// Fraction of consecutive equal speed samples (while turning) above which a
/// speed off the encoder lattice is taken for a tachometer's held value.
inline constexpr double kTachoHeldFraction = 0.2;

}  // namespace sprung::validate
