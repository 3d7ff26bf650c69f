#!/bin/bash
# Known answer: copy_resolv_conf (scripts/root-files.sh) puts the host's resolv.conf into a root whose
# etc/resolv.conf is a symbolic link to a victim file outside it, and the victim keeps its bytes (a plain
# `cp` wrote through the link); a root whose etc is itself a link is refused.
set -euo pipefail
source "$1/scripts/root-files.sh"
[ -r /etc/resolv.conf ] || { echo "no /etc/resolv.conf on this machine"; exit 77; }
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
mkdir -p "$d/root/etc" "$d/outside"
echo "victim" >"$d/outside/victim"
ln -s "$d/outside/victim" "$d/root/etc/resolv.conf"
copy_resolv_conf "$d/root"
[ "$(cat "$d/outside/victim")" = victim ] || { echo "FAIL: the copy went through the link"; exit 1; }
[ ! -L "$d/root/etc/resolv.conf" ] && cmp -s /etc/resolv.conf "$d/root/etc/resolv.conf" ||
    { echo "FAIL: the root did not get the host's resolv.conf"; exit 1; }
mkdir -p "$d/root2" && ln -s "$d/outside" "$d/root2/etc"
if copy_resolv_conf "$d/root2" 2>/dev/null; then echo "FAIL: a root whose etc is a link was accepted"; exit 1; fi
[ ! -e "$d/outside/resolv.conf" ] || { echo "FAIL: wrote into the linked etc"; exit 1; }
echo "ok: the link was replaced, the victim kept its bytes, a linked etc refused"
