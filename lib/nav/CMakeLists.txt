magcal_module(magcal_nav)
