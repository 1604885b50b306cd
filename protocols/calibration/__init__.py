"""cmp-calibration (beyond the thesis): a miscalibrated arm against parametric calibration, KBM
and the suite's other learners.

  data.py             the miscalibrated arms (encoder offsets, link errors, a tool; or an
                      elastic arm outside any rigid model) and their data function
  cmp_calibration.py  the protocol (found by `protocols.available()`)
"""
