#!/usr/bin/env bash
# The contract of scripts/vcan/run, checked from the outside (natively or in the VM alike):
# exit status, stdout and stderr kept apart, arguments and --env passed unchanged, the working
# directory kept, --out copied back byte for byte, --timeout -> 124, a set-up failure -> 125,
# --icount: the guest's clock jumps over idle time.
# usage: run_contract.sh RUNNER [CACHE_DIR]
set -uo pipefail
runner=${1:?usage: run_contract.sh RUNNER [CACHE_DIR]}
cache=()
[[ -n ${2:-} ]] && cache=(--cache-dir "$2")
work=$(mktemp -d "${TMPDIR:-/tmp}/vcan-contract.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
failures=0
expect() { # expect WHAT WANT GOT
  if [[ $2 == "$3" ]]; then
    echo "ok: $1"
  else
    echo "FAIL: $1: expected [$2], got [$3]"
    failures=$((failures + 1))
  fi
}

# 1. One run checks status, streams, argv, environment, cwd and --out.
cat >probe.sh <<'EOF'
#!/bin/sh
printf '%s|' "$@"; echo
echo "REQ=$CTRACC_REQUIRE_VCAN FOO=$FOO"
echo "cwd=$(pwd)"
echo "only on stderr" >&2
cat /sys/class/net/vcan0/type /sys/class/net/vcan1/operstate
mkdir -p out/deep
dd if=/dev/urandom of=out/deep/blob bs=1000 count=3 2>/dev/null  # binary, checked below
md5sum <out/deep/blob | cut -d' ' -f1 >out/blob.sum
exit 42
EOF
chmod +x probe.sh
# shellcheck disable=SC2016 # a literal $HOME must arrive unexpanded
"$runner" "${cache[@]}" --interfaces vcan0,vcan1 --env "FOO=two words 'quoted'" --out out \
  -- ./probe.sh "a b" "it's" '$HOME' "" "*" >stdout.txt 2>stderr.txt
rc=$?
expect "exit status passed through" 42 "$rc"
expect "argv unchanged" "a b|it's|\$HOME||*|" "$(sed -n 1p stdout.txt)"
expect "environment" "REQ=1 FOO=two words 'quoted'" "$(sed -n 2p stdout.txt)"
expect "working directory kept" "cwd=$work" "$(sed -n 3p stdout.txt)"
expect "vcan0 is a CAN device (ARPHRD_CAN)" 280 "$(sed -n 4p stdout.txt)"
expect "vcan1 is up" unknown "$(sed -n 5p stdout.txt)"
expect "stdout has no stderr line" 0 "$(grep -c 'only on stderr' stdout.txt)"
expect "stderr carries the command's stderr" 1 "$(grep -c '^only on stderr$' stderr.txt)"
if [[ -f out/deep/blob && -f out/blob.sum ]]; then
  expect "--out copied back byte for byte" "$(cat out/blob.sum)" "$(md5sum <out/deep/blob | cut -d' ' -f1)"
  expect "--out blob size" 3000 "$(wc -c <out/deep/blob | tr -d ' ')"
else
  expect "--out files present" "out/deep/blob out/blob.sum" "$(cd out 2>/dev/null && find . -type f | sort | tr '\n' ' ')"
fi

# 2. A command that outlives --timeout is killed: exit 124 and a message.
start=$(date +%s)
"$runner" "${cache[@]}" --timeout 2 -- /bin/sleep 600 >/dev/null 2>timeout.txt
rc=$?
expect "timeout exit status" 124 "$rc"
expect "timeout message" 1 "$(grep -c 'timed out after 2 s' timeout.txt)"
elapsed=$(($(date +%s) - start))
if ((elapsed > 90)); then expect "timeout bounded" "<= 90 s" "$elapsed s"; fi

# 3. An interface that cannot be a vcan (lo exists and is not CAN): set-up failure, 125.
"$runner" "${cache[@]}" --interfaces lo -- /bin/true >/dev/null 2>setup.txt
rc=$?
expect "set-up failure exit status" 125 "$rc"
expect "set-up failure message names the interface" yes "$(grep -q 'interface lo' setup.txt && echo yes)"

# 4. Bad usage is refused before anything runs.
"$runner" "${cache[@]}" --timeout zero -- /bin/true >/dev/null 2>usage.txt
expect "bad --timeout refused" 125 "$?"
"$runner" "${cache[@]}" -- /nonexistent/program >/dev/null 2>missing.txt
expect "missing command refused" 125 "$?"

"$runner" "${cache[@]}" --icount 11 -- /bin/true >/dev/null 2>>usage.txt
expect "--icount beyond 10 refused" 125 "$?"
"$runner" "${cache[@]}" --mode vm --icount 0 --accel kvm -- /bin/true >/dev/null 2>>usage.txt
expect "--icount with KVM refused" 125 "$?"
expect "--icount refusals say why" 2 "$(grep -c -e "expected 0..10 or off" -e "needs TCG" usage.txt)"

# 5. On the counting clock (--icount) the guest's idle time costs no wall time: 90 s of guest
# sleep, boot included, end well within 90 s of the host's clock (measured: 14.5 s idle for a
# 30 s sleep, 40 s with the host's two cores busy, which a 30 s sleep could not tell apart from
# a real-time clock; without --icount it takes at least 90 s).
start=$(date +%s)
"$runner" "${cache[@]}" --mode vm --icount 0 --timeout 300 -- /bin/sh -c 'sleep 90; cut -d. -f1 /proc/uptime' \
  >icount.txt 2>>stderr.txt
expect "--icount run exit status" 0 "$?"
elapsed=$(($(date +%s) - start))
expect "guest slept 90 s" yes "$( (($(cat icount.txt) >= 90)) && echo yes)"
expect "in less wall time than that" yes "$( ((elapsed < 75)) && echo yes || echo "no: $elapsed s")"

# 6. The runner never fails inside itself (its ERR trap would say "internal error").
expect "no internal errors" "" "$(cat stderr.txt timeout.txt setup.txt usage.txt missing.txt | grep 'internal error')"

echo "run contract: $failures failure(s)"
((failures == 0))
