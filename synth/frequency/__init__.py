"""Frequency domain: transfer functions of the ACFS, margins, identification, tuning."""
