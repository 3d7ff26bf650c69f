# magcal_warnings: our own code builds warning-free with these.
add_library(magcal_warnings INTERFACE)
target_compile_options(magcal_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_library(magcal_sanitizers INTERFACE)
if(MAGCAL_SANITIZE)
  target_compile_options(magcal_sanitizers INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(magcal_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
if(MAGCAL_TSAN)
  target_compile_options(magcal_sanitizers INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(magcal_sanitizers INTERFACE -fsanitize=thread)
endif()

# magcal_module(NAME DIR DEPS...): one static library per lib/ module, sources globbed.
function(magcal_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(_src)
    add_library(${name} STATIC ${_src})
    target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
    target_link_libraries(${name} PUBLIC ${M_DEPS} magcal_sanitizers PRIVATE magcal_warnings)
  else()   # header-only so far
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR}/lib)
    target_link_libraries(${name} INTERFACE ${M_DEPS} magcal_sanitizers)
  endif()
endfunction()
