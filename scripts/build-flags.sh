# Sourced by scripts/test.sh and scripts/demo.sh: the compiler and linker flags of the Debian package
# build (debian/rules), as CMake arguments in the array MAGCAL_BUILD_FLAGS.
#
# Why: the suite then tests the code compiled exactly as it ships, and ccache serves all three builds
# (test, demo, package), since each compiles with the same command line in a build folder two levels
# below its source root (build/test, build/demo, build/pkg). A cold package build after the test
# build compiles almost nothing.
#
# The flags are dpkg-buildflags' (with debian/rules' DEB_*_MAINT_* settings), with CPPFLAGS appended to
# CFLAGS and CXXFLAGS as debhelper's cmake build system does, and CMAKE_BUILD_TYPE=None (debhelper's).
# Without dpkg-buildflags (not a Debian system) the array is the plain RelWithDebInfo build.
# Build with MAGCAL_BUILD_ENV in the environment (`env "${MAGCAL_BUILD_ENV[@]}" cmake --build ...`):
# debhelper runs ninja with LC_ALL=C.UTF-8, and ccache hashes the locale variables, so a build without
# it would share nothing with the package build.
MAGCAL_BUILD_ENV=(LC_ALL=C.UTF-8)
magcal_build_flags() {
    local root=${1:-.} settings
    MAGCAL_BUILD_FLAGS=(-DCMAKE_BUILD_TYPE=RelWithDebInfo)
    command -v dpkg-buildflags >/dev/null || return 0
    # "export DEB_BUILD_MAINT_OPTIONS = hardening=+all" and the like, one per line in debian/rules.
    settings=$(sed -n 's/^export \(DEB_[A-Z_]*MAINT[A-Z_]*\) *= *\(.*\)$/\1=\2/p' "$root/debian/rules")
    local CFLAGS CXXFLAGS CPPFLAGS LDFLAGS
    eval "$(env $settings dpkg-buildflags --export=sh | grep -E '^export (CFLAGS|CXXFLAGS|CPPFLAGS|LDFLAGS)=')"
    MAGCAL_BUILD_FLAGS=(-DCMAKE_BUILD_TYPE=None
        "-DCMAKE_C_FLAGS=$CFLAGS $CPPFLAGS" "-DCMAKE_CXX_FLAGS=$CXXFLAGS $CPPFLAGS"
        "-DCMAKE_EXE_LINKER_FLAGS=$LDFLAGS" "-DCMAKE_SHARED_LINKER_FLAGS=$LDFLAGS"
        "-DCMAKE_MODULE_LINKER_FLAGS=$LDFLAGS")
}
