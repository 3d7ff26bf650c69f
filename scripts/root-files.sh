# Sourced by scripts/build-deb.sh and scripts/test-deb.sh: files the host puts into a throwaway root.
# copy_resolv_conf ROOT: the host's /etc/resolv.conf into ROOT/etc, never through a link the root holds
# (a root from a tarball or an earlier run could hold ROOT/etc/resolv.conf -> /etc/shadow; a plain cp
# writes through it onto the host's file). ROOT/etc must be a real directory; the name is replaced.
copy_resolv_conf() {
    local root=$1
    [ -d "$root/etc" ] && [ ! -L "$root/etc" ] || { echo "copy_resolv_conf: $root/etc is not a directory" >&2; return 1; }
    [ -r /etc/resolv.conf ] || return 0
    cp --remove-destination /etc/resolv.conf "$root/etc/resolv.conf"
}
