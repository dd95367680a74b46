#!/usr/bin/env bash
# Writes docs/cli.md on standard output: every `flotilla` command's --help,
# as the command line itself declares it (CLI11), so the reference cannot
# drift from the code. The test cli_doc (tests/CMakeLists.txt) fails when
# docs/cli.md differs from what this prints.
#
#   deploy/cli_doc.sh [BIN] > docs/cli.md      (BIN: build/default/bin/flotilla)
set -euo pipefail
bin="${1:-build/default/bin/flotilla}"
[[ -x "$bin" ]] || { echo "cli_doc: no flotilla at $bin (build first, or give its path)" >&2; exit 2; }

section() {
  echo
  echo "## flotilla${1:+ $1}"
  echo
  echo '```text'
  # shellcheck disable=SC2086
  "$bin" $1 --help
  echo '```'
}

cat <<'HEAD'
# The `flotilla` command line

Every command and option, as `flotilla COMMAND --help` prints it. This file
is generated from the command line's own declarations by
`deploy/cli_doc.sh build/default/bin/flotilla > docs/cli.md`, and the test
`cli_doc` fails when it has drifted from them. The guides in this folder
say what the options are for; exit codes are in the README.
HEAD
section ""
for cmd in synth sim check run flow monitor replay host; do
  section "$cmd"
  if [[ "$cmd" == flow ]]; then
    for sub in show track from-trajectory calibrate; do section "flow $sub"; done
  fi
done
