magcal_module(magcal_nav DEPS magcal_common)   # common: angles.hpp only
