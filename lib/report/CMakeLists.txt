magcal_module(magcal_report DEPS magcal_model magcal_fit)
