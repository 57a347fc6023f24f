#!/bin/bash
# False-alarm rate of `sprung diagnose` (default options, the whole library)
# on null bench files of the short household case (tests/data/validate/hidden):
# data written from the case itself by `sprung synth`, over seeds and
# measurement chains: the default chain, 3x the noise, and crank speed from a
# quantised encoder (1024 counts differentiated over 1 ms; 360 counts over
# 2.5 ms) with the `# speed_source` header keys. Prints one line per file and
# the rate. Usage: bench/diagnose_null_rate.sh BUILD_DIR [SEEDS...]
set -euo pipefail
build=${1:?usage: $0 BUILD_DIR [SEEDS...]}; shift
seeds=${*:-31 32 33 34}
src=$(cd "$(dirname "$0")/.." && pwd)
sprung="$build/app/sprung"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s#../../../../cases#$src/cases#" "$src/tests/data/validate/hidden/case.toml" > "$work/case.toml"
# Encoder chain: quantise the clean angle, differentiate it centred over the window.
encoder() {  # clean noisy out counts smoothing_s
  python3 - "$@" <<'PY'
import math, sys
clean, noisy, out, counts, smooth = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), float(sys.argv[5])
def read(p):
    hdr, rows, cols = [], [], None
    for line in open(p):
        if line.startswith('#'): hdr.append(line)
        elif line.startswith('time_s'): cols = line.strip().split(',')
        else: rows.append([float(v) for v in line.strip().split(',')])
    return hdr, cols, rows
_, cols, rc = read(clean); hn, _, rn = read(noisy)
ia, isp = cols.index('crank_angle_deg'), cols.index('crank_speed_rpm')
dt = rc[1][0] - rc[0][0]; m = max(1, round(smooth / dt)); q = 360.0 / counts; h = m // 2
theta = [math.floor(r[ia] / q) * q for r in rc]
with open(out, 'w') as f:
    f.writelines(hn)
    f.write('# speed_source = encoder\n# encoder_counts_per_rev = %d\n# speed_smoothing_s = %g\n' % (counts, m * dt))
    f.write(','.join(cols) + '\n')
    n = len(rc)
    for k in range(n):
        a, b = min(n - 1, k + m - h), max(0, k - h)
        row = list(rn[k]); row[ia] = theta[k]; row[isp] = (theta[a] - theta[b]) / ((a - b) * dt) / 6.0
        f.write(','.join('%.10g' % v for v in row) + '\n')
PY
}
total=0; alarms=0
for seed in $seeds; do
  "$sprung" synth "$work/case.toml" --seed "$seed" -o "$work/default.csv" -q
  "$sprung" synth "$work/case.toml" --seed "$seed" --noise-scale 3 -o "$work/noise3.csv" -q
  "$sprung" synth "$work/case.toml" --seed "$seed" --noise-scale 0 -o "$work/clean.csv" -q
  encoder "$work/clean.csv" "$work/default.csv" "$work/enc1024.csv" 1024 0.001
  encoder "$work/clean.csv" "$work/default.csv" "$work/enc360.csv" 360 0.0025
  for chain in default noise3 enc1024 enc360; do
    "$sprung" diagnose "$work/case.toml" --measured "$work/$chain.csv" -o "$work/out" -q
    line=$(python3 -c "import json; j=json.load(open('$work/out/diagnose.json')); print(j['verdict'] + ' | found: ' + (', '.join(j['found']) or '-') + ' | base held-out chi2/n %.3f | %.1f s' % (j['base']['chi2_per_n_holdout'], j['seconds']))")
    echo "seed $seed $chain: $line"
    total=$((total + 1))
    case "$line" in "none found"*) ;; *) alarms=$((alarms + 1)) ;; esac
  done
done
echo "false alarms (anything accepted or not 'none found'): $alarms / $total"
