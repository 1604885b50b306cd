"""Chapter 7 of the thesis (l. 2877-3154): the KBM learning the hand of ARMAR-IIIb's left arm
from stereo vision, against the motion capture's ground truth, on the three trials of a
(simulated) recording; Tables 7.1-7.6 and Figs. 7.1, 7.3, 7.4, 7.5.

  thesis       the thesis's numbers (THESIS) and the chapter's learner specs and labels
  sensors      the surrogate's sensors and their calibrated parameters (SURROGATE): the real
               arm, the inbuilt FK, stereo vision with the head's model, motion capture and
               its registration onto the vision
  recording    the recording format (`Recording`; the CSV/NPZ that `--data` reads,
               `write_recording`, `load_recording`, `check_recording`, `RecordingError`)
  simulation   the surrogate's three trials (TRIALS), simulated and cached on disk;
               `recording_of` (a cell's recording), `calibration` (Table 7.1 beside the thesis)
  adapters     learner adapters: `Observed` (a recorded channel as a learner), `Pretrained`
               (LWPR first fitted to the inbuilt FK), the inbuilt FK as a KBM control net
  data         the data functions the protocols name: `trials`, `joint_validation`
  tables       `TableProtocol`, the scales of a train-set x test-set table, Markdown summaries
  figures      the figures of the tables and of Figs. 7.1, 7.3-7.5
  scene        the Rerun drawer the protocols name (`protocols.armar.scene:draw`)
  table_7_*, fig_7_*   the protocols (found by `protocols.available`)

A module imports only modules listed above it, and from the harness only `suite`'s public
names (`suite.data.Data`, `suite.io`, `suite.metrics`, `suite.protocol`, ...).
"""
