"""The array's CSV writer (one %-format per row) writes the bytes the csv module writes."""

import csv

import numpy as np

from flexexu.mechanisms.solar_panel.outputs import _write_csv


def _reference(path, columns, events=None):
    # the csv-module writer, cell by cell (what _write_csv replaced)
    names = [n for n in columns if np.any(np.isfinite(np.asarray(columns[n], dtype=float)))]
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names + (["event"] if events is not None else []))
        for k, row in enumerate(data):
            w.writerow([f"{x:.10g}" for x in row] + ([events[k]] if events is not None else []))


def test_same_bytes_as_the_csv_module(tmp_path):
    rng = np.random.default_rng(1)
    n = 300
    cols = {"t": np.linspace(0.0, 3.0, n), "a": 1e3 * rng.normal(size=n),
            "b": 1e-9 * rng.normal(size=n), "all_nan": np.full(n, np.nan)}
    cols["a"][[3, 4, 5]] = (np.nan, -0.0, np.inf)
    events = ["" if k % 50 else ("lock joint 2: before" if k % 100 else 'a, "quoted" one')
              for k in range(n)]
    for ev in (None, events):
        _write_csv(tmp_path / "new.csv", cols, ev)
        _reference(tmp_path / "ref.csv", cols, ev)
        assert (tmp_path / "new.csv").read_bytes() == (tmp_path / "ref.csv").read_bytes()
    with (tmp_path / "new.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "a", "b", "event"]  # the all-NaN column is left out
    assert rows[101][-1] == 'a, "quoted" one'
