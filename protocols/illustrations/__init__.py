"""The illustrations of the thesis's chapters 3-4 as reproducible scenes: Figs. 3.1 (a PSOM's
extrapolation), 3.8 (the quartic of a diagonal joint path), 3.9 (control nets of 2, 3 and 5
DoF), 3.10 (subdivision), 3.11 (the spline-form circle), 3.14 (frames of a learned manifold),
3.15 (a Coriolis component), 4.2 (the δ-rule learning a torus), 4.4 (one-sample adaptation),
4.5 (linear initialization) and 4.6 (isosceles triangles). Each is a small exact experiment
whose claims are exactness checks measured on the fitted model; the Bézier geometry they
measure with is `learners.kbm.geometry`.

  data.py       the data functions (one per figure) and their measurements on the model
  figures.py    the matplotlib figures, from the artifacts and the results table
  scene.py      the Rerun drawers, one per scene (`Protocol.drawers`)
  fig_3_*.py, fig_4_*.py   the protocols (found by `protocols.available()`)
"""
