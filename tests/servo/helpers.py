"""Shared helper of the servo tests."""

import math

import numpy as np

from dostudy.lti import freqresp


def fhz(sys, f_hz):
    """Frequency response at f [Hz]."""
    return freqresp(sys, 2 * math.pi * np.asarray(f_hz, dtype=float))
