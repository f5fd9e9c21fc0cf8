#!/usr/bin/env bash
# One scenario of docs/experiments.md: scripts/scenario.sh N   (N = 1..8)
#
# Each experiment is one `iil-teach experiment CONFIG` call over its seeds, for both teachers
# (oracle, person). Writes
#   runs/scenarioN/<label>/*.mcap            the runs' MCAP logs (not in git)
#   runs/scenarioN/<label>.txt               the experiment's printed table
#   data/results/scenarioN/<label>.json      its summary (experiment --summary)
#   data/results/scenarioN/<label>-targets.json  KukaReach: test success per target position
#   data/results/scenarioN/time.txt          seconds per experiment and for the scenario
# Environment: IIL_JOBS (runs at once, default 2), IIL_TEACHERS (default "oracle person"),
# IIL_BIN (default target/release/iil-teach, built if missing), IIL_NICE (default 10),
# IIL_SB3_PYTHON (scenario 7: a Python with iil and stable-baselines3 installed; the lander
# budgets IIL_SAC_STEPS 82000, IIL_PPO_STEPS 100000, IIL_DQN_STEPS 15000,
# IIL_REACHER_STEPS 3000 by default); reduced
# budgets: IIL_CARTPOLE_FLAGS, IIL_LANDER_FLAGS, IIL_KUKA_FLAGS (extra experiment flags, e.g.
# "--episodes 60 --eval-episodes 3 --test-episodes 100"), IIL_LANDER_SEEDS, IIL_KUKA_SEEDS,
# IIL_KUKA_OVERHEAD_SEEDS (scenario 6's runs of issue 18's design, 6 by default).
# IIL_ONLY: an extended regex; only the experiments whose label matches it run (the others'
# results stay as they are, and time.txt is appended to), e.g. IIL_ONLY='^lander' for
# scenario 8's lander rows.
set -euo pipefail
cd "$(dirname "$0")/.."

N=${1:?usage: scripts/scenario.sh N (1..8)}
JOBS=${IIL_JOBS:-2}
TEACHERS=${IIL_TEACHERS:-oracle person}
BIN=${IIL_BIN:-target/release/iil-teach}
NICE=${IIL_NICE:-10}
RUNS=runs/scenario$N
RESULTS=data/results/scenario$N
CONFIGS=data/experiments

[[ $N == 7 || -x $BIN ]] || cargo build --release -p iil-teach
if [[ $N == 7 && -z ${IIL_SB3_PYTHON:-} ]]; then
    echo "scenario 7 needs IIL_SB3_PYTHON: a Python with iil and stable-baselines3" \
        "(pip install './crates/iil-py[baselines]')" >&2
    exit 2
fi
mkdir -p "$RUNS" "$RESULTS"
TIMES=$RESULTS/time.txt
ONLY=${IIL_ONLY:-}
[[ -n $ONLY ]] || : >"$TIMES"

# exp LABEL CONFIG SEEDS [iil-teach experiment flags...]
exp() {
    local label=$1 config=$2 seeds=$3
    shift 3
    [[ -z $ONLY || $label =~ $ONLY ]] || return 0
    local start=$SECONDS
    echo "== scenario $N: $label ($config, $seeds seeds $*)"
    nice -n "$NICE" "$BIN" experiment "$CONFIGS/$config" --seeds "$seeds" --jobs "$JOBS" \
        --out "$RUNS/$label" --summary "$RESULTS/$label.json" "$@" | tee "$RUNS/$label.txt"
    echo "$label $((SECONDS - start)) s" >>"$TIMES"
}

# both SEEDS LABEL CONFIG [flags...]: the experiment once per teacher preset.
both() {
    local seeds=$1 label=$2 config=$3
    shift 3
    for preset in $TEACHERS; do
        exp "$label-$preset" "$config" "$seeds" --preset "$preset" "$@"
    done
}

# rl ALGO ENV SEEDS MAX_STEPS: a stable-baselines3 baseline (python -m iil.baselines) over
# seeds 0..SEEDS-1; its JSON lines into runs/, the runs and their summary into <algo>-<env>.json.
rl() {
    local algo=$1 env=$2 seeds=$3 steps=$4 label=$1-$2
    [[ -z $ONLY || $label =~ $ONLY ]] || return 0
    local start=$SECONDS
    echo "== scenario $N: $algo on $env ($seeds seeds, at most $steps env steps each)"
    nice -n "$NICE" "$IIL_SB3_PYTHON" -m iil.baselines --algo "$algo" --env "$env" \
        --seeds "$seeds" --max-steps "$steps" --out "$RUNS/$label.jsonl"
    "$IIL_SB3_PYTHON" - "$RUNS/$label.jsonl" <<'EOF' | tee "$RESULTS/$label.json"
import json, sys
lines = [json.loads(line) for line in open(sys.argv[1])]
runs = [line["run"] for line in lines if "run" in line]
summary = next(line["summary"] for line in lines if "summary" in line)
print(json.dumps({"runs": runs, "summary": summary}, indent=1))
EOF
    echo "$label $((SECONDS - start)) s" >>"$TIMES"
}

