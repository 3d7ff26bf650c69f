magcal_module(magcal_geo DEPS magcal_model GeographicLib::GeographicLib)
