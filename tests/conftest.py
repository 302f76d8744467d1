"""Test set-up: float64 on (float32 is tested explicitly), example-robot-data paths."""

import jax

jax.config.update("jax_enable_x64", True)
