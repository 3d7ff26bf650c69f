magcal_module(magcal_model DEPS magcal_common)
