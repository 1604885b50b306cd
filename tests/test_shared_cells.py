"""Protocols that read another's experiment (Protocol.cells_of): one set of cells, run once."""
import dataclasses

import pandas as pd
import pytest

import protocols
from suite.cache import CellCache, cell_key
from suite.worker import run_cell

SHARED = [p for p in protocols.available().values() if p.cells_of]


def test_figs_6_12_and_table_6_1_read_fig_6_11s_cells():
    assert {p.id for p in SHARED} == {"fig-6.12", "table-6.1"}


@pytest.mark.parametrize("proto", SHARED, ids=lambda p: p.id)
def test_shared_cells_are_the_source_protocols_cells(proto):
    source = protocols.get(proto.cells_of)
    for scale in proto.scales:
        mine, theirs = proto.cells(scale), source.cells(scale)
        assert [dataclasses.replace(c, protocol=source.id, stream="") for c in mine] == theirs
        assert [cell_key(c) for c in mine] == [cell_key(c) for c in theirs]


def test_a_shared_cell_gives_the_source_cells_rows_under_its_own_name(tmp_path):
    proto = protocols.get("fig-6.12")
    mine = proto.cells("smoke")[0]
    theirs = protocols.get("fig-6.11").cells("smoke")[0]
    _, rows, _ = run_cell(mine)
    _, source_rows, _ = run_cell(theirs)
    strip = lambda rs: [{k: v for k, v in r.items() if k not in ("protocol",) and not k.endswith("_s")}
                        for r in rs]
    assert strip(rows) == strip(source_rows)
    assert {r["protocol"] for r in rows} == {"fig-6.12"}
    cache = CellCache(tmp_path)
    try:
        cache.put(theirs, run_cell(theirs))
        hit = cache.get(mine)  # stored by fig-6.11, read by fig-6.12 under its own name
        assert hit is not None and {r["protocol"] for r in hit[1]} == {"fig-6.12"}
        assert strip(hit[1]) == strip(source_rows)
    finally:
        cache.close()


def test_run_all_computes_a_shared_experiment_once(tmp_path, monkeypatch):
    """fig-6.11, fig-6.12 and table-6.1 in one streamed run: one set of cells runs, and each
    protocol's table is what it gets when run alone."""
    from suite import pool, runner
    started = []
    real = pool.run

    def counting(todo, *args, **kwargs):
        started.extend(todo)
        return real(todo, *args, **kwargs)

    monkeypatch.setattr(pool, "run", counting)
    ids = ("fig-6.11", "fig-6.12", "table-6.1")
    plans = [runner.prepare(protocols.get(i), "smoke", tmp_path / "all", jobs=2) for i in ids]
    runner.run_many(plans, jobs=2, progress=False)
    assert len(started) == len(plans[0].cells) and {c.protocol for c in started} == {"fig-6.11"}
    alone = runner.run(protocols.get("fig-6.12"), "smoke", tmp_path / "alone", jobs=2,
                       progress=False)
    drop = ["fit_s", "fit_cpu_s", "predict_s"]
    together = pd.read_csv(tmp_path / "all" / "fig-6.12" / "results.csv").drop(columns=drop)
    assert together.equals(pd.read_csv(alone.out_dir / "results.csv").drop(columns=drop))
    assert set(together.protocol) == {"fig-6.12"}
