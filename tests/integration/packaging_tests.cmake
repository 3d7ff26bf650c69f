# Packaging checks that need no package build (the .deb build and install test: scripts/test-deb.sh):
#   packaging.version_in_step      debian/changelog carries exactly project(VERSION) of CMakeLists.txt
#   packaging.no_emulation_default a default `cmake --install` installs no emulation library or platform
add_test(NAME packaging.version_in_step
         COMMAND sh -c "c=$(sed -n '1s/^magcald (\\([^)]*\\)).*/\\1/p' \"$1/debian/changelog\"); [ \"$c\" = \"$2\" ] && echo \"debian/changelog $c = CMake $2\" || { echo \"debian/changelog is at '$c', CMakeLists.txt project() at $2: add a changelog entry\"; exit 1; }"
                 version ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION})
set_tests_properties(packaging.version_in_step PROPERTIES LABELS "packaging")
if(NOT MAGCAL_INSTALL_EMULATION)   # the check is of the default install
  add_test(NAME packaging.no_emulation_default
           COMMAND sh -c "d=$(mktemp -d) && DESTDIR=\"$d\" \"$1\" -DCMAKE_INSTALL_PREFIX=/usr -P \"$2\" >/dev/null && n=$(find \"$d\" -type f | wc -l) && rm -rf \"$d\" && [ \"$n\" = 0 ] && echo 'default install: no emulation files' || { echo \"the default install of emulation/preload installed $n file(s)\"; exit 1; }"
                   noemu ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}/emulation/preload/cmake_install.cmake)
  set_tests_properties(packaging.no_emulation_default PROPERTIES LABELS "packaging")
endif()
#   packaging.resolv_conf_no_follow the package scripts copy resolv.conf into a root without following its links
add_test(NAME packaging.resolv_conf_no_follow COMMAND bash ${PROJECT_SOURCE_DIR}/tests/packaging/resolv_conf_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(packaging.resolv_conf_no_follow PROPERTIES LABELS "packaging" SKIP_RETURN_CODE 77)
