"""The table `run all` ends with (`suite.app.cli.closing_table`)."""
from pathlib import Path

import pandas as pd

import protocols
from suite import runner
from suite.app.cli import closing_table


def test_closing_table_counts_cells_claims_warnings():
    claims = [{"id": "a", "learner": "x", "verdict": "holds", "reproduced": True},
              {"id": "b", "learner": "x", "verdict": "does not", "reproduced": False}]
    res = [runner.RunResult(protocols.get(pid), pd.DataFrame(), claims, failed, Path("o"), [],
                            wall, [], warns, cached, cells)
           for pid, failed, wall, warns, cached, cells in (("fig-6.3a", 0, 2.0, 0, 3, 5),
                                                           ("fig-6.10", 1, 4.5, 7, 0, 4))]
    lines = closing_table(res).splitlines()
    assert lines[0].split() == ["protocol", "cells", "computed", "cached", "failed", "claims",
                                "reproduced", "warnings", "time", "(s)"]
    assert lines[2].split() == ["fig-6.3a", "5", "2", "3", "0", "1/2", "0", "2.0"]
    assert lines[3].split() == ["fig-6.10", "4", "4", "0", "1", "1/2", "7", "4.5"]
    assert lines[-1].split() == ["all", "9", "6", "3", "1", "2/4", "(every", "reading)", "7",
                                 "6.5"]
