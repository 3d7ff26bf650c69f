magcal_module(magcal_io DEPS magcal_common I2C::i2c Threads::Threads)
