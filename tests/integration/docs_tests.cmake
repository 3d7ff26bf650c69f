# Docs and demo tests (included by tests/integration/CMakeLists.txt):
#   docs.dbus_api_in_step  docs/dbus-api.md is what scripts/gen-dbus-doc.py makes of dbus/*.xml today
#                          (regenerated in memory and compared; a stale file fails with the diff)
#   docs.demo_blocks       the demo's config/emulation preparation and its heading comparison
#                          (tests/integration/docs_demo_blocks.sh states the known answers)
#   docs.references_resolve every `<name>.md` cited in the sources exists in the repo (docs/ for the
#                          notes), and every `<name>.md §N` is a heading of that file (scripts/check-doc-refs.py)
add_test(NAME docs.dbus_api_in_step
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/gen-dbus-doc.py --check
                 --out ${PROJECT_SOURCE_DIR}/docs/dbus-api.md)
set_tests_properties(docs.dbus_api_in_step PROPERTIES LABELS "docs")

add_test(NAME docs.references_resolve
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-doc-refs.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.references_resolve PROPERTIES LABELS "docs")

add_test(NAME docs.demo_blocks COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/docs_demo_blocks.sh)
set_tests_properties(docs.demo_blocks PROPERTIES LABELS "docs;integration" TIMEOUT 60
  ENVIRONMENT "SOURCE_DIR=${PROJECT_SOURCE_DIR};BINARY_DIR=${PROJECT_BINARY_DIR};PYTHON3=${Python3_EXECUTABLE};PATH=/usr/sbin:/sbin:$ENV{PATH}")
