#!/usr/bin/env bash
# Regenerates, in place, the figures and tables the README and the guides in
# docs/ quote from runs:
# each one between the lines "<!-- figures:NAME -->" and
# "<!-- /figures:NAME -->" of the page, and the plots under
# deploy/scenarios/. Run it from a built tree whenever behaviour changes, and
# commit what it rewrote (git diff shows what moved).
#
#   deploy/figures.sh [--bin DIR] [--keep-runs] [NAME ...]
#
# NAME: paper (Figure 3 a, d), agents (the agent-level example), delay (the
# propagation-delay table and plot), demo (the demo swarm), virtual (a
# virtual-time swarm), study (a study with the agent level beside), tank
# (Figure 3 b, e: about 15 minutes on 2 cores), propagation (propagation
# delay at the agent level, plain and locked: about 15 minutes),
# delay-study (the propagation-delay study with processes in virtual time,
# 80 runs of 24 processes beside the agent level: about half an hour), scale (50
# to 250 robot processes on one host: about 12 minutes). Default: all but
# tank, propagation, delay-study and scale.
# DIR: where flotilla is (default build/default/bin).
# --keep-runs: delay-study resumes the study runs/delay-study holds
# (flotilla run --resume) instead of running it afresh: only when nothing
# that changes a run changed since those runs.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/default/bin"
names=()
keep_runs=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bin) bin="$(cd "$2" && pwd)"; shift 2 ;;
    --keep-runs) keep_runs=1; shift ;;
    -h|--help) sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "figures.sh: unknown option $1" >&2; exit 2 ;;
    *) names+=("$1"); shift ;;
  esac
