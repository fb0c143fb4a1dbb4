#!/usr/bin/env bash
# The bash completion (scripts/bash-completion/ctracc) against the programs it completes: it
# reads their --help, so each case here is what a user's TAB gives.
#   completion_test.sh BIN_DIR...
set -euo pipefail
for d in "$@"; do PATH=$(readlink -f "$d"):$PATH; done
export PATH
# shellcheck source=../../scripts/bash-completion/ctracc
source "$(dirname "$0")/../../scripts/bash-completion/ctracc"
failures=0
expect() {  # expect "WANTED WORDS" WORD... : the completion of the command line WORD...
  local want=$1
  shift
  COMP_WORDS=("$@")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  COMPREPLY=()
  _ctracc_complete
  local got="${COMPREPLY[*]}"
  if [[ $got != "$want" ]]; then
    echo "FAIL: [$*] completes to '$got', expected '$want'"
    failures=$((failures + 1))
  else
    echo "ok: [$*] -> $got"
  fi
}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
touch "$scratch/arm.yaml" "$scratch/arm.urdf"

expect "status stats" ctraccctl st
expect "subscribe" ctraccctl su
expect "--to" ctraccctl move --t
expect "--duration" ctraccctl move --du
expect "--socket" ctraccctl --so
expect "--loop" ctraccctl play --lo
expect "model riccati sim compare report" ctracc ""
expect "--config --case" ctracc sim --c
expect "--config --check-config" ctraccd --c
expect "$scratch/arm.yaml" ctraccd --config "$scratch/arm.y"
expect "$scratch/arm.urdf" ctracc model --urdf "$scratch/arm.u"
expect "$scratch/arm.yaml" ctracc-plantd --config "$scratch/arm.y"
expect "--listen" ctracc-scope --li
# A value that is not a file (SECONDS) gets no file names.
expect "" ctraccctl --timeout "$scratch/a"
# Every command ctraccctl --help lists is offered.
all=$(ctraccctl --help | sed -n '/^Subcommands:/,$p' | sed -nE 's/^  ([a-z][a-z0-9-]*) .*/\1/p' | xargs)
expect "$all" ctraccctl ""
if ((failures > 0)); then
  echo "$failures completion case(s) failed"
  exit 1
fi
echo "all completion cases passed"
