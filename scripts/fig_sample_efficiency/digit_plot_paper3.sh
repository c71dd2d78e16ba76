#!/usr/bin/env bash
# Digit sample-efficiency figure from the runs "Digit sample efficiency" asks for: the HL preset's
# seeds (paper3 seeds 1-3, the runs of "Digit's HL policy at the paper's level") against the tuned
# end-to-end setting's seeds, each read from its run dir under runs/ where this machine has it, else
# from its committed snapshot. E2E picks the end-to-end runs:
# - pm1_ramp_std01 (default since 2026-12-25): residual_kp_x4_std_0.01_per_speed_pm1_ramp, pm1 with the
#   reference's speed ramped at 0.5 m/s^2 and exploration std 0.01 rad (runs/sample_efficiency_digit_pm1_ramp_std01/,
#   results/fig_sample_efficiency/digit_e2e_pm1_ramp_std01_s<S>) -> results/fig_sample_efficiency/digit_paper3/;
# - pm1: residual_kp_x4_std_0.05_per_speed_pm1, trained on SWEEP's -1..1 m/s (runs/sample_efficiency_digit_pm1/,
#   results/fig_sample_efficiency/digit_e2e_pm1_s<S>) -> digit_paper3_pm1/;
# - per_speed: the first long run's setting, residual_kp_x4_std_0.05_per_speed, trained on -0.3..1.0 m/s
#   (runs/sample_efficiency_digit/, results/fig_sample_efficiency/digit_e2e_s<S>) -> digit_paper3_per_speed/.
# Both sides: periodic SWEEP evaluation on 5 worlds, eval seed 900001, deterministic policy. Runs
# still training are plotted as far as they got (the CSVs say how far).
#   [E2E=pm1_ramp_std01|pm1|per_speed] bash scripts/fig_sample_efficiency/digit_plot_paper3.sh [extra fig_sample_efficiency.py args]
set -euo pipefail
cd "$(dirname "$0")/../.."
pick() {  # the run dir if it has an eval.csv, else the snapshot folder if it has one
  if [ -f "$1/eval.csv" ]; then echo "$1"; elif [ -f "$2/eval.csv" ]; then echo "$2"; fi
}
case "${E2E:-pm1_ramp_std01}" in
  pm1_ramp_std01) e2e_runs=runs/sample_efficiency_digit_pm1_ramp_std01
                  e2e_snap=results/fig_sample_efficiency/digit_e2e_pm1_ramp_std01_s
                  out=results/fig_sample_efficiency/digit_paper3 ;;
  pm1) e2e_runs=runs/sample_efficiency_digit_pm1; e2e_snap=results/fig_sample_efficiency/digit_e2e_pm1_s
       out=results/fig_sample_efficiency/digit_paper3_pm1 ;;
  per_speed) e2e_runs=runs/sample_efficiency_digit; e2e_snap=results/fig_sample_efficiency/digit_e2e_s
             out=results/fig_sample_efficiency/digit_paper3_per_speed ;;
  *) echo "E2E must be pm1_ramp_std01, pm1 or per_speed, got '${E2E}'" >&2; exit 2 ;;
esac
hl=(); e2e=()
for s in 1 2 3; do
  d=$(pick "runs/digit_paper3_s$s" "results/digit_ppo/paper3_s$s"); [ -n "$d" ] && hl+=("$d")
  d=$(pick "$e2e_runs/digit_end_to_end_s$s" "$e2e_snap$s")
  [ -n "$d" ] && e2e+=("$d")
done
if [ ${#hl[@]} -eq 0 ] || [ ${#e2e[@]} -eq 0 ]; then
  echo "need at least one run per method (task space: ${hl[*]:-none}; end to end: ${e2e[*]:-none})" >&2; exit 2
fi
echo "task space: ${hl[*]}"; echo "end to end: ${e2e[*]}"
python recipes/fig_sample_efficiency.py --mode plot --robot digit --task-space-runs "${hl[@]}" \
  --end-to-end-runs "${e2e[@]}" --out "$out" "$@"