done
[[ ${#names[@]} -gt 0 ]] || names=(paper agents delay demo virtual study)
[[ -x "$bin/flotilla" ]] || { echo "figures.sh: no flotilla in $bin (build first, or give --bin)" >&2; exit 2; }

cd "$root"
work="$(mktemp -d /tmp/flotilla-figures-XXXXXX)"
trap 'rm -rf "$work"' EXIT
flotilla() { "$bin/flotilla" "$@"; }

# A console block: each command shown as typed ("$ flotilla ..."), then what
# it printed (stdout and stderr, as a terminal shows them).
console() {
  local out="$1"; shift
  {
    echo '```console'
    for cmd in "$@"; do
      echo "\$ $cmd"
      eval "$cmd" 2>&1 || true
    done
    echo '```'
  } > "$out"
}

# Replaces what every page (README.md, the guides in docs/) holding the
# markers of NAME holds between them by FILE.
replace() {
  local name="$1" file="$2" page pages
  pages=$(grep -lx "<!-- figures:$name -->" README.md docs/*.md || true)
  [[ -n "$pages" ]] || { echo "figures.sh: no page has a figures:$name marker" >&2; exit 1; }
  for page in $pages; do
    awk -v name="$name" -v file="$file" '
      $0 == "<!-- figures:" name " -->" { print; while ((getline line < file) > 0) print line; close(file); skip = 1; next }
      $0 == "<!-- /figures:" name " -->" { skip = 0 }
      !skip { print }' "$page" > "$work/page.md"
    cat "$work/page.md" > "$page"
    echo "figures.sh: $name rewritten in $page"
  done
}

# 1234567.8 -> 1,234,568
commas() { awk '{ n = sprintf("%.0f", $1); s = ""; while (length(n) > 3) { s = "," substr(n, length(n) - 2) s; n = substr(n, 1, length(n) - 3) } print n s }' <<< "$1"; }

paper() {
  # As the tour runs it (outputs under runs/); the figure the README shows is a copy.
  mkdir -p runs
  console "$work/paper.md" "flotilla sim deploy/scenarios/paper_chain.textproto --csv runs/chain.csv --svg runs/paper_chain.svg"
  cp runs/paper_chain.svg deploy/scenarios/paper_chain.svg
  replace paper "$work/paper.md"
  flotilla sim deploy/scenarios/paper_cross.textproto --svg deploy/scenarios/paper_cross.svg > /dev/null
}

agents() {
  console "$work/agents.md" \
    "flotilla sim --target deploy/targets/chain6.textproto --level agents --runs 20 --encounter-rate 0.4 --link-delay uniform:0.05,0.2 --loss 0.1 --history $work/h.pb" \
    "flotilla check $work/h.pb"
  sed -i "s|$work/||g" "$work/agents.md"
  replace agents "$work/agents.md"
}

delay() {
  flotilla sim deploy/scenarios/delay_chain.textproto --sweep link.delay=0,0.1,0.5,1,2 --csv "$work/delay.csv" \
    --svg deploy/scenarios/delay_chain.svg > "$work/delay.txt"
  {
    echo '| hop delay (s) | reached the maximum | mean time to it (s) | median (s) | aborted transactions / run | stale-label firings / run | wrong structures / run |'
    echo '|---|---|---|---|---|---|---|'
    tail -n +2 "$work/delay.csv" | while IFS=, read -r _ value _ reached _ tmean tq50 wrong aborted _ stale _; do
      printf '| %s | %.0f %% | %s | %s | %s | %.2f | %.2f |\n' "$(awk '{ printf "%g", $1 }' <<< "$value")" \
        "$(awk '{ print $1 * 100 }' <<< "$reached")" "$(commas "$tmean")" "$(commas "$tq50")" "$(commas "$aborted")" \
        "$stale" "$wrong"
    done
  } > "$work/delay.md"
  replace delay "$work/delay.md"
}

demo() {
  rm -rf runs/demo
  console "$work/demo.md" "flotilla run deploy/scenarios/swarm_chain.textproto --out runs/demo" \
    "flotilla check runs/demo/history.pb"
  replace demo "$work/demo.md"
}

virtual() {
  rm -rf runs/virtual
  console "$work/virtual.md" "flotilla run deploy/scenarios/swarm_chain.textproto --virtual-time --link-delay const:1 --loss 0.2 --duplication 0.1 --reordering 0.1 --no-record --out runs/virtual"
  replace virtual "$work/virtual.md"
}

study() {
  rm -rf runs/study
  console "$work/study.md" "flotilla run tests/swarm/chain4_8.textproto --runs 3 --sweep link.loss=0,0.2 --compare-agents --no-record --out runs/study"
  replace study "$work/study.md"
}

# Propagation delay at the agent level (README "Propagation delay"): the
# chain of six with 20 % loss, duplication and reordering, timeouts long
# enough for 10 s hops; RGS with the plain and the locked protocol beside
# Linchpin against the hop delay, then plain RGS against loss, encounter
# rate and S_max. About 15 minutes on 2 cores.
propagation() {
  local common="deploy/scenarios/delay_chain.textproto --latch-timeout 600 --retry 5 --loss 0.2 --duplication 0.2 --reordering 0.2"
  # A CSV row per ruleset and value -> a table row; $1: the protocol's name.
  rows() {
    tail -n +2 "$2" | while IFS=, read -r ruleset value _ reached _ _ tq50 wrong _ _ stale _; do
      printf '| %s | %s | %s | %.0f %% | %s | %.2f | %.2f |\n' "$ruleset" "$1" "$(awk '{ printf "%g", $1 }' <<< "$value")" \
        "$(awk '{ print $1 * 100 }' <<< "$reached")" "$(awk '{ exit !($1 > 0) }' <<< "$reached" && commas "$tq50" || echo never)" \
        "$stale" "$wrong"
    done
  }
  header() {
    echo "| ruleset | protocol | $1 | reached the maximum | median time to it (s) | stale-label firings / run | wrong structures / run |"
    echo '|---|---|---|---|---|---|---|'
  }
  flotilla sim $common --runs 100 --compare rgs,linchpin --sweep link.delay=0,1,2,5,10 --csv "$work/p_plain.csv" \
    --svg deploy/scenarios/propagation_plain.svg > /dev/null
  flotilla sim $common --runs 100 --algo rgs --protocol locked --sweep link.delay=0,1,2,5,10 --csv "$work/p_locked.csv" \
    --svg deploy/scenarios/propagation_locked.svg > /dev/null
  { header "hop delay (s)"; rows plain "$work/p_plain.csv"; rows locked "$work/p_locked.csv"; } > "$work/p_delay.md"
  replace propagation-delay "$work/p_delay.md"
  flotilla sim $common --runs 100 --algo rgs --link-delay 1 --sweep link.loss=0,0.2,0.4 --csv "$work/p_loss.csv" > /dev/null
  flotilla sim $common --runs 100 --algo rgs --link-delay 1 --sweep encounter_rate=0.1,0.4,1.6 --csv "$work/p_rate.csv" > /dev/null
  { header "loss (hop delay 1 s)"; rows plain "$work/p_loss.csv"; } > "$work/p_loss.md"
  { header "encounters / s (hop delay 1 s)"; rows plain "$work/p_rate.csv"; } > "$work/p_rate.md"
  replace propagation-loss "$work/p_loss.md"
  replace propagation-rate "$work/p_rate.md"
  {
    echo '| target | S_max | protocol | reached the maximum | median time to it (s) | stale-label firings / run | wrong structures / run |'
    echo '|---|---|---|---|---|---|---|'
    for t in chain6 cross6; do
      for smax in 1 2 3 4; do
        for proto in plain locked; do
          flotilla sim $common --runs 100 --target deploy/targets/$t.textproto --algo rgs --smax $smax --protocol $proto --link-delay 2 \
            --sweep link.delay=2 --csv "$work/p_s.csv" > /dev/null
          tail -n +2 "$work/p_s.csv" | while IFS=, read -r _ _ _ reached _ _ tq50 wrong _ _ stale _; do
            printf '| %s | %s | %s | %.0f %% | %s | %.2f | %.2f |\n' "$t" "$smax" "$proto" "$(awk '{ print $1 * 100 }' <<< "$reached")" \
              "$(awk '{ exit !($1 > 0) }' <<< "$reached" && commas "$tq50" || echo never)" "$stale" "$wrong"
          done
        done
      done
    done
  } > "$work/p_smax.md"
  replace propagation-smax "$work/p_smax.md"
  # The locked protocol's safety, 1,000 runs at the longest delay.
  console "$work/p_thousand.md" \
    "flotilla sim $common --runs 1000 --protocol locked --link-delay 10 --history $work/locked.pb" \
    "flotilla check --max-disagreement 600 $work/locked.pb"
  sed -i "s|$work/||g" "$work/p_thousand.md"
  replace propagation-thousand "$work/p_thousand.md"
}

# The propagation-delay study with processes (issue 16's question): 24
# robot processes in virtual time, the hop delay swept, 20 runs a value, the
# agent level beside on the same seeds; its table and plot.
delay-study() {
  local cmd="flotilla run deploy/scenarios/delay_chain.textproto --virtual-time --sweep link.delay=0,0.5,1,2 --runs 20 --compare-agents --no-record --out runs/delay-study"
  if [[ $keep_runs == 1 ]]; then cmd="$cmd --resume"; else rm -rf runs/delay-study; fi
  eval "$cmd" > "$work/delay_study.txt" 2>&1 || { cat "$work/delay_study.txt" >&2; exit 1; }
  cp runs/delay-study/study.svg deploy/scenarios/delay_study.svg
  {
    echo '```console'
    echo "\$ ${cmd% --resume}"
    grep -v ', run [0-9]*/' "$work/delay_study.txt" | sed "s|$root/||g"
    echo '```'
    echo
    # The median of aborted transactions beside the mean: a run trapped
    # short of the target by a wrong structure keeps trying to the time
    # limit, and its count swamps the mean of the other 19.
    echo '| hop delay (s) | level | reached the maximum | mean time to it (s) | median (s) | aborted transactions / run: mean (median) | stale-label firings / run | wrong structures / run |'
    echo '|---|---|---|---|---|---|---|---|'
    /usr/bin/python3 - runs/delay-study/study.json <<'PY'
import json, statistics, sys
study = json.load(open(sys.argv[1]))
def commas(v):
    return f"{v:,.0f}"
for v in study["values"]:
    for level, runs, s in (("processes", v["runs"], v["summary"]), ("agents", v["agents"]["runs"], v["agents"]["summary"])):
        median = statistics.median(r["aborted"] for r in runs) if runs else 0
        print(f"| {v['value']:g} | {level} | {100 * s['reached_target_fraction']:.0f} % | {commas(s['target_yield_time_mean_s'])} | "
              f"{commas(s['target_yield_time_q50_s'])} | {commas(s['aborted_per_run'])} ({commas(median)}) | "
              f"{s['stale_firings_per_run']:.2f} | {s['wrong_structures_per_run']:.2f} |")
PY
  } > "$work/delay_study.md"
  replace delay-study "$work/delay_study.md"
}

tank() {
  flotilla sim deploy/scenarios/tank_chain.textproto --svg deploy/scenarios/tank_chain.svg > "$work/tank_chain.txt"
  flotilla sim deploy/scenarios/tank_cross.textproto --svg deploy/scenarios/tank_cross.svg > "$work/tank_cross.txt"
  {
    echo '```console'
    for t in chain cross; do
      echo "\$ flotilla sim deploy/scenarios/tank_$t.textproto --svg deploy/scenarios/tank_$t.svg"
      cat "$work/tank_$t.txt"
    done
    echo '```'
  } > "$work/tank.md"
  replace tank "$work/tank.md"
}

# The cost of robot processes on one host, 50 to 250 (tests/bench/scale_bench):
# the table and the curve.
scale() {
  local bench="$bin/../tests/bench/scale_bench"
  [[ -x "$bench" ]] || { echo "figures.sh: no $bench (a build with benchmarks)" >&2; exit 2; }
  {
    echo '```console'
    echo "\$ tests/bench/scale_bench --wall 45 --svg deploy/scenarios/scale_curve.svg"
    "$bench" --wall 45 --svg deploy/scenarios/scale_curve.svg
    echo '```'
  } > "$work/scale.md"
  replace scale "$work/scale.md"
}

for name in "${names[@]}"; do
  case "$name" in
    paper|agents|delay|demo|virtual|study|tank|propagation|delay-study|scale) "$name" ;;
    *) echo "figures.sh: no figure \"$name\" (paper, agents, delay, demo, virtual, study, tank, propagation, delay-study, scale)" >&2; exit 2 ;;
  esac
done
