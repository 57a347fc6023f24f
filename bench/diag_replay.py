#!/usr/bin/env python3
"""Replays the forward-selection decision of `sprung diagnose` on the
diagnose.json files of a scorecard run, with other acceptance rules, without
refitting anything (a development aid for issue 14; the decision itself lives
in validate/src/diagnose.cpp).

    bench/diag_replay.py results/diag_s5_tuning/tuning [--later-frac F] [--later-excess E] ...

Exact for every rule that only stops the selection earlier than the run did
(the fits of the steps it keeps are in the file); a step the run did not fit
counts as "nothing more passes".
"""
import argparse, json, math, os, sys
from collections import Counter


def load(d):
    out = []
    for name in sorted(os.listdir(d)):
        sp = os.path.join(d, name, "score.json")
        dp = os.path.join(d, name, "diagnose", "diagnose.json")
        if not os.path.exists(sp):
            continue
        s = json.load(open(sp))
        j = json.load(open(dp)) if os.path.exists(dp) else None
        out.append((name, s, j))
    return out


# Other library effects a class's files hold (diag_scorecard's
# EffectClass::also_holds; for score.json files written before it existed).
ALSO_HOLDS = {"sensor_position+tilt": ["sensor_orientation"]}


def categorise(expected, verdict, found, holds=()):
    """holds: other effects the file holds; a verdict naming only held
    effects is right (the scorecard's rule since session 7; () = the old rule)."""
    if verdict is None:
        return "failed"
    if verdict.startswith("evidence too weak"):
        return "too_weak"
    if not expected:
        return "right" if verdict.startswith("none found") else "false_alarm"
    if not (verdict.startswith("one effect") or verdict.startswith("several")):
        return "missed"
    def held(f):
        return f.startswith(expected) or any(f.startswith(h) for h in holds)
    n_held = sum(1 for f in found if held(f))
    if n_held == len(found) and (len(found) == 1 or holds):
        return "right"
    if n_held:
        return "wrong_list"
    return "confident_wrong"


def sep_sigmas(w, x):
    """Sigmas of the held-out difference between the falls of the winner w
    and a rival x (DiagnoseOptions::ambiguity_separation_sigmas): D =
    drop_w - drop_x in chi2_eff at the winner's noise level (divided by its
    held-out chi2/n when above 1), sd 2 sqrt(D) if the winner is the truth."""
    d = w["holdout_drop_eff"] - x["holdout_drop_eff"]
    return math.sqrt(max(d, 0.0) / max(w["chi2_per_n_holdout"], 1.0)) / 2.0


