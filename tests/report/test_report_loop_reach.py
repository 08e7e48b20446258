"""The report's loop-reach paragraph (entryguide.report.sections.loop_reach_blocks) against its definitions."""
import numpy as np
import pandas as pd

from entryguide.report.sections import loop_reach_blocks


def _runs(loop_reach):
    physical = np.array([-2.0, 0.0, 0.0, 0.0])
    err = np.array([-3.0, 0.5, -1.5, 0.2])
    rows = []
    for law in ("a", "b"):
        rows.append(pd.DataFrame({"law": law, "run": np.arange(4), "status": "ok", "downrange_error_km": err,
                                  "downrange_bound_km": physical, "downrange_loop_reach_km": loop_reach,
                                  "downrange_beyond_loop_reach_km": np.abs(err) - np.abs(loop_reach)}))
    return pd.concat(rows, ignore_index=True)


def test_no_paragraph_when_the_loop_is_the_ideal_one():
    assert loop_reach_blocks(_runs(np.array([-2.0, 0.0, 0.0, 0.0])), ["a", "b"]) == []
    assert loop_reach_blocks(_runs(np.array([-2.0, 0.0, 0.0, 0.0])).drop(columns="downrange_loop_reach_km"), ["a"]) == []


def test_the_paragraph_counts_the_draws_and_gives_the_miss_beyond_the_loop_reach():
    loop = np.array([-2.5, 0.0, -1.0, 0.0])
    (block,) = loop_reach_blocks(_runs(loop), ["a", "b"])
    ex = np.abs([-3.0, 0.5, -1.5, 0.2]) - np.abs(loop)
    assert "2 draws do not reach the target at the lift extremes through this loop, against 1 physically. It is not a bound" in block.text
    assert f"`a` median {np.median(ex):.2f}, p99 {np.percentile(ex, 99):.2f} km" in block.text
