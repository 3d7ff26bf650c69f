magcal_module(magcal_fit DEPS magcal_model)
