#include "sprung/validate/diagnose.h"

#include <algorithm>
#include <boost/math/special_functions/gamma.hpp>
#include <cmath>
#include <set>
#include <sstream>

#include "sprung/errors.h"

namespace sprung::validate {

namespace {
std::string Num(double v, int p = 3) {
  std::ostringstream os;
  os.precision(p);
  os << v;
  return os.str();
}

double PerN(double chi2, std::size_t n) { return n ? chi2 / static_cast<double>(n) : 0.0; }

// The held-out chi2_eff of a model above the noise level limit (the chi2 / n
// below which the residual counts as noise, NoiseLevelLimit), >= 0.
double HeldOutExcess(const ModelFitSummary& m, const DiagnoseOptions& o) {
  const double n = static_cast<double>(m.n_holdout);
  return std::max(0.0, (m.chi2_holdout - n * NoiseLevelLimit(m.n_holdout, o)) * o.n_eff_ratio);
}

// Sigmas between the held-out falls of the step-1 winner and a rival
// (DiagnoseOptions::ambiguity_separation_sigmas): sqrt(D) / 2 with D the
// difference of the falls at the winner's noise level, 0 if the rival falls more.
double FallSeparationSigmas(const CandidateScore& winner, const CandidateScore& rival) {
  const double d = winner.holdout_drop_eff - rival.holdout_drop_eff;
  return 0.5 * std::sqrt(std::max(0.0, d) / std::max(1.0, winner.chi2_holdout_per_n));
}
}  // namespace

void DiagnoseOptions::Validate() const {
  if (!(n_eff_ratio > 0 && n_eff_ratio <= 1))
    throw InputError("diagnose: n_eff_ratio must be in (0, 1]");
  if (!(bic_threshold >= 0) || !(holdout_threshold >= 0) || !(placebo_margin >= 0))
    throw InputError("diagnose: thresholds must be >= 0");
  if (!(p_threshold > 0 && p_threshold <= 1))
    throw InputError("diagnose: p_threshold must be in (0, 1]");
  if (!(noise_sigmas > 0) || !(noise_slack >= 0) || !(noise_estimate_samples >= 0))
    throw InputError("diagnose: noise_sigmas must be > 0 and noise_slack >= 0");
  if (!(first_excess_fraction >= 0 && first_excess_fraction <= 1) ||
      !(later_step_fraction >= 0 && later_step_fraction <= 1) ||
      !(later_excess_fraction >= 0 && later_excess_fraction <= 1))
    throw InputError(
        "diagnose: first_excess_fraction, later_step_fraction and later_excess_fraction must be in "
        "[0, 1]");
  if (!(ambiguity_fraction >= 0)) throw InputError("diagnose: ambiguity_fraction must be >= 0");
  if (!(ambiguity_bic_fraction >= 0 && ambiguity_bic_fraction <= 1))
    throw InputError("diagnose: ambiguity_bic_fraction must be in [0, 1]");
  if (!(ambiguity_excess_ratio >= 0) || !(ambiguity_near_noise >= 1) ||
      !(ambiguity_excess_floor_sigmas >= 0))
    throw InputError(
        "diagnose: ambiguity_excess_ratio and ambiguity_excess_floor_sigmas must be >= 0 and "
        "ambiguity_near_noise >= 1");
  if (!(ambiguity_separation_sigmas >= 0) || !(ambiguity_min_sigmas >= 0))
    throw InputError(
        "diagnose: ambiguity_separation_sigmas and ambiguity_min_sigmas must be >= 0");
  if (max_steps < 1) throw InputError("diagnose: max_steps must be >= 1");
}

std::string VerdictName(VerdictKind kind) {
  switch (kind) {
    case VerdictKind::kOneFound:
      return "one effect found";
    case VerdictKind::kSeveralFound:
      return "several effects found";
    case VerdictKind::kNoneNoise:
      return "none found (residual consistent with noise)";
    case VerdictKind::kUnexplained:
      return "unexplained residual";
    case VerdictKind::kTooWeak:
      return "evidence too weak";
  }
  return "?";
}

InformationCriteria ComputeInformationCriteria(double chi2, std::size_t n, int k, double ratio) {
  InformationCriteria ic;
  ic.n_eff = std::max(1.0, static_cast<double>(n) * ratio);
  ic.chi2_eff = chi2 * ratio;
  ic.aic = ic.chi2_eff + 2.0 * k;
  ic.bic = ic.chi2_eff + k * std::log(ic.n_eff);
  return ic;
}

double ChiSquareSurvival(double x, double k) {
  if (!(k > 0)) throw InputError("ChiSquareSurvival: degrees of freedom must be > 0");
  if (!(x > 0)) return 1.0;
  if (!std::isfinite(x)) return 0.0;
  return boost::math::gamma_q(0.5 * k, 0.5 * x);
}

double NoiseLevelLimit(std::size_t n_holdout, const DiagnoseOptions& o) {
  const double ne = std::max(1.0, static_cast<double>(n_holdout) * o.n_eff_ratio);
  const double est = o.noise_estimate_samples > 0 ? 2.0 / o.noise_estimate_samples : 0.0;
  return 1.0 + o.noise_sigmas * std::sqrt(2.0 / ne + est) + o.noise_slack;
}

std::vector<CandidateScore> ScoreCandidates(const ModelFitSummary& base,
                                            const std::vector<ModelFitSummary>& candidates,
                                            const DiagnoseOptions& o, std::size_t tested) {
  o.Validate();
  if (tested == 0)
    for (const auto& c : candidates) tested += c.placebo ? 0 : 1;
  tested = std::max<std::size_t>(tested, 1);
  const auto ib =
      ComputeInformationCriteria(base.chi2_train, base.n_train, base.parameters, o.n_eff_ratio);
  const double hb = base.chi2_holdout * o.n_eff_ratio;
  std::vector<CandidateScore> out;
  for (const auto& c : candidates) {
    CandidateScore s;
    s.name = c.name;
    s.placebo = c.placebo;
    s.ok = c.ok;
    s.parameters = c.parameters;
    s.plausible = c.plausible;
    if (!c.plausible && !c.placebo)
      s.warning = c.name + ": " + c.plausibility_note + ": check the case";
    if (!c.ok) {
      s.delta_aic = s.delta_bic = HUGE_VAL;
      s.reason = "fit failed";
      out.push_back(s);
      continue;
    }
    if (c.n_train != base.n_train || c.n_holdout != base.n_holdout)
      throw InputError("diagnose: candidate '" + c.name +
                       "' was scored on other samples than the base model");
    const auto ic =
        ComputeInformationCriteria(c.chi2_train, c.n_train, c.parameters, o.n_eff_ratio);
    s.chi2_train_per_n = PerN(c.chi2_train, c.n_train);
    s.chi2_holdout_per_n = PerN(c.chi2_holdout, c.n_holdout);
    s.delta_aic = ic.aic - ib.aic;
    s.delta_bic = ic.bic - ib.bic;
    s.holdout_drop_eff = hb - c.chi2_holdout * o.n_eff_ratio;
    s.holdout_drop_rel = base.chi2_holdout > 0 ? 1.0 - c.chi2_holdout / base.chi2_holdout : 0.0;
    const int dk = std::max(1, c.parameters - base.parameters);
    s.p_value = ChiSquareSurvival(ib.chi2_eff - ic.chi2_eff, dk);
    s.p_value_adjusted = std::min(1.0, s.p_value * static_cast<double>(tested));
    const bool ic_ok = s.delta_bic <= -o.bic_threshold;
    const bool ho_ok = s.holdout_drop_eff >= o.holdout_threshold;
    const bool p_ok = s.p_value_adjusted <= o.p_threshold;
    const bool pl_ok = !o.require_plausible || c.plausible;
    s.accepted = ic_ok && ho_ok && p_ok && pl_ok && !c.placebo;
    if (s.accepted) {
      s.reason = "accepted: Delta BIC " + Num(s.delta_bic) + ", held-out chi2_eff falls by " +
                 Num(s.holdout_drop_eff) + ", p " + Num(s.p_value_adjusted, 2);
    } else if (!ic_ok) {
      s.reason = "Delta BIC " + Num(s.delta_bic) + " > -" + Num(o.bic_threshold) +
                 " (not enough improvement for its parameters)";
    } else if (!ho_ok) {
      s.reason = "held-out error does not fall (chi2_eff change " + Num(-s.holdout_drop_eff) + ")";
    } else if (!p_ok) {
      s.reason = "adjusted p-value " + Num(s.p_value_adjusted, 2) + " > " + Num(o.p_threshold, 2);
    } else if (!pl_ok) {
      s.reason = "implausible fitted values: " + c.plausibility_note;
    } else {
      s.reason = "placebo (non-physical control): would pass the criteria";
    }
    out.push_back(s);
  }
  std::stable_sort(out.begin(), out.end(), [](const CandidateScore& a, const CandidateScore& b) {
    if (a.ok != b.ok) return a.ok;
    return a.delta_bic < b.delta_bic;
  });
  for (std::size_t i = 0; i < out.size(); ++i) out[i].rank = static_cast<int>(i + 1);
  return out;
}

SelectionResult ForwardSelect(const ModelFitSummary& base,
                              const std::vector<SelectionCandidate>& library,
                              const StepFitter& fit, const DiagnoseOptions& o) {
  o.Validate();
  SelectionResult res;
  ModelFitSummary current = base;
  std::set<std::string> used_groups, improvers;
  bool too_weak = false;
  std::string too_weak_text;
  std::vector<const CandidateScore*> accepted_scores;
  double first_drop = 0;  // held-out chi2_eff fall of the step-1 winner
  for (int step = 1; step <= o.max_steps; ++step) {
    if (step > 1 && o.later_step_needs_excess &&
        PerN(current.chi2_holdout, current.n_holdout) <= NoiseLevelLimit(current.n_holdout, o))
      break;  // the accepted model fits to the noise: nothing left to attribute
    if (step > 1 && o.later_step_needs_free_offset && current.time_shift_at_limit) {
      res.verdict.form_note =
          "the trigger offset of the model with " + res.accepted.back() +
          " is refined to the limit of its range, so the residual left holds a timing error "
          "(step " + std::to_string(step) + " not fitted: a candidate would soak it up)";
      break;
    }
    // A later step must remove at least later_step_fraction of the first
    // step's held-out fall; a fit cannot remove more than the whole held-out
    // chi2_eff that is left (held-out samples are not fitted, chi2 >= 0). If
    // that is less, no candidate can pass and the step is not fitted (it
    // cost most of a file's time: a step with contact in every simulation,
    // session-8 stoppers s1007, 126 s, the first step 1814 -> 1.39).
    if (step > 1 && current.chi2_holdout * o.n_eff_ratio < o.later_step_fraction * first_drop) {
      res.verdict.form_note =
          "the held-out chi2_eff left, " + Num(current.chi2_holdout * o.n_eff_ratio) +
          ", is below " + Num(100 * o.later_step_fraction, 2) + " % of the first step's fall " +
          Num(first_drop) + ", so no further effect can pass (step " + std::to_string(step) +
          " not fitted)";
      break;
    }
    SelectionStep row;
    row.step = step;
    row.before = current;
    std::size_t physical = 0;
    for (const auto& c : library) {
      const std::string g = c.group.empty() ? c.name : c.group;
      if (!c.placebo && used_groups.count(g)) continue;
      if (!c.placebo && step > 1 && !improvers.count(c.name)) continue;
      row.tried.push_back(c.name);
      physical += c.placebo ? 0 : 1;
    }
    if (physical == 0) {
      if (step == 1) {
        row.note = "no physical candidate to try";
        res.steps.push_back(row);
      }
      break;
    }
    std::vector<ModelFitSummary> fits = fit(res.accepted, row.tried);
    if (fits.size() != row.tried.size())
      throw InputError("diagnose: the step fitter returned " + std::to_string(fits.size()) +
                       " fits for " + std::to_string(row.tried.size()) + " candidates");
    for (std::size_t i = 0; i < fits.size(); ++i)
      for (const auto& c : library)
        if (c.name == row.tried[i]) fits[i].placebo = c.placebo;
    row.ranked = ScoreCandidates(current, fits, o, physical);
    if (step == 1)
      for (const auto& s : row.ranked)
        if (!s.placebo && s.ok && s.delta_bic < 0) improvers.insert(s.name);
    const CandidateScore* winner = nullptr;
    const CandidateScore* placebo = nullptr;
    for (const auto& s : row.ranked) {
      if (s.accepted && !winner) winner = &s;
      if (s.placebo && s.ok && !placebo) placebo = &s;
    }
    if (winner && placebo && placebo->delta_bic - winner->delta_bic < o.placebo_margin) {
      row.note = "the best candidate " + winner->name + " (Delta BIC " + Num(winner->delta_bic) +
                 ") is not clearly better than the placebo " + placebo->name + " (Delta BIC " +
                 Num(placebo->delta_bic) + ")";
      for (auto& s : row.ranked)
        if (s.name == winner->name) {
          s.accepted = false;
          s.reason = "not accepted: a placebo comes within " + Num(o.placebo_margin) +
                     " of its BIC";
        }
      // At step 1 with the base already at the noise level there is nothing
      // to explain: a physical candidate that does no better than a placebo
      // is noise fitted, and the verdict is "none found", not "too weak"
      // (tachometer null files: a placebo at Delta BIC -39 on the accelerometers).
      if (step == 1 && PerN(base.chi2_holdout, base.n_holdout) > NoiseLevelLimit(base.n_holdout, o)) {
        too_weak = true;
        too_weak_text = row.note;
      }
      res.steps.push_back(row);
      break;
    }
    if (!winner) {
      const bool placebo_passes = placebo && placebo->delta_bic <= -o.bic_threshold &&
                                  placebo->holdout_drop_eff >= o.holdout_threshold;
      row.note = step == 1 ? "no candidate passes" : "no further candidate passes on top of the accepted ones";
      if (step == 1 && placebo_passes &&
          PerN(base.chi2_holdout, base.n_holdout) > NoiseLevelLimit(base.n_holdout, o)) {
        too_weak = true;
        too_weak_text = "no physical candidate is accepted, but the placebo " + placebo->name +
                        " improves the fit (Delta BIC " + Num(placebo->delta_bic) + ")";
      }
      res.steps.push_back(row);
      break;
    }
    if (step == 1) {
      first_drop = winner->holdout_drop_eff;
      const double excess = HeldOutExcess(current, o);
      const double of_excess = excess > 0 ? first_drop / excess : 1.0;
      if (of_excess < o.first_excess_fraction) {
        row.note = "the best candidate " + winner->name + " removes only " +
                   Num(100 * of_excess, 2) + " % of the held-out excess over the noise (needs " +
                   Num(100 * o.first_excess_fraction, 2) +
                   " %): what is missing is mostly not in the library, or the noise weights do "
                   "not fit the measurement chain";
        for (auto& s : row.ranked)
          if (s.name == winner->name) {
            s.accepted = false;
            s.reason = "not accepted: explains only " + Num(100 * of_excess, 2) +
                       " % of the excess over the noise";
          }
        too_weak = true;
        too_weak_text = row.note;
        res.steps.push_back(row);
        break;
      }
      const CandidateScore* rival = nullptr;
      const double noise_limit = NoiseLevelLimit(base.n_holdout, o);
      // A passing physical candidate of another group than the winner's
      // (another form of the same effect names the same thing).
      auto group_of = [&](const std::string& n) {
        for (const auto& c : library)
          if (c.name == n && !c.group.empty()) return c.group;
        return n;
      };
      const std::string winner_group = group_of(winner->name);
      auto other_passing = [&](const CandidateScore& s) {
        return !s.placebo && s.ok && &s != winner && s.accepted && group_of(s.name) != winner_group;
      };
      if (o.ambiguity_fraction > 0) {
        for (const auto& s : row.ranked) {
          if (!other_passing(s)) continue;
          // A rival comes close on the training data too (a candidate that
          // barely passes with a lucky held-out fall is no rival).
          if (s.delta_bic > o.ambiguity_bic_fraction * winner->delta_bic) continue;
          // The fit tells them apart: the winner takes the held-out residual
          // to the noise level, the rival leaves it above.
          if (o.ambiguity_fit_separates && winner->chi2_holdout_per_n <= noise_limit &&
              s.chi2_holdout_per_n > noise_limit)
            continue;
          // ... or the winner comes near it and the rival leaves several
          // times its excess (DiagnoseOptions::ambiguity_excess_ratio).
          // The winner's excess counts as at least ambiguity_excess_floor_sigmas
          // sigma of the held-out chi2 / n, sqrt(2 / n_eff).
          const double excess_floor =
              o.ambiguity_excess_floor_sigmas *
              std::sqrt(2.0 / std::max(1.0, static_cast<double>(base.n_holdout) * o.n_eff_ratio));
          if (o.ambiguity_excess_ratio > 0 && s.chi2_holdout_per_n > winner->chi2_holdout_per_n &&
              winner->chi2_holdout_per_n <= o.ambiguity_near_noise * noise_limit &&
              s.chi2_holdout_per_n - 1 >=
                  o.ambiguity_excess_ratio *
                      std::max(winner->chi2_holdout_per_n - 1, excess_floor))
            continue;
          // ... or both reach the noise level and the rival's held-out error
          // is significantly worse (DiagnoseOptions::ambiguity_separation_sigmas).
          if (o.ambiguity_separation_sigmas > 0 && winner->chi2_holdout_per_n <= noise_limit &&
              FallSeparationSigmas(*winner, s) >= o.ambiguity_separation_sigmas)
            continue;
          if (!rival || s.holdout_drop_eff > rival->holdout_drop_eff) rival = &s;
        }
      }
      bool by_share = rival && rival->holdout_drop_eff >= o.ambiguity_fraction * first_drop;
      // Within ambiguity_min_sigmas of the winner's fall, any passing
      // candidate of another group is a rival, whatever its shares (its
      // training BIC included: session-9 blind motor_torque_lag s1022,
      // friction_ripple named with bearing_friction 1.2 sigma behind at a
      // BIC share of 0.69).
      bool by_sigmas = false;
      if (!by_share && o.ambiguity_fraction > 0 && o.ambiguity_min_sigmas > 0) {
        for (const auto& s : row.ranked) {
          if (!other_passing(s) || FallSeparationSigmas(*winner, s) >= o.ambiguity_min_sigmas)
            continue;
          if (!by_sigmas || s.holdout_drop_eff > rival->holdout_drop_eff) rival = &s;
          by_sigmas = true;
        }
      }
      const double rival_sigmas = rival ? FallSeparationSigmas(*winner, *rival) : 0.0;
      if (by_share || by_sigmas) {
        const double share = first_drop > 0 ? rival->holdout_drop_eff / first_drop : 1.0;
        row.note = "ambiguous: " + winner->name + " or " + rival->name + ": " + rival->name +
                   " removes " + Num(100 * share, 3) + " % of what " + winner->name +
                   " removes from the held-out error (Delta BIC " + Num(rival->delta_bic) +
                   " against " + Num(winner->delta_bic) + "; " +
                   (by_share ? "ambiguous from " + Num(100 * o.ambiguity_fraction, 2) + " %"
                             : "the falls differ by " + Num(rival_sigmas, 2) +
                                   " sigma, ambiguous below " + Num(o.ambiguity_min_sigmas, 2)) +
                   "): the data do not tell these effects apart; fit each with --candidates "
                   "and check which form the bench can have";
        for (auto& s : row.ranked)
          if (s.name == winner->name) {
            s.accepted = false;
            s.reason = "not accepted: ambiguous with " + rival->name;
          }
        too_weak = true;
        too_weak_text = row.note;
        res.verdict.ambiguous_with = rival->name;
        res.steps.push_back(row);
        break;
      }
    } else {
      // Effect size of a later step (DiagnoseOptions::later_step_fraction,
      // later_excess_fraction): the residual left after the first step is
      // structured, so the likelihood-ratio test alone would attribute any
      // part of it to whichever candidate absorbs that part.
      const double excess = HeldOutExcess(current, o);
      const double of_first = first_drop > 0 ? winner->holdout_drop_eff / first_drop : 0.0;
      const double of_excess = excess > 0 ? winner->holdout_drop_eff / excess : 1.0;
      if (of_first < o.later_step_fraction || of_excess < o.later_excess_fraction) {
        std::ostringstream why;
        why << winner->name << " passes the likelihood-ratio test on top of " << res.accepted.back()
            << " but is too small to be a second effect: its held-out "
            << "chi2_eff fall " << Num(winner->holdout_drop_eff) << " is " << Num(100 * of_first, 2)
            << " % of the first step's (needs " << Num(100 * o.later_step_fraction, 2) << " %) and "
            << Num(100 * of_excess, 2) << " % of the excess left above the noise (needs "
            << Num(100 * o.later_excess_fraction, 2) << " %)";
        row.note = why.str();
        for (auto& s : row.ranked)
          if (s.name == winner->name) {
            s.accepted = false;
            s.reason = "not accepted: effect too small for a later step (" +
                       Num(100 * of_first, 2) + " % of the first step's fall, " +
                       Num(100 * of_excess, 2) + " % of the excess left)";
          }
        res.verdict.form_note = row.note;
        res.steps.push_back(row);
        break;
      }
    }
    // Accept the winner conditionally on the ones before it.
    for (std::size_t i = 0; i < fits.size(); ++i)
      if (fits[i].name == winner->name) row.after = fits[i];
    row.added = winner->name;
    res.accepted.push_back(winner->name);
    for (const auto& c : library)
      if (c.name == winner->name) used_groups.insert(c.group.empty() ? c.name : c.group);
    current = row.after;
    res.steps.push_back(row);
    if (step == o.max_steps) res.steps.back().note = "max_steps reached";
  }
  res.final_model = current;
  // The winners' scores, for the sentence (the rows are final now).
  for (const auto& st : res.steps)
    for (const auto& s : st.ranked)
      if (s.name == st.added && !st.added.empty()) accepted_scores.push_back(&s);

  DiagnoseVerdict& v = res.verdict;
  v.noise_limit_per_n = NoiseLevelLimit(base.n_holdout, o);
  const double base_ho = PerN(base.chi2_holdout, base.n_holdout);
  std::ostringstream os;
  if (res.accepted.empty()) {
    v.residual_at_noise = base_ho <= v.noise_limit_per_n;
    if (too_weak) {
      v.kind = VerdictKind::kTooWeak;
      os << "Evidence too weak: " << too_weak_text << ".";
    } else if (v.residual_at_noise) {
      v.kind = VerdictKind::kNoneNoise;
      os << "No effect found: the residual is consistent with noise (held-out chi2/n "
         << Num(base_ho) << " <= " << Num(v.noise_limit_per_n) << ") and no candidate passes";
      if (!res.steps.empty() && res.steps.front().note.find("placebo") != std::string::npos)
        os << " clearly (" << res.steps.front().note << ")";
      os << ".";
    } else {
      v.kind = VerdictKind::kUnexplained;
      os << "Unexplained residual: held-out chi2/n " << Num(base_ho) << " is above the noise level "
         << Num(v.noise_limit_per_n) << " and no candidate explains it.";
    }
    v.sentence = os.str();
    return res;
  }
  v.found = res.accepted;
  const double final_ho = PerN(current.chi2_holdout, current.n_holdout);
  v.residual_at_noise = final_ho <= v.noise_limit_per_n;
  if (res.accepted.size() == 1) {
    const CandidateScore& w = *accepted_scores.front();
    v.kind = VerdictKind::kOneFound;
    os << "One effect found: " << w.name << " (Delta BIC " << Num(w.delta_bic) << ", p "
       << Num(w.p_value_adjusted, 2) << ", held-out chi2/n " << Num(base_ho) << " -> "
       << Num(final_ho) << ").";
  } else {
    v.kind = VerdictKind::kSeveralFound;
    os << "Several effects found, each accepted on top of the ones before it: ";
    for (std::size_t i = 0; i < accepted_scores.size(); ++i) {
      const CandidateScore& w = *accepted_scores[i];
      os << (i ? ", then " : "") << w.name << " (step " << i + 1 << ": Delta BIC "
         << Num(w.delta_bic) << ", p " << Num(w.p_value_adjusted, 2) << ", held-out chi2/n -> "
         << Num(w.chi2_holdout_per_n) << ")";
    }
    os << ".";
  }
  for (const auto* w : accepted_scores)
    if (!w->warning.empty()) v.warnings.push_back(w->warning);
  for (const auto& w : v.warnings) os << " Warning: " << w << ".";
  if (v.residual_at_noise)
    os << " With " << (res.accepted.size() == 1 ? "it" : "them")
       << " the residual is at the noise level (limit " << Num(v.noise_limit_per_n) << ").";
  else
    os << " A residual above the noise level remains (limit " << Num(v.noise_limit_per_n)
       << "): something else is still missing.";
  const SelectionStep& last = res.steps.back();
  if (last.added.empty() && !last.note.empty() && last.note.find("placebo") != std::string::npos)
    os << " At step " << last.step << " " << last.note << ", so it is not added.";
  if (!v.form_note.empty())
    os << " At step " << last.step << " " << v.form_note
       << ": what is left is more likely the form of "
       << (res.accepted.size() == 1 ? res.accepted.front() : "the accepted effects")
       << " or the measurement chain than another effect.";
  v.sentence = os.str();
  return res;
}


}  // namespace sprung::validate
