#!/usr/bin/env bash
# The Debian package's life on a Debian 12 system (docs/OPERATIONS.md, "Installing"): install,
# start as the unit would, upgrade, remove, purge. The system is a copy-on-write view of this
# machine (an overlay of / in a private mount namespace, chrooted into), so the test needs root
# and overlayfs, and leaves this machine untouched. systemd is not PID 1 in a chroot: the test
# says so, verifies the units with systemd-analyze, and runs ExecStart= of ctraccd.service as
# its User= with its LimitRTPRIO= and LimitMEMLOCK=.
#   install_upgrade_remove.sh DEB        (exit 77: skipped, and why)
set -euo pipefail

if [[ ${1-} != --inside ]]; then
  deb=$(readlink -f "${1:?usage: $0 DEB}")
  [[ -f $deb ]] || { echo "SKIP: no package $deb (scripts/package builds it)"; exit 77; }
  [[ $(id -u) -eq 0 ]] || { echo "SKIP: needs root (a chroot over an overlay of /)"; exit 77; }
  grep -qw overlay /proc/filesystems || { echo "SKIP: no overlayfs in this kernel"; exit 77; }
  work=$(mktemp -d /var/tmp/ctracc-package-test.XXXXXX)
  trap 'rm -rf "$work"' EXIT
  status=0
  unshare --mount --propagation private --fork bash "$0" --inside "$work" "$deb" || status=$?
  exit "$status"
fi

work=$2
deb=$3
root=$work/root
mkdir -p "$work/upper" "$work/overlay-work" "$root"
mount -t overlay overlay -o "lowerdir=/,upperdir=$work/upper,workdir=$work/overlay-work" "$root"
mount --rbind /dev "$root/dev"
mount -t proc proc "$root/proc"
mount -t sysfs sysfs "$root/sys"
mount -t tmpfs tmpfs "$root/run"
mount -t tmpfs tmpfs "$root/tmp"
cp "$deb" "$root/tmp/ctracc.deb"

chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 \
  bash -s <<'STEPS'
set -euo pipefail
fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "== $*"; }
export DEBIAN_FRONTEND=noninteractive

step "before: not installed"
if dpkg-query -W -f='${Status}' ctracc 2>/dev/null | grep -q "install ok installed"; then
  dpkg -P ctracc >/dev/null  # a leftover of this machine's own: this is a copy
fi
rm -rf /etc/ctracc /var/lib/ctracc /var/log/ctracc

