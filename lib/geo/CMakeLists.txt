magcal_module(magcal_geo DEPS magcal_model GeographicLib::GeographicLib)
# Where model_locator.cpp looks for the model files when no explicit path or environment is given
# (in this order): the installed data directory, the build tree copy (data/CMakeLists.txt), the source tree.
target_compile_definitions(magcal_geo PRIVATE
  MAGCAL_GEO_INSTALLED_DIR="${MAGCAL_DATA_INSTALL_DIR}/magnetic"
  MAGCAL_GEO_BUILD_DIR="${PROJECT_BINARY_DIR}/data/magnetic"
  MAGCAL_GEO_SOURCE_DIR="${MAGCAL_SOURCE_DATA_DIR}/magnetic")
