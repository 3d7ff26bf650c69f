# magcald_log: the daemons' log calls (log.hpp), formatted with fmt and written by spdlog's default
# logger from one TU (log.cpp), so the files that log do not each instantiate spdlog's templates.
add_library(magcald_log STATIC log.cpp)
target_include_directories(magcald_log PUBLIC ${PROJECT_SOURCE_DIR}/daemon)
target_link_libraries(magcald_log PUBLIC fmt::fmt PRIVATE spdlog::spdlog magcal_warnings PUBLIC magcal_sanitizers)
