# magcalctl integration tests (owner "ctl"): the built binary on simulated and broken CSV files, the
# report rendered in headless Chromium, and the bash completion against --help.
# ctl.setup generates the simulated sweeps once (fixture ctl_data); each case is its own ctest.
if(NOT TARGET magcalctl OR NOT TARGET magcal_emu)
  return()
endif()

add_executable(ctl_sim_csv ${CMAKE_CURRENT_LIST_DIR}/ctl_sim_csv.cpp)
target_link_libraries(ctl_sim_csv PRIVATE magcal_emu magcal_warnings)

set(CTL_WORK_DIR ${CMAKE_CURRENT_BINARY_DIR}/ctl_work)
set(CTL_TEST_DATA ${PROJECT_SOURCE_DIR}/tests/data/ctl)
function(ctl_cli_test name)
  add_test(NAME ctl.${name}
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/ctl_cli_test.sh ${name} $<TARGET_FILE:magcalctl>
                   $<TARGET_FILE:ctl_sim_csv> ${CTL_TEST_DATA} ${CTL_WORK_DIR}
                   ${PROJECT_SOURCE_DIR}/daemon/magcalctl/completion/magcalctl)
endfunction()

ctl_cli_test(setup)
set_tests_properties(ctl.setup PROPERTIES FIXTURES_SETUP ctl_data)
foreach(_case fit_good_text fit_good_json fit_estimated fit_model fit_units fit_columns fit_bad_file
              fit_rejected fit_usage fit_judgement fit_mode_level_json export_roundtrip import_names import_checks import_bounded
              report_render report_errors completion)
  ctl_cli_test(${_case})
  set_tests_properties(ctl.${_case} PROPERTIES FIXTURES_REQUIRED ctl_data)
endforeach()
# Chromium missing: the rendering part reports "skipped" (exit 77) instead of failing.
set_tests_properties(ctl.report_render PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 COST 35)   # COST: see daemon_tests.cmake
