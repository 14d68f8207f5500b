#!/usr/bin/env bash
# Every expert table of the README, on the report seeds (200,000 up), one core.
#   bash benchmarks/expert_report.sh [PYTHON]     (about 25 min on one core here)
# Each line writes benchmarks/results/<name>.json and prints its table.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${1:-.venv/bin/python}
R=benchmarks/results
E="$PY benchmarks/expert_eval.py --seed 200000"
$E --episodes 200 --json $R/expert_state.json
$E --episodes 100 --envs SkyGrip-Approach-v0 SkyGrip-Align-v0 --env-kwargs obs_mode=rgbd \
   --json $R/expert_rgbd_classical.json
$E --episodes 100 --envs SkyGrip-Approach-v0 SkyGrip-Align-v0 --env-kwargs obs_mode=rgbd \
   --perception learned --json $R/expert_rgbd_learned.json
$E --episodes 100 --env-kwargs wind_speed=1.0 gust_std=0.8 --json $R/expert_gusts.json
$E --episodes 100 --env-kwargs state_noise_std=0.005 --json $R/expert_state_noise.json
for n in 3 5; do
  $E --episodes 100 --envs SkyGrip-Hover-v0 SkyGrip-Align-v0 --env-kwargs wind_speed=1.0 gust_std=0.8 \
     --solve-every $n --json $R/expert_gusts_every$n.json
  $E --episodes 100 --envs SkyGrip-Hover-v0 SkyGrip-Align-v0 --env-kwargs wind_speed=1.0 gust_std=0.8 \
     --solve-every $n --feedback --json $R/expert_gusts_every${n}_feedback.json
done
