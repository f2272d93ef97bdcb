#!/usr/bin/env bash
# Runs the reference campaigns and draws their figures.
#
#   tools/reproduce.sh            # quick start: the smoke campaign (3 x 3 rho grid) -> out/smoke,
#                                 # its summary, the optimum per stage and figures in out/smoke/figures
#   tools/reproduce.sh --paper    # Figs. 4-6 of Dong et al. (2016), the speed sweep, the bifurcation
#                                 # diagrams and load sharing: campaigns fig4, fig4_window, fig5, fig6,
#                                 # speed, bifurcation, tolerance -> out/, figures -> runs/dong2016/figures
#                                 # (the reproduction report, runs/dong2016/README.md)
#
# CARGO_TARGET_DIR is honoured; the first build compiles the dependencies (10-15 min on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin geardyn
bin="${CARGO_TARGET_DIR:-$PWD/target}/release/geardyn"

if [ "${1:-}" != "--paper" ]; then
  out=out/smoke
  "$bin" campaign run runs/dong2016/smoke.toml --out "$out"
  "$bin" query peak-kv "$out"
  "$bin" plot contour "$out" --x rho_stage1_um --y rho_stage2_um --z stage1_peak_kv --out "$out/figures/stage1_peak_kv.png" \
    --title "Smoke campaign: peak Kv of stage 1"
  "$bin" plot series "$out/runs/run_id=r00000" --from 0.0475 --to 0.0525 --out "$out/figures/kv_rho0.png" \
    --title "Kv of all meshes, rho = 0 (smoke run r00000)"
  echo "archive: $out (summary.parquet, campaign.rrd, runs/run_id=*/{trajectory.parquet,run.mcap,run.rrd,summary.json}); figures: $out/figures"
  echo "browse it in Rerun: $bin view $out   (needs rerun-sdk==0.36.3: pip install rerun-sdk==0.36.3)"
  exit 0
fi

figs=runs/dong2016/figures
mkdir -p "$figs"
"$bin" campaign run runs/dong2016/fig4.toml --out out/fig4
"$bin" campaign run runs/dong2016/fig5.toml --out out/fig5
"$bin" campaign run runs/dong2016/fig6.toml --out out/fig6

# Fig. 4: Kv time histories, the last 5 ms of the recorded window (t = 0.2002 .. 0.2053 s).
for r in r00000:0 r00001:6; do
  id=${r%%:*}; rho=${r##*:}
  "$bin" plot series "out/fig4/runs/run_id=$id" --signal m1_kv m2_kv --from 0.2003 --to 0.2053 \
    --out "$figs/fig4_stage1_rho$rho.png" --size 1100x450 --title "Fig. 4: Kv1, Kv2 at rho = $rho um (calibrated set)"
  "$bin" plot series "out/fig4/runs/run_id=$id" --signal m3_kv m4_kv --from 0.2003 --to 0.2053 \
    --out "$figs/fig4_stage2_rho$rho.png" --size 1100x450 --title "Fig. 4: Kv3, Kv4 at rho = $rho um (calibrated set)"
  "$bin" plot spectrum "out/fig4/runs/run_id=$id" --signal m1_kv m3_kv --out "$figs/fig4_spectrum_rho$rho.png" \
    --size 1100x450 --title "Spectra of Kv1 and Kv3 at rho = $rho um"
done
"$bin" query peak-kv out/fig4 | tee "$figs/fig4_peak_kv.txt"
# The same cases over 540 cycles at 100, 200 and 400 steps: the class, the record's peak and
# the 95th percentile of the per-cycle peaks, and how far each moves with the step count.
"$bin" campaign run runs/dong2016/fig4_window.toml --out out/fig4_window
"$bin" query peak-kv out/fig4_window | tee "$figs/fig4_window_max.txt"
"$bin" query peak-kv out/fig4_window --stat p95 | tee "$figs/fig4_window_p95.txt"

for m in m1 m2 m3 m4; do
  "$bin" plot contour out/fig5 --x rho_stage1_um --y rho_stage2_um --z "${m}_peak_kv" --out "$figs/fig5_${m}.png" \
    --size 900x650 --title "Fig. 5: peak Kv of $m over rho (calibrated set)"
  "$bin" plot contour out/fig6 --x xi_stage1 --y xi_stage2 --z "${m}_peak_kv" --out "$figs/fig6_${m}.png" \
    --size 900x650 --title "Fig. 6: peak Kv of $m over xi at rho = 8 um"
done
"$bin" query peak-kv out/fig5 --sort stage1_peak_kv > out/fig5/peak_kv.txt
tail -n 2 out/fig5/peak_kv.txt | tee "$figs/fig5_optimum.txt"
"$bin" query peak-kv out/fig6 --sort stage1_peak_kv > out/fig6/peak_kv.txt
tail -n 2 out/fig6/peak_kv.txt | tee "$figs/fig6_optimum.txt"
# Kv over speed (README.md, "Dynamic factor over speed").
"$bin" campaign run runs/dong2016/speed.toml --out out/speed
"$bin" plot sweep out/speed --y stage1_peak_kv --y stage2_peak_kv --size 1600x800 --out "$figs/speed_sweep.png"

# Bifurcation diagrams over speed, rho = 0 (README.md, "Periodic or not, over speed").
"$bin" sweep runs/dong2016/calibrated.toml --speed 1000:12000:50 --both --record-periods 10 \
  --continued-discard-cycles 108 --set 'meshes.*.modification.rho_um=0' --out out/bifurcation
for m in m1 m3; do
  "$bin" plot bifurcation out/bifurcation --signal "${m}_deflection" --size 1600x800 --out "$figs/bifurcation_${m}.png" \
    --title "Section points of ${m} over speed, calibrated set, rho = 0 (up filled, down rings)"
done
"$bin" query responses out/bifurcation | tee "$figs/bifurcation_responses.txt"

# Load sharing over the clocking of lay shaft s23 (README.md, "Load sharing").
"$bin" share runs/dong2016/calibrated.toml --clocking s23=-1e-3:1e-3:1e-4 --plot "$figs/share_clocking.png" \
  | tee "$figs/share_clocking.txt"
# The tolerance campaign: 1,000 draws of clocking and seat errors (README.md, "Tolerance campaigns").
"$bin" campaign run runs/dong2016/tolerance.toml --out out/tolerance
for m in stage1_lsc_max stage1_lsc_static; do
  "$bin" query quantiles out/tolerance --metric "$m" --q 0.05,0.5,0.95,0.99 --above 1.05
done | tee "$figs/tolerance_quantiles.txt"
"$bin" plot distribution out/tolerance --metric stage1_lsc_max --limit 1.05 --out "$figs/tolerance_lsc.png" \
  --size 1200x600 --title "Largest stage-1 LSC over a mesh period, 1,000 assemblies (calibrated set, 4000 rpm)"
echo "figures in $figs"
