magcal_module(magcal_common DEPS Eigen3::Eigen)
