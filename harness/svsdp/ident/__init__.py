"""Identification: excitation signals, the servo drive's speed loop, the plant's
parameters from a recorded run."""
