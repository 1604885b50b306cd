"""The progress bar's estimate of the time left comes from each cell's expected cost
(suite.runner.expected_costs, _CostEta), not from the count of cells."""
import json
from pathlib import Path

from suite import runner
from suite.protocol import Cell

ROOT = Path(__file__).resolve().parents[1]


def cell(protocol, **params):
    return Cell(protocol=protocol, data="suite.data.kinematics:positions", schedule="batch",
                learner="kbm-llms", params=tuple(sorted(params.items())), repetition=0, seed=0)


class Bar:
    def __init__(self):
        self.postfix = []

    def set_postfix_str(self, text):
        self.postfix.append(text)


def test_a_protocols_committed_cell_time_and_the_cells_sample_count_set_its_cost():
    m = json.loads((ROOT / "results" / "fig-6.3a" / "manifest.json").read_text())
    small, large = cell("fig-6.3a", n_train=100), cell("fig-6.3a", n_train=900)
    costs = runner.expected_costs([small, large])
    mine = m["timings_s"].get("by_learner", {}).get("kbm-llms")
    if mine:   # the learner's committed CPU per cell, by sample count against its mean there
        mean = mine["cpu_s"] / mine["cells"]
        shares = (100 / mine["mean_size"], 900 / mine["mean_size"])
    else:      # a manifest from before cells recorded their CPU: the protocol's window per cell,
        mean = m["timings_s"]["cells"] / m["cells"]
        shares = (0.2, 1.8)   # shares of the mean sample count of the two cells (500)
    assert abs(costs[id(small)] - shares[0] * mean) < 1e-12
    assert abs(costs[id(large)] - shares[1] * mean) < 1e-12
    # a protocol without a committed run costs what the median protocol of the stream costs
    other = cell("no-such-protocol")
    costs = runner.expected_costs([small, other])
    assert costs[id(other)] == runner._mean_cell_s("fig-6.3a")


def test_the_time_left_follows_the_expected_cost_not_the_count(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(runner.time, "time", lambda: now[0])
    cheap, dear = cell("a"), cell("b")
    bar = Bar()
    eta = runner._CostEta(bar, {id(cheap): 1.0, id(dear): 9.0}, cached=3)
    eta.show()
    assert bar.postfix[-1] == "3 cached"        # no estimate before a result
    now[0] = 10.0
    eta.finished(cheap)
    # 10 s for 1 unit of 10: 90 s left (counting cells would say 10 s)
    assert eta.left_s() == 90.0
    assert bar.postfix[-1] == "3 cached, ETA 1:30 by cost"
    now[0] = 40.0
    eta.show()                                  # the clock counts it down between results
    assert bar.postfix[-1] == "3 cached, ETA 1:00 by cost"
    now[0] = 120.0
    eta.finished(dear)
    assert eta.left_s() == 0.0