step "install"
dpkg -i /tmp/ctracc.deb
[[ $(dpkg-query -W -f='${Version}' ctracc) == 0.1.0 ]] || fail "version"
getent passwd ctracc >/dev/null || fail "no user ctracc"
getent group ctracc >/dev/null || fail "no group ctracc"
id -nG ctracc-scope | tr ' ' '\n' | grep -qx ctracc || fail "ctracc-scope is not in group ctracc"
[[ $(stat -c '%U:%G %a' /var/lib/ctracc) == "ctracc:ctracc 750" ]] || fail "/var/lib/ctracc: $(stat -c '%U:%G %a' /var/lib/ctracc)"
[[ $(stat -c '%U:%G %a' /run/ctracc) == "ctracc:ctracc 750" ]] || fail "/run/ctracc"
[[ $(stat -c '%U:%G %a' /etc/ctracc/ctracc.yaml) == "root:ctracc 640" ]] || fail "conffile mode $(stat -c '%U:%G %a' /etc/ctracc/ctracc.yaml)"
dpkg-query -W -f='${Conffiles}\n' ctracc | grep -q "/etc/ctracc/ctracc.yaml" || fail "not a conffile"
for page in ctraccd.8 ctraccctl.1 ctracc.1 ctracc-plantd.8 ctracc-scope.8 ctracc.yaml.5; do
  [[ -f /usr/share/man/man${page##*.}/$page.gz ]] || fail "no man page $page"
done
man -w ctracc.yaml >/dev/null 2>&1 || [[ -f /usr/share/man/man5/ctracc.yaml.5.gz ]] || fail "man"
for c in ctraccd ctraccctl ctracc ctracc-plantd ctracc-scope; do
  [[ -f /usr/share/bash-completion/completions/$c ]] || fail "no completion for $c"
done
ctraccd --version | grep -q "^ctraccd 0.1.0" || fail "ctraccd --version"
ctraccd --check-config /etc/ctracc/ctracc.yaml | grep -q ": OK (" || fail "installed config"
# The service is not started by the package.
pgrep -x ctraccd >/dev/null && fail "ctraccd runs after the install"

step "systemd"
if [[ -d /run/systemd/system ]]; then
  fail "systemd runs here: this test's chroot expects not to see it"
fi
echo "systemd is not PID 1 in this chroot: the units are verified, and ctraccd is started as" \
     "ctraccd.service would start it (ExecStart= as User=ctracc, its limits)"
for unit in ctraccd ctracc-scope ctracc-plantd; do
  systemd-analyze verify "/usr/lib/systemd/system/$unit.service" 2>&1 |
    grep -v "^$" | grep -vi "not running\|systemd-journald\|Failed to connect" || true
done
unit=/usr/lib/systemd/system/ctraccd.service
exec_start=$(sed -n 's/^ExecStart=//p' "$unit")
[[ $exec_start == "/usr/bin/ctraccd --config /etc/ctracc/ctracc.yaml" ]] || fail "ExecStart=$exec_start"
[[ $(sed -n 's/^User=//p' "$unit") == ctracc ]] || fail "User="
rtprio=$(sed -n 's/^LimitRTPRIO=//p' "$unit")
memlock=$(sed -n 's/^LimitMEMLOCK=//p' "$unit")
[[ $memlock == infinity ]] && memlock=unlimited

# The unit's limits where this machine lets root raise them (a container may not: then the
# daemon runs with the limits it has, as it would under a systemd that cannot grant them).
limits=()
for limit in "--rtprio=$rtprio" "--memlock=$memlock"; do
  if prlimit "$limit" true 2>/dev/null; then
    limits+=("$limit")
  else
    echo "this machine does not let root set $limit (a container): the daemon runs without it"
  fi
done
start_daemon() {  # as the unit: its user, limits and command; the log to $1
  # shellcheck disable=SC2086
  prlimit "${limits[@]}" \
    setpriv --reuid=ctracc --regid=ctracc --init-groups -- $exec_start >"$1" 2>&1 &
  daemon_pid=$!
  for _ in $(seq 1 300); do
    [[ -S /run/ctracc/ctracc.sock ]] && ctraccctl status >/dev/null 2>&1 && return 0
    kill -0 "$daemon_pid" 2>/dev/null || { cat "$1"; fail "ctraccd exited"; }
    sleep 0.1
  done
  cat "$1"
  fail "ctraccd did not answer on /run/ctracc/ctracc.sock"
}
stop_daemon() {
  kill -TERM "$daemon_pid"
  local status=0
  wait "$daemon_pid" || status=$?
  [[ $status -eq 0 ]] || { cat "$1"; fail "ctraccd exited $status"; }
}

step "start, as the unit would"
start_daemon /tmp/daemon1.log
# The socket is the group's: ctracc-scope (in group ctracc) may connect, nobody may not.
setpriv --reuid=ctracc-scope --regid=ctracc --init-groups -- ctraccctl status >/dev/null ||
  fail "a member of group ctracc cannot use ctraccctl"
if setpriv --reuid=nobody --regid=nogroup --clear-groups -- ctraccctl status >/dev/null 2>&1; then
  fail "user nobody reached the control socket"
fi
ctraccctl enable >/dev/null
ctraccctl track >/dev/null
sleep 2
state=$(ctraccctl status --json | sed -n 's/.*"state":"\([a-z]*\)".*/\1/p')
[[ $state == tracking || $state == moving ]] || fail "state $state after track"
ctraccctl status --json | grep -q '"fault":null' || fail "a fault: $(ctraccctl status)"
stop_daemon /tmp/daemon1.log
theta=/var/lib/ctracc/theta.json
[[ -f $theta ]] || { cat /tmp/daemon1.log; fail "no saved Θ in /var/lib/ctracc"; }
[[ $(stat -c %U "$theta") == ctracc ]] || fail "Θ not the daemon's"
theta_sum=$(sha256sum "$theta")

step "the operator edits the conffile"
printf '\n# edited by the operator\n' >>/etc/ctracc/ctracc.yaml
edited_sum=$(sha256sum /etc/ctracc/ctracc.yaml)

step "upgrade to 0.1.0+test1 (the same files, and a new default configuration)"
rm -rf /tmp/v2 && dpkg-deb -R /tmp/ctracc.deb /tmp/v2
sed -i 's/^Version: .*/Version: 0.1.0+test1/' /tmp/v2/DEBIAN/control
printf '# a line of the new default\n' >>/tmp/v2/etc/ctracc/ctracc.yaml
dpkg-deb -b /tmp/v2 /tmp/ctracc_v2.deb >/dev/null
# Both changed the conffile: keep the operator's (what an unattended upgrade does).
dpkg -i --force-confold /tmp/ctracc_v2.deb
[[ $(dpkg-query -W -f='${Version}' ctracc) == 0.1.0+test1 ]] || fail "not upgraded"
[[ $(sha256sum /etc/ctracc/ctracc.yaml) == "$edited_sum" ]] || fail "the edited conffile was replaced"
[[ -f /etc/ctracc/ctracc.yaml.dpkg-dist ]] || fail "the new default is not beside it"
[[ $(sha256sum "$theta") == "$theta_sum" ]] || fail "Θ changed across the upgrade"
start_daemon /tmp/daemon2.log
# The upgraded daemon goes on from the Θ the old one saved.
grep -q "Θ restored from /var/lib/ctracc/theta.json" /tmp/daemon2.log ||
  { cat /tmp/daemon2.log; fail "the upgraded daemon did not restore Θ"; }
stop_daemon /tmp/daemon2.log

step "remove: the programs go, the configuration and Θ stay"
dpkg -r ctracc
[[ ! -e /usr/bin/ctraccd ]] || fail "ctraccd still installed"
[[ -f /etc/ctracc/ctracc.yaml ]] || fail "remove deleted the conffile"
[[ -f $theta ]] || fail "remove deleted Θ"

step "purge: everything goes"
dpkg -P ctracc
[[ ! -e /etc/ctracc/ctracc.yaml ]] || fail "purge kept the conffile"
[[ ! -e /var/lib/ctracc ]] || fail "purge kept /var/lib/ctracc"
dpkg-query -W ctracc >/dev/null 2>&1 && fail "still known to dpkg"
echo "PASS: install, start as ctracc, upgrade (conffile and Θ kept), remove, purge"
STEPS
