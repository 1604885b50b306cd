"""The decomposition without intermediate markers (thesis chapter 5, section 6.3): a chain's
end-effector pose learned as the product of shorter kinematics, each part from its own
exploration (`learners.decomposition`), against one network of every joint; on a lattice and
from random samples (section 6.3.1), and online after a tool or a joint shift (section 6.3.2).

  data.py       data functions (`lattice`, `random_poses`, `pose_stream`): the study's bodies,
                the layout of the parts, what the data fills into a learner, the tests
  figures.py    error against samples labelled with the neurons per dimension, the log-ratio
                of Table 6.1, online curves with the error's spread
  scene.py      the recording's drawer: the parts' joints and the tips of the partial chains
  thesis.py     numbers of the thesis that several protocols read (Table 6.1)
  fig_6_11.py   PSOM on a lattice, 8-D network vs two 4-D parts (the experiment that
                fig_6_12.py and table_6_1.py read too, `cells_of="fig-6.11"`)
  fig_6_12.py   the same with the axes swapped: samples needed for a precision
  table_6_1.py  ln(n_s) / ln(n_d / 2) at the thesis's precision levels
  fig_6_13.py   12 DoF: three 4-DoF parts (Alg. 13) vs one 12-D network
  fig_6_14.py   the same with GMR on random samples
  fig_6_15a.py  online, tool use: both PSOM parts adapt vs one network
  fig_6_15b.py  online, tool use: only one part adapts
  fig_6_16.py   online, a shift in every joint
  fig_6_17.py   online, two KBM parts: tool use and joint shift
"""
