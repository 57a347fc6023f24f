// Where does the model fail? Given residuals (model minus measured, after
// identical processing) per channel, named time windows and optionally the
// crank angle, this splits the residual energy by channel x window, by
// frequency band and by crank order, ranks the cells and writes English
// sentences such as
//   "residual in acc_y_ms2 is concentrated near 13.0 Hz in the start window
//    (62 % of its energy there; ...); the nearest model mode is yaw at 11.2 Hz".
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "sprung/validate/metrics.h"
#include "sprung/validate/spectrum.h"

namespace sprung::validate {

/// One residual channel on the common time grid.
struct ResidualChannel {
  std::string name;            ///< e.g. "acc_y_ms2"
  std::vector<double> values;  ///< model - measured, channel SI unit; NaN allowed (filled, noted)
  /// Normaliser in the channel unit (e.g. the measured range in the window of
  /// interest); energies are of values / scale, so channels of different
  /// units can be ranked together. 1 = raw unit^2.
  double scale = 1.0;
};

/// A model mode to name in the sentences.
struct ModelMode {
  std::string name;        ///< e.g. "yaw"
  double frequency_hz = 0; ///< Hz
};

struct LocalizeOptions {
  /// Bands for the band split; empty: octave bands from 1 Hz to fs/2.
  std::vector<Band> bands;
  /// The "near f" band around the residual's spectral peak: [f / r, f r),
  /// r = 2^(1/6) (one third octave) by default.
  double peak_band_ratio = 1.122462048309373;
  int max_order = 12;            ///< crank orders 1..max_order
  double order_half_width = 0.25;///< orders within k +- w count to order k (widened to 1.5 bins)
  int samples_per_rev = 64;      ///< angle resampling for the order split
  std::size_t max_findings = 10; ///< sentences produced
  double min_share = 0.05;       ///< cells below this share of all residual energy are not reported
  void Validate() const;         ///< throws InputError
};

/// Residual energy of one channel in one window.
struct ResidualCell {
  std::string channel, window;
  double t0_s = 0, t1_s = 0;
  std::size_t samples = 0;
  double energy = 0;            ///< sum (r/scale)^2 dt, (unit/scale)^2 s
  double mean_square = 0;       ///< energy / duration
  double share_of_channel = 0;  ///< energy / sum over this channel's windows
  double share_of_all = 0;      ///< energy / sum over all cells
  double mean = 0;              ///< mean residual in the window, channel unit (not scaled)
  double offset_share = 0;      ///< (mean/scale)^2 / mean_square: energy share of the offset
  double peak_frequency_hz = 0; ///< dominant frequency of the residual in the window (NaN if none)
  double peak_band_share = 0;   ///< fraction of the window's residual power near the peak
  std::vector<double> band_share;  ///< per LocalizeOptions band (fraction of window power)
  bool orders_available = false;
  std::vector<double> order_share; ///< index k-1 = order k, fraction of the order-domain power
  int top_order = 0;            ///< order with the largest share (0 if not available)
  double top_order_share = 0;
};

/// A ranked statement.
struct Finding {
  std::string channel, window;
  double frequency_hz = 0;    ///< peak frequency, Hz
  double share_in_window = 0; ///< power share near the peak within the window
  double share_of_channel = 0;
  double share_of_all = 0;    ///< ranking key
  std::string nearest_mode;   ///< empty if no modes given
  double nearest_mode_hz = 0;
  int top_order = 0;
  double top_order_share = 0;
  std::string sentence;       ///< the English sentence
};

struct Localization {
  std::vector<Band> bands;           ///< the bands used for band_share
  std::vector<ResidualCell> cells;   ///< channel-major, windows in the given order
  std::vector<Finding> findings;     ///< ranked, largest share_of_all first
  std::vector<std::string> notes;    ///< NaN filled, windows skipped, ...
  /// All finding sentences, one per line.
  std::string Summary() const;
};

/// Localises residual energy.
/// @param t common time grid, s, uniform (the measurement grid).
/// @param residuals one per channel, each of t.size() samples.
/// @param windows named windows [t0, t1) (may overlap; shares are then per window).
/// @param modes model modes for the "nearest mode" clause (may be empty).
/// @param crank_angle_rad crank angle on t (rad), or nullptr: the order split
///        uses the longest strictly increasing part of each window (>= 2 revolutions).
/// Throws InputError for mismatched lengths, empty windows list, bad scales.
Localization LocalizeResiduals(const std::vector<double>& t,
                               const std::vector<ResidualChannel>& residuals,
                               const std::vector<TimeWindow>& windows,
                               const std::vector<ModelMode>& modes,
                               const std::vector<double>* crank_angle_rad,
                               const LocalizeOptions& options = {});

}  // namespace sprung::validate