def decide(j, a):
    """Returns (verdict, found, detail)."""
    n_ho = j["n_holdout"]
    r = j["n_eff_ratio"]
    lim = j["noise_limit_chi2_per_n"]
    steps = j["steps"]
    found = []
    first_drop = None
    detail = []
    base_ho = j["base"]["chi2_per_n_holdout"]
    cur_ho = base_ho
    for k, st in enumerate(steps):
        if k > 0 and a.noise_stop and cur_ho <= lim:
            break  # the accepted model fits to the noise: no later step
        ranked = [x for x in st["ranked"] if x.get("fit_status") != "failed" and math.isfinite(x["delta_bic"])]
        before_ho = st["chi2_per_n_holdout_before"]
        phys = [x for x in ranked if not x["placebo"]]
        plac = [x for x in ranked if x["placebo"]]
        ntried = max(1, len(phys))
        winner = None
        for x in sorted(phys, key=lambda x: x["delta_bic"]):
            dk = 1
            p_adj = min(1.0, x["p_value"] * ntried)
            ok = (x["delta_bic"] <= -a.bic and x["holdout_drop_eff"] >= a.holdout and p_adj <= a.p)
            if not ok:
                continue
            winner = x
            break
        if winner is None:
            if k == 0:  # nothing passes at step 1: the run's own verdict
                return j["verdict"], [], "orig"
            break
        # placebo competition
        bp = min((x["delta_bic"] for x in plac), default=math.inf)
        if bp - winner["delta_bic"] < a.placebo_margin:
            if k == 0:
                if a.placebo_at_noise and base_ho <= lim:
                    return "none found", [], "placebo, base at the noise level"
                return "evidence too weak", [], "placebo"
            break
        drop = winner["holdout_drop_eff"]
        excess_eff = max(0.0, (before_ho - lim) * n_ho * r)
        after_ho = winner["chi2_per_n_holdout"]
        if k == 0:
            first_drop = drop
            frac_excess = drop / excess_eff if excess_eff > 0 else 1.0
            detail.append("%s drop %.3g exc %.3g (%.2f) ho %.3g->%.3g" % (winner["name"], drop, excess_eff, frac_excess, before_ho, after_ho))
            if frac_excess < a.first_excess:
                return "evidence too weak", [], "first step explains %.2f of the excess" % frac_excess
            # Ambiguity (DiagnoseOptions::ambiguity_fraction): a passing
            # candidate of another group removing nearly as much.
            def grp(x):
                return x.get("group") or x["name"]
            rivals = [x for x in phys if x["name"] != winner["name"] and grp(x) != grp(winner)
                      and x["delta_bic"] <= -a.bic and x["holdout_drop_eff"] >= a.holdout
                      and min(1.0, x["p_value"] * ntried) <= a.p
                      and x["delta_bic"] <= a.ambiguity_bic * winner["delta_bic"]
                      and not (a.ambiguity_fit and winner["chi2_per_n_holdout"] <= lim
                               and x["chi2_per_n_holdout"] > lim)
                      and not (a.ambiguity_excess > 0
                               and (x["chi2_per_n_holdout"] > lim if a.ambiguity_floor == 0 else
                                    x["chi2_per_n_holdout"] > winner["chi2_per_n_holdout"])
                               and winner["chi2_per_n_holdout"] <= a.ambiguity_near * lim
                               and x["chi2_per_n_holdout"] - 1 >= a.ambiguity_excess * max(
                                   winner["chi2_per_n_holdout"] - 1,
                                   a.ambiguity_floor * math.sqrt(2.0 / max(1.0, n_ho * r))))
                      and not (a.ambiguity_sep > 0
                               and winner["chi2_per_n_holdout"] <= a.ambiguity_sep_near * lim
                               and sep_sigmas(winner, x) >= a.ambiguity_sep)]
            if a.min_z_any_bic and a.ambiguity > 0:
                close = [x for x in phys if x["name"] != winner["name"] and grp(x) != grp(winner)
                         and x["delta_bic"] <= -a.bic and x["holdout_drop_eff"] >= a.holdout
                         and min(1.0, x["p_value"] * ntried) <= a.p
                         and sep_sigmas(winner, x) < a.ambiguity_min_z]
                if close:
                    return "evidence too weak", [], "ambiguous %s or %s (%.2f sigma, any BIC share)" % (
                        winner["name"], close[0]["name"], sep_sigmas(winner, close[0]))
            if rivals:
                ru = max(rivals, key=lambda x: x["holdout_drop_eff"])
                share = ru["holdout_drop_eff"] / drop if drop > 0 else 1.0
                bic_share = ru["delta_bic"] / winner["delta_bic"] if winner["delta_bic"] < 0 else 1.0
                zr = sep_sigmas(winner, ru)
                detail.append("rival %s %.2f (BIC %.2f, %.2f sigma)" % (ru["name"], share, bic_share, zr))
                if a.ambiguity > 0 and (share >= a.ambiguity or zr < a.ambiguity_min_z):
                    return "evidence too weak", [], "ambiguous %s or %s (%.2f)" % (winner["name"], ru["name"], share)
        else:
            rel1 = drop / first_drop
            frac_excess = drop / excess_eff if excess_eff > 0 else 1.0
            detail.append("%s drop %.3g rel1 %.3g exc %.2f ho %.3g->%.3g" % (winner["name"], drop, rel1, frac_excess, before_ho, after_ho))
            if rel1 < a.later_frac or frac_excess < a.later_excess:
                break
        found.append(winner["name"])
        cur_ho = after_ho
        if st.get("added") != winner["name"]:
            break  # the run took another path: its later steps are not ours
        if len(found) >= a.max_steps:
            break
    if not found:
        return ("none found" if base_ho <= lim else "unexplained residual"), [], ""
    return ("one effect found" if len(found) == 1 else "several effects found"), found, "; ".join(detail)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--bic", type=float, default=10)
    ap.add_argument("--holdout", type=float, default=10)
    ap.add_argument("--p", type=float, default=1e-3)
    ap.add_argument("--placebo-margin", type=float, default=10)
    ap.add_argument("--later-frac", type=float, default=0)
    ap.add_argument("--later-excess", type=float, default=0)
    ap.add_argument("--first-excess", type=float, default=0)
    ap.add_argument("--ambiguity", type=float, default=0)
    ap.add_argument("--ambiguity-bic", type=float, default=0,
                    help="ambiguity also needs the rival's Delta BIC >= this share of the winner's")
    ap.add_argument("--ambiguity-fit", type=int, default=0,
                    help="1: no rival if the winner reaches the noise level and it does not "
                         "(ambiguity_fit_separates)")
    ap.add_argument("--ambiguity-excess", type=float, default=0,
                    help="F > 0: no rival if it leaves F times the winner's held-out excess over "
                         "chi2/n = 1 and the winner is near the noise level (ambiguity_excess_ratio)")
    ap.add_argument("--ambiguity-near", type=float, default=1.5,
                    help="'near the noise level' for --ambiguity-excess: winner's held-out chi2/n <= this x the limit")
    ap.add_argument("--ambiguity-floor", type=float, default=0,
                    help="S > 0: --ambiguity-excess measures the winner's excess as at least S sigma of "
                         "the held-out chi2/n (sqrt(2 / n_eff)), and the rival need only be worse than the winner")
    ap.add_argument("--ambiguity-sep", type=float, default=0,
                    help="Z > 0: no rival if the winner reaches the noise level and the rival's held-out "
                         "fall is Z sigma of the difference below the winner's (ambiguity_separation_sigmas)")
    ap.add_argument("--ambiguity-sep-near", type=float, default=1.0,
                    help="F >= 1: --ambiguity-sep applies while the winner's held-out chi2/n is <= F x "
                         "the limit (1: at the noise level, diagnose's rule)")
    ap.add_argument("--ambiguity-min-z", type=float, default=0,
                    help="Z > 0: a rival whose held-out fall is within Z sigma of the winner's makes "
                         "the verdict ambiguous whatever its share (ambiguity_min_sigmas)")
    ap.add_argument("--min-z-any-bic", type=int, default=0,
                    help="1: the --ambiguity-min-z rule applies to every passing candidate of another "
                         "group, whatever its Delta BIC share (diagnose's rule since after the "
                         "session-9 blind run; --defaults sets it)")
    ap.add_argument("--max-steps", type=int, default=4)
    ap.add_argument("--noise-stop", type=int, default=0,
                    help="1: no later step once the residual is at the noise level (later_step_needs_excess)")
    ap.add_argument("--placebo-at-noise", type=int, default=0,
                    help="1: a placebo-competitive winner on a base at the noise level is 'none found'")
    ap.add_argument("--defaults", action="store_true",
                    help="today's diagnose defaults (first 0.5, later 0.1 / 0.5, noise stop, "
                         "placebo at noise, ambiguity 0.9, ambiguity BIC share 0.75, ambiguity fit 1, "
                         "ambiguity excess 5 with a 3-sigma floor, separation 5.5 sigma, "
                         "minimum 2 sigma) unless given")
    ap.add_argument("--strict-names", action="store_true",
                    help="the scorecard's rule before session 7: only the expected name is right "
                         "(sensor_position+tilt: sensor_orientation counts as wrong)")
    ap.add_argument("-v", action="store_true")
    a = ap.parse_args()
    if a.defaults:
        given = set(x.split("=")[0] for x in sys.argv[1:] if x.startswith("--"))
        for opt, attr, val in [("--first-excess", "first_excess", 0.5), ("--later-frac", "later_frac", 0.1),
                               ("--later-excess", "later_excess", 0.5), ("--noise-stop", "noise_stop", 1),
                               ("--placebo-at-noise", "placebo_at_noise", 1), ("--ambiguity", "ambiguity", 0.9),
                               ("--ambiguity-bic", "ambiguity_bic", 0.75),
                               ("--ambiguity-fit", "ambiguity_fit", 1),
                               ("--ambiguity-excess", "ambiguity_excess", 5.0),
                               ("--ambiguity-floor", "ambiguity_floor", 3.0),
                               ("--ambiguity-sep", "ambiguity_sep", 5.5),
                               ("--ambiguity-min-z", "ambiguity_min_z", 2.0),
                               ("--min-z-any-bic", "min_z_any_bic", 1)]:
            if opt not in given:
                setattr(a, attr, val)
    cats = Counter()
    strong = strong_right = 0
    nulls = alarms = 0
    for d in a.dirs:
        for name, s, j in load(d):
            exp = s.get("effective_expected", s.get("expected", ""))
            if j is None:
                cat, v, f, det = "failed", None, [], ""
            else:
                v, f, det = decide(j, a)
                holds = () if a.strict_names else s.get("also_holds", ALSO_HOLDS.get(s.get("class"), ()))
                cat = categorise(exp, v, f, holds)
            cats[cat] += 1
            ratio = s.get("ratio", 0)
            if exp and ratio >= 3:
                strong += 1
                strong_right += cat == "right"
            if not exp:
                nulls += 1
                alarms += cat == "false_alarm"
            if a.v:
                orig = s.get("category")
                print("%-32s %-8.3g %-16s %-16s %s | %s" % (name, ratio, orig, cat, ",".join(f), det))
    print(dict(cats))
    print("right where ratio>=3: %d/%d; confident-wrong incl lists: %d; false alarms %d/%d" % (
        strong_right, strong, cats["wrong_list"] + cats["confident_wrong"], alarms, nulls))


if __name__ == "__main__":
    main()