# weakest PRESET: "CONFIG SEED" of scenario 1's run with the lowest test mean (ties: the lower
# fraction of perfect test episodes, then the later solve), for the teacher preset.
weakest() {
    python3 - "$1" <<'EOF'
import json, sys, glob
preset = sys.argv[1]
rows = []
for path in sorted(glob.glob(f"data/results/scenario1/*-{preset}.json")):
    s = json.load(open(path))
    config = path.split("/")[-1].rsplit("-", 1)[0] + ".toml"
    for seed, r in enumerate(s["runs"]):
        t = r["test"]
        rows.append((t["mean"], t["solved_fraction"], -(r["solved_at"] or 10**6), config, seed))
if not rows:
    sys.exit(f"no scenario-1 summaries for {preset}: run scripts/scenario.sh 1 first")
m = min(rows)
print(m[3], m[4])
EOF
}

# targets LABEL: the test phase's success and final distance per target position of every run
# of the experiment (from its logs, `iil-teach inspect --json`), into <label>-targets.json.
targets() {
    local label=$1
    [[ -z $ONLY || $label =~ $ONLY ]] || return 0
    for log in "$RUNS/$label"/*.mcap; do
        "$BIN" inspect --json "$log"
    done | python3 -c '
import json, sys
decoder, text, out = json.JSONDecoder(), sys.stdin.read(), {}
while text.strip():
    obj, end = decoder.raw_decode(text.lstrip())
    text = text.lstrip()[end:]
    for name, run in obj["runs"].items():
        out[name] = run["test_targets"]
json.dump(out, sys.stdout, indent=1)
' >"$RESULTS/$label-targets.json"
}

# analyse SUFFIX CONFIG SEED [flags...]: scenario 2's tests of one agent.
analyse() {
    local suffix=$1 config=$2 seed=$3
    shift 3
    for r in 0.05 0.02 0.01 5e-3 1e-4 1e-5 1e-6 0; do
        exp "range-$r-$suffix" "$config" 1 --seed "$seed" "$@" \
            --name "range-$r" --test-env-options "{\"init_range\": $r}"
    done
    for v in 0.05 0.02 0.01 5e-3 -5e-3 -0.01 -0.02 -0.05; do
        exp "fixed-$v-$suffix" "$config" 1 --seed "$seed" "$@" \
            --name "fixed-$v" --test-episodes 10 \
            --test-env-options "{\"initial_state\": [$v, $v, $v, $v]}"
    done
    exp "reinforced-$suffix" "$config" 1 --seed "$seed" "$@" --name reinforced --episodes 60
}

begin=$SECONDS
case $N in
1)  # CartPole-v0, TIPS and D-COACH, 50 episodes, 6 seeds, 3000-episode tests (thesis 5.2).
    both 6 cartpole_dcoach cartpole_dcoach.toml
    both 6 cartpole_tips cartpole_tips.toml
    ;;
2)  # The weakest scenario-1 agent: narrower initial-state intervals, fixed starts, reinforce
    # training (thesis 5.2.4-5.2.5). Each test retrains the seed (deterministic: the same agent)
    # and tests it under other env options. IIL_IMPERFECT="CONFIG SEED FLAGS..." analyses that
    # agent too (e.g. "cartpole_dcoach.toml 3 --error-rate 0.3": scenario 8's imperfect one).
    for preset in $TEACHERS; do
        read -r config seed < <(weakest "$preset")
        echo "weakest $preset agent: $config seed $seed" | tee -a "$TIMES"
        analyse "$preset" "$config" "$seed" --preset "$preset"
    done
    if [[ -n ${IIL_IMPERFECT:-} ]]; then
        read -r config seed flags <<<"$IIL_IMPERFECT"
        echo "imperfect agent: $config seed $seed $flags" | tee -a "$TIMES"
        analyse imperfect "$config" "$seed" $flags
    fi
    ;;
3)  # ReacherFixedGoal (goal hidden): D-COACH + naive keys vs TIPS + state corrector (5.3).
    both 5 reacher_dcoach_naive reacher_dcoach_naive.toml
    both 5 reacher_tips reacher_tips.toml
    both 5 reacher_tips_two_level reacher_tips_two_level.toml
    ;;
4)  # LunarLanderContinuous TIPS and D-COACH, deterministic and Gaussian; the discrete lander.
    seeds=${IIL_LANDER_SEEDS:-3}
    for c in lander_cont_dcoach lander_cont_tips lander_cont_dcoach_gaussian \
        lander_cont_tips_gaussian lander_dcoach lander_tips; do
        both "$seeds" "$c" "$c.toml" ${IIL_LANDER_FLAGS:-}
    done
    ;;
5)  # Direct control: the person model driving CartPole and the lander itself (5.5).
    both 6 cartpole_direct cartpole_direct.toml
    both 3 lander_cont_direct lander_cont_direct.toml ${IIL_LANDER_FLAGS:-}
    ;;
6)  # KukaReach from 64x64 images, D-COACH with the CNN policy, 90 episodes, 50 tests (5.6).
    both "${IIL_KUKA_SEEDS:-3}" kuka_dcoach kuka_dcoach.toml ${IIL_KUKA_FLAGS:-}
    for preset in $TEACHERS; do
        targets "kuka_dcoach-$preset"
    done
    # Issue 18's design (overhead camera, CoordConv, balanced replay, weight average) for
    # D-COACH and HG-DAgger on 6 seeds; the person with the credit of its 10-step delay.
    for c in kuka_dcoach_overhead kuka_hgdagger_overhead; do
        for preset in $TEACHERS; do
            credit=()
            [[ $preset != person ]] || credit=(--credit-delay 10)
            exp "$c-$preset" "$c.toml" "${IIL_KUKA_OVERHEAD_SEEDS:-6}" --preset "$preset" \
                "${credit[@]}" ${IIL_KUKA_FLAGS:-}
            targets "$c-$preset"
        done
    done
    ;;
7)  # RL baselines through the Gymnasium registration, 3 seeds each, capped env-step budgets.
    for algo in ppo dqn a2c; do
        rl "$algo" CartPole-v0 3 100000
    done
    rl sac LunarLanderContinuous-v3 3 "${IIL_SAC_STEPS:-82000}"
    rl ppo LunarLanderContinuous-v3 3 "${IIL_PPO_STEPS:-100000}"
    rl dqn LunarLander-v3 3 "${IIL_DQN_STEPS:-15000}"
    rl sac ReacherFixedGoal-v5 3 "${IIL_REACHER_STEPS:-3000}"
    ;;
8)  # Beyond the thesis: error rates, reaction delays, HG-DAgger everywhere, TIPS QP vs sampling.
    for e in 0 0.1 0.2 0.3; do
        for c in cartpole_dcoach cartpole_tips; do
            exp "$c-error-$e" "$c.toml" 6 --preset oracle --error-rate "$e" ${IIL_CARTPOLE_FLAGS:-}
        done
        exp "lander_cont_dcoach-error-$e" lander_cont_dcoach.toml 3 --preset oracle \
            --error-rate "$e" ${IIL_LANDER_FLAGS:-}
    done
    for d in 0 5 10 15; do
        for c in cartpole_dcoach cartpole_tips; do
            exp "$c-delay-$d" "$c.toml" 6 --preset oracle --delay "$d" ${IIL_CARTPOLE_FLAGS:-}
        done
        exp "lander_cont_dcoach-delay-$d" lander_cont_dcoach.toml 3 --preset oracle \
            --delay "$d" ${IIL_LANDER_FLAGS:-}
    done
    both 6 cartpole_hgdagger cartpole_hgdagger.toml ${IIL_CARTPOLE_FLAGS:-}
    both 5 reacher_hgdagger reacher_hgdagger.toml
    for c in lander_cont_hgdagger lander_hgdagger; do
        both 3 "$c" "$c.toml" ${IIL_LANDER_FLAGS:-}
    done
    both "${IIL_KUKA_SEEDS:-3}" kuka_hgdagger kuka_hgdagger.toml ${IIL_KUKA_FLAGS:-}
    for preset in $TEACHERS; do
        targets "kuka_hgdagger-$preset"
    done
    both 5 reacher_tips_qp reacher_tips_qp.toml
    both 3 lander_cont_tips_qp lander_cont_tips_qp.toml ${IIL_LANDER_FLAGS:-}
    ;;
*)  echo "no scenario $N (1..8)" >&2
    exit 2
    ;;
esac
echo "scenario $N $((SECONDS - begin)) s" | tee -a "$TIMES"
