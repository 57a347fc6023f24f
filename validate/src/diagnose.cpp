#include "sprung/validate/diagnose.h"

#include <algorithm>
#include <cmath>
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
}  // namespace

void DiagnoseOptions::Validate() const {
  if (!(n_eff_ratio > 0 && n_eff_ratio <= 1))
    throw InputError("diagnose: n_eff_ratio must be in (0, 1]");
  if (!(bic_threshold >= 0) || !(holdout_threshold >= 0) || !(placebo_margin >= 0))
    throw InputError("diagnose: thresholds must be >= 0");
  if (!(noise_sigmas > 0) || !(noise_slack >= 0) || !(noise_estimate_samples >= 0))
    throw InputError("diagnose: noise_sigmas must be > 0 and noise_slack >= 0");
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
      return "evidence too weak (a placebo competes)";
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

double NoiseLevelLimit(std::size_t n_holdout, const DiagnoseOptions& o) {
  const double ne = std::max(1.0, static_cast<double>(n_holdout) * o.n_eff_ratio);
  const double est = o.noise_estimate_samples > 0 ? 2.0 / o.noise_estimate_samples : 0.0;
  return 1.0 + o.noise_sigmas * std::sqrt(2.0 / ne + est) + o.noise_slack;
}

std::vector<CandidateScore> ScoreCandidates(const ModelFitSummary& base,
                                            const std::vector<ModelFitSummary>& candidates,
                                            const DiagnoseOptions& o) {
  o.Validate();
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
    s.chi2_train_per_n = c.n_train ? c.chi2_train / static_cast<double>(c.n_train) : 0;
    s.chi2_holdout_per_n = c.n_holdout ? c.chi2_holdout / static_cast<double>(c.n_holdout) : 0;
    s.delta_aic = ic.aic - ib.aic;
    s.delta_bic = ic.bic - ib.bic;
    s.holdout_drop_eff = hb - c.chi2_holdout * o.n_eff_ratio;
    s.holdout_drop_rel = base.chi2_holdout > 0 ? 1.0 - c.chi2_holdout / base.chi2_holdout : 0.0;
    const bool ic_ok = s.delta_bic <= -o.bic_threshold;
    const bool ho_ok = s.holdout_drop_eff >= o.holdout_threshold;
    const bool pl_ok = !o.require_plausible || c.plausible;
    s.accepted = ic_ok && ho_ok && pl_ok && !c.placebo;
    if (s.accepted) {
      s.reason = "accepted: Delta BIC " + Num(s.delta_bic) + ", held-out chi2_eff falls by " +
                 Num(s.holdout_drop_eff);
    } else if (!ic_ok) {
      s.reason = "Delta BIC " + Num(s.delta_bic) + " > -" + Num(o.bic_threshold) +
                 " (not enough improvement for its parameters)";
    } else if (!ho_ok) {
      s.reason = "held-out error does not fall (chi2_eff change " + Num(-s.holdout_drop_eff) + ")";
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

DiagnoseVerdict DecideVerdict(const ModelFitSummary& base,
                              const std::vector<CandidateScore>& ranked,
                              const ModelFitSummary* winner_fit, const ModelFitSummary* combined,
                              const DiagnoseOptions& o) {
  o.Validate();
  DiagnoseVerdict v;
  v.noise_limit_per_n = NoiseLevelLimit(base.n_holdout, o);
  const double base_ho =
      base.n_holdout ? base.chi2_holdout / static_cast<double>(base.n_holdout) : 0;
  const CandidateScore* winner = nullptr;
  const CandidateScore* best_placebo = nullptr;
  for (const auto& s : ranked) {
    if (s.accepted && !winner) winner = &s;
    if (s.placebo && s.ok && !best_placebo) best_placebo = &s;
    if (s.accepted) v.found.push_back(s.name);
  }
  std::ostringstream os;
  if (!winner) {
    v.residual_at_noise = base_ho <= v.noise_limit_per_n;
    if (best_placebo && best_placebo->delta_bic <= -o.bic_threshold &&
        best_placebo->holdout_drop_eff >= o.holdout_threshold && !v.residual_at_noise) {
      v.kind = VerdictKind::kTooWeak;
      os << "No physical candidate is accepted, but the placebo " << best_placebo->name
         << " improves the fit (Delta BIC " << Num(best_placebo->delta_bic)
         << "): the evidence is too weak to name an effect.";
    } else if (v.residual_at_noise) {
      v.kind = VerdictKind::kNoneNoise;
      os << "No effect found: the residual is consistent with noise (held-out chi2/n "
         << Num(base_ho) << " <= " << Num(v.noise_limit_per_n) << ") and no candidate passes.";
    } else {
      v.kind = VerdictKind::kUnexplained;
      os << "Unexplained residual: held-out chi2/n " << Num(base_ho) << " is above the noise level "
         << Num(v.noise_limit_per_n) << " and no candidate explains it.";
    }
    v.sentence = os.str();
    return v;
  }
  // A placebo close to (or better than) the winner: evidence too weak.
  if (best_placebo && best_placebo->delta_bic - winner->delta_bic < o.placebo_margin) {
    v.kind = VerdictKind::kTooWeak;
    os << "The best candidate " << winner->name << " (Delta BIC " << Num(winner->delta_bic)
       << ") is not clearly better than the placebo " << best_placebo->name << " (Delta BIC "
       << Num(best_placebo->delta_bic) << "): the evidence is too weak.";
    v.sentence = os.str();
    return v;
  }
  const double win_ho = winner->chi2_holdout_per_n;
  v.residual_at_noise = win_ho <= v.noise_limit_per_n;
  bool several = false;
  if (combined && winner_fit && v.found.size() > 1 && combined->ok) {
    const auto iw = ComputeInformationCriteria(winner_fit->chi2_train, winner_fit->n_train,
                                               winner_fit->parameters, o.n_eff_ratio);
    const auto ic = ComputeInformationCriteria(combined->chi2_train, combined->n_train,
                                               combined->parameters, o.n_eff_ratio);
    const double ho_drop = (winner_fit->chi2_holdout - combined->chi2_holdout) * o.n_eff_ratio;
    several = ic.bic - iw.bic <= -o.bic_threshold && ho_drop >= o.holdout_threshold;
    if (several) {
      const double cho = combined->n_holdout
                             ? combined->chi2_holdout / static_cast<double>(combined->n_holdout)
                             : 0;
      v.residual_at_noise = cho <= v.noise_limit_per_n;
    }
  }
  if (several) {
    v.kind = VerdictKind::kSeveralFound;
    os << "Several effects found: ";
    for (std::size_t i = 0; i < v.found.size(); ++i) os << (i ? ", " : "") << v.found[i];
    os << " (together they beat the best one alone).";
  } else {
    v.found.resize(1);
    v.kind = VerdictKind::kOneFound;
    os << "One effect found: " << winner->name << " (Delta BIC " << Num(winner->delta_bic)
       << ", held-out chi2/n " << Num(base_ho) << " -> " << Num(win_ho) << ").";
  }
  if (v.residual_at_noise)
    os << " With it the residual is at the noise level (limit " << Num(v.noise_limit_per_n) << ").";
  else
    os << " A residual above the noise level remains (limit " << Num(v.noise_limit_per_n)
       << "): something else is still missing.";
  v.sentence = os.str();
  return v;
}

}  // namespace sprung::validate
